"""platform/trajectory (MultiDOFJointTrajectory, one joint: the platform) -> JointTrajectory of
the actuators, one batch call of the library (no dynamics here)."""
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from pkm_dynamics.ros.convert import all_finite, SampleError, state_vectors


class _PoseView:
    __slots__ = ('position', 'orientation')

    def __init__(self, position, orientation):
        self.position, self.orientation = position, orientation


class _Zero3:
    x = y = z = 0.0


class _ZeroTwist:
    linear = angular = _Zero3()


_ZERO_TWIST = _ZeroTwist()


def _columns(msg):
    if len(msg.joint_names) > 1:
        raise SampleError('bad_trajectory', f'{len(msg.joint_names)} joints; expected one '
                          '(the platform)')
    if not msg.points:
        raise SampleError('bad_trajectory', 'no points')
    cols = [[] for _ in range(6)]
    for i, pt in enumerate(msg.points):
        if len(pt.transforms) != 1 or len(pt.velocities) > 1 or len(pt.accelerations) > 1:
            raise SampleError('bad_trajectory', f'point {i}: expected 1 transform and at most '
                              '1 velocity/acceleration')
        tf = pt.transforms[0]
        vel = pt.velocities[0] if pt.velocities else _ZERO_TWIST
        acc = pt.accelerations[0] if pt.accelerations else _ZERO_TWIST
        for c, v in zip(cols, state_vectors(_PoseView(tf.translation, tf.rotation), vel, acc)):
            c.append(v)
    return cols


def trajectory_efforts(model, msg, names):
    """The JointTrajectory answer to ``msg`` (raises SampleError / the library's errors)."""
    r = model.inverse_dynamics(*_columns(msg), data=model.create_data())
    if not all_finite(r.actuator_efforts, r.actuator_positions, r.actuator_velocities,
                      r.actuator_accelerations):
        raise SampleError('non_finite_output', 'result contains NaN/inf')
    out = JointTrajectory()
    out.header = msg.header
    out.joint_names = list(names)
    for i, pt in enumerate(msg.points):
        q = JointTrajectoryPoint()
        q.positions = r.actuator_positions[i].tolist()
        q.velocities = r.actuator_velocities[i].tolist()
        q.accelerations = r.actuator_accelerations[i].tolist()
        q.effort = r.actuator_efforts[i].tolist()
        q.time_from_start = pt.time_from_start
        out.points.append(q)
    return out
