"""Output messages built from library results (the ROS-free conversions are in convert.py)."""
from std_msgs.msg import Float64MultiArray, MultiArrayDimension

from pkm_dynamics.core.checks import TWIST_AXES
from pkm_dynamics.ros.convert import (bounded, classify, f64, fill_wrench, flat_state, leg_joint_names,
                                      STATUS_OF_REASON)
from pkm_dynamics.ros.interfaces import EvaluateInverseDynamics, PlatformState


def platform_state_msg(state, stamp_ns, frame='base'):
    """A PlatformState of ``state`` = (position, quaternion_xyzw, v, w, a, dw) (the argument
    order of ``Model.inverse_dynamics``; any sequences of floats) stamped ``stamp_ns``."""
    pos, quat, v, w, a, dw = state
    m = PlatformState()
    m.header.frame_id = frame
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    p, o = m.pose.position, m.pose.orientation
    p.x, p.y, p.z = (float(c) for c in pos)
    o.x, o.y, o.z, o.w = (float(c) for c in quat)
    for vec, val in ((m.twist.linear, v), (m.twist.angular, w), (m.accel.linear, a),
                     (m.accel.angular, dw)):
        vec.x, vec.y, vec.z = (float(c) for c in val)
    return m


def effort_command(efforts):
    """std_msgs/Float64MultiArray of the efforts (JointGroupEffortController's command)."""
    cmd = Float64MultiArray()
    cmd.layout.dim = [MultiArrayDimension(label='actuators', size=len(efforts),
                                          stride=len(efforts))]
    cmd.data = f64(efforts)
    return cmd


def fill_evaluation(response, header, names, model, r):
    """Fill an EvaluateInverseDynamics response from the library result ``r``."""
    a = response.actuators
    a.header, a.name, a.effort = header, names, r.actuator_efforts.tolist()
    a.position, a.velocity = r.actuator_positions.tolist(), r.actuator_velocities.tolist()
    legs = response.leg_joints
    legs.header, legs.name = header, leg_joint_names(*r.leg_joint_positions.shape)
    legs.position = r.leg_joint_positions.ravel().tolist()
    legs.velocity = r.leg_joint_velocities.ravel().tolist()
    if r.dependent_rotation is not None:      # 3T2R: the full wrench [F; M] in frame 0 (its five rows are not axes)
        response.platform_wrench_rows = fill_wrench(response.platform_wrench, TWIST_AXES,
                                                    r.dependent_rotation.full_wrench)
    else:
        response.platform_wrench_rows = fill_wrench(response.platform_wrench, model.platform_dof,
                                                    r.platform_wrench)
    return response


def evaluate_response(stream, state, stats, unconfigured):
    """The ~/evaluate answer for ``state`` (a PlatformState) from the stream core ``stream``
    (None: refused with the text ``unconfigured``); never raises."""
    cls = EvaluateInverseDynamics.Response
    try:
        if stream is None:
            raise RuntimeError(unconfigured)
        model, r = stream.evaluate(state.header.frame_id,
                                   flat_state(state.pose, state.twist, state.accel))
        response = fill_evaluation(cls(status=cls.OK, message=f'ok ({model.name})'),
                                   state.header, stream.names_for(model), model, r)
        stats.inc('evaluations')
    except Exception as exc:  # noqa: BLE001 - the reason goes into the reply
        reason = classify(exc)
        response = cls(status=getattr(cls, STATUS_OF_REASON.get(reason, 'INTERNAL')),
                       message=bounded(f'{reason}: {exc}'))
        stats.inc('evaluations_failed')
    return response
