"""~/evaluate, platform/trajectory -> ~/joint_trajectory, and parameter validation."""
import math

import numpy as np
import pytest

from pkm_dynamics import load_model
from ros_helpers import fill_pose, fill_vec, state_msg, trajectory, wait_for

T0 = 1_700_000_000_000_000_000


def evaluate(h, state, frame='base'):
    from pkm_dynamics.ros.interfaces import EvaluateInverseDynamics
    req = EvaluateInverseDynamics.Request()
    req.state = state_msg(state, T0, frame)
    return h.call(EvaluateInverseDynamics, '/pkm_dynamics/evaluate', req)


@pytest.mark.parametrize('robot', ['3RRR', '6UPS'])
def test_evaluate_good(harness_factory, robot):
    h = harness_factory(robot=robot)
    model = load_model(robot)
    s = trajectory(model, 3)[2]
    res = evaluate(h, s)
    assert res.status == res.OK, res.message
    r = model.inverse_dynamics(*s, data=model.create_data())
    a = res.actuators
    assert list(a.name) == list(model.actuator_names)
    np.testing.assert_allclose(a.effort, r.actuator_efforts, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(a.position, r.actuator_positions, atol=1e-12)
    np.testing.assert_allclose(a.velocity, r.actuator_velocities, rtol=1e-9, atol=1e-12)
    # the free rows of tau_s, by name, in the Wrench; the others are exactly 0
    rows = list(res.platform_wrench_rows)
    assert len(rows) == model.dof
    w = res.platform_wrench
    got = {f'{part}.{ax}': getattr(getattr(w, part), ax) for part in ('force', 'torque')
           for ax in 'xyz'}
    np.testing.assert_allclose([got[k] for k in rows], r.platform_wrench, rtol=1e-9, atol=1e-9)
    assert all(got[k] == 0.0 for k in got if k not in rows)
    legs = res.leg_joints
    n_legs, n_j = r.leg_joint_positions.shape
    assert list(legs.name) == [f'leg{i}_q{j}' for i in range(1, n_legs + 1) for j in range(1, n_j + 1)]
    np.testing.assert_allclose(legs.position, np.ravel(r.leg_joint_positions), atol=1e-12)
    np.testing.assert_allclose(legs.velocity, np.ravel(r.leg_joint_velocities), atol=1e-9)
    # the active joints of the legs are the actuators
    act = [model.definition.legs[i].active_joint - 1 for i in range(n_legs)]
    np.testing.assert_allclose([legs.position[i * n_j + act[i]] for i in range(n_legs)], a.position,
                               atol=1e-12)
    # evaluate does not disturb the stream and publishes nothing
    assert h.efforts == [] and h.node.stats.snapshot()['samples_in'] == 0


def test_evaluate_bad_inputs(harness_factory):
    h = harness_factory(robot='3RRR')
    model = load_model('3RRR')
    pos, quat, v, w, a, dw = trajectory(model, 2)[1]
    cases = {
        ('frame_id', 'FRAME'): ((pos, quat, v, w, a, dw), 'world'),
        ('non_finite', 'NON_FINITE'): (([math.nan, 0, 0], quat, v, w, a, dw), 'base'),
        ('bad_quaternion', 'BAD_QUATERNION'): ((pos, [0, 0, 0, 0], v, w, a, dw), 'base'),
        ('invalid_state', 'INVALID_STATE'): (([pos[0], pos[1], 0.2], quat, v, w, a, dw), 'base'),
        ('ik_failure', 'IK_FAILURE'): (([4.0, 0, 0], quat, v, w, a, dw), 'base'),
    }
    for (reason, status), (state, frame) in cases.items():
        res = evaluate(h, state, frame)
        assert res.status == getattr(res, status), (reason, res.status, res.message)
        assert res.message.startswith(reason + ':'), (reason, res.message)
        assert len(res.message) <= 500 and '\n' not in res.message
        assert list(res.actuators.effort) == [] and list(res.leg_joints.name) == []
    ok = evaluate(h, (pos, quat, v, w, a, dw))
    assert ok.status == ok.OK
    st = h.node.stats.snapshot()
    assert st['evaluations'] == 1 and st['evaluations_failed'] == len(cases)


def _traj_msg(states, frame='base'):
    from builtin_interfaces.msg import Duration
    from geometry_msgs.msg import Transform, Twist
    from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint
    m = MultiDOFJointTrajectory()
    m.header.frame_id = frame
    m.header.stamp.sec = 42
    m.joint_names = ['platform']
    for k, (pos, quat, v, w, a, dw) in enumerate(states):
        pt = MultiDOFJointTrajectoryPoint()
        tf, vel, acc = Transform(), Twist(), Twist()
        fill_vec(tf.translation, pos)
        o = tf.rotation
        o.x, o.y, o.z, o.w = quat
        fill_vec(vel.linear, v)
        fill_vec(vel.angular, w)
        fill_vec(acc.linear, a)
        fill_vec(acc.angular, dw)
        pt.transforms, pt.velocities, pt.accelerations = [tf], [vel], [acc]
        pt.time_from_start = Duration(sec=0, nanosec=k * 5_000_000)
        m.points.append(pt)
    return m


@pytest.mark.parametrize('robot', ['3RRR', '6UPS'])
def test_trajectory_in_joint_trajectory_out(harness_factory, robot):
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    h = harness_factory(robot=robot)
    model = load_model(robot)
    states = trajectory(model, 25)
    pub = h.pub(MultiDOFJointTrajectory, '/platform/trajectory')
    pub.publish(_traj_msg(states))
    assert wait_for(lambda: len(h.trajectories) == 1, 20)
    out = h.trajectories[0]
    assert out.header.stamp.sec == 42
    assert list(out.joint_names) == list(model.actuator_names)
    assert len(out.points) == len(states)
    batch = [np.array([s[i] for s in states]) for i in range(6)]
    r = model.inverse_dynamics(*batch, data=model.create_data())
    for k, pt in enumerate(out.points):
        np.testing.assert_allclose(pt.effort, r.actuator_efforts[k], rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(pt.positions, r.actuator_positions[k], atol=1e-12)
        np.testing.assert_allclose(pt.velocities, r.actuator_velocities[k], rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(pt.accelerations, r.actuator_accelerations[k], rtol=1e-9,
                                   atol=1e-12)
        assert pt.time_from_start.nanosec == k * 5_000_000
    # and the batch agrees with single evaluations
    single = model.inverse_dynamics(*states[7], data=model.create_data())
    np.testing.assert_allclose(out.points[7].effort, single.actuator_efforts, rtol=1e-8, atol=1e-8)


def test_bad_trajectories_rejected(harness_factory):
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    h = harness_factory(robot='3RRR')
    model = load_model('3RRR')
    states = trajectory(model, 4)
    pub = h.pub(MultiDOFJointTrajectory, '/platform/trajectory')
    wrong_frame = _traj_msg(states, frame='odom')
    two_joints = _traj_msg(states)
    two_joints.joint_names = ['a', 'b']
    empty = _traj_msg([])
    nan_point = _traj_msg(states)
    nan_point.points[2].transforms[0].translation.x = math.nan
    for m in (wrong_frame, two_joints, empty, nan_point):
        pub.publish(m)
    pub.publish(_traj_msg(states))
    assert wait_for(lambda: len(h.trajectories) == 1)
    assert wait_for(lambda: h.node.stats.snapshot()['trajectories_in'] == 5)
    rej = h.node.stats.snapshot()['rejected']
    assert rej['frame_id'] == 1 and rej['bad_trajectory'] == 2 and rej['non_finite'] == 1
    assert len(h.trajectories[0].points) == 4


def test_parameter_validation(harness_factory):
    from rclpy.parameter import Parameter
    h = harness_factory(robot='3RRR')
    n = h.node
    bad = [
        Parameter('payload_mass', value=-1.0),
        Parameter('payload_mass', value=float('nan')),
        Parameter('payload_com', value=[0.0, 0.0]),
        Parameter('payload_inertia', value=[1.0, 1.0, 5.0, 0.0, 0.0, 0.0]),   # triangle inequality
        Parameter('payload_inertia', value=[1.0, 1.0, 1.0, 2.0, 0.0, 0.0]),   # not PSD
        Parameter('sync_tolerance', value=-0.1),
        Parameter('base_frame', value='/base'),
        Parameter('base_frame', value=''),
        Parameter('joint_names', value=['a', 'b']),                       # 2 names, 3 actuators
        Parameter('joint_names', value=['a', 'a', 'b']),
        Parameter('robot', value='6UPS'),                                 # read-only
        Parameter('input_qos', value='best_effort'),                      # read-only and invalid
        Parameter('model_dir', value='/tmp'),                             # read-only
        Parameter('values_file', value='/nonexistent/values.yaml'),       # no such file
        Parameter('values_file', value='a\nb'),                            # control character
    ]
    for p in bad:
        res = n.set_parameters([p])[0]
        assert not res.successful, p.name
        assert res.reason, p.name
    # values unchanged
    assert n.get_parameter('payload_mass').value == 0.0
    assert n.get_parameter('base_frame').value == 'base'
    assert n.get_parameter('values_file').value == ''
    good = n.set_parameters([Parameter('sync_tolerance', value=0.002),
                             Parameter('joint_names', value=['a', 'b', 'c'])])
    assert all(r.successful for r in good)
    assert n.stream.matcher.tolerance_ns == 2_000_000


def test_bad_startup_parameter_refused(ros_context):
    from rclpy.parameter import Parameter
    from pkm_dynamics.ros.node import PkmDynamicsNode
    for params in ([Parameter('input_qos', value='fast')], [Parameter('robot', value='nonexistent_robot')],
                   [Parameter('payload_mass', value=-2.0)]):
        with pytest.raises(Exception) as exc:
            PkmDynamicsNode(context=ros_context, parameter_overrides=params)
        assert str(exc.value)


def test_payload_change_applies_between_samples(harness_factory):
    from rclpy.parameter import Parameter
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR')
    model = load_model('3RRR')
    states = trajectory(model, 6)
    pub = h.pub(PlatformState, '/platform/state')
    for k in range(3):
        pub.publish(state_msg(states[k], T0 + k))
    assert wait_for(lambda: len(h.efforts) == 3)
    payload = dict(mass=1.5, com=[0.02, -0.01, 0.03], inertia=[0.003, 0.004, 0.005, 0.0, 0.0, 0.0])
    res = h.node.set_parameters([Parameter('payload_mass', value=payload['mass']),
                                 Parameter('payload_com', value=payload['com']),
                                 Parameter('payload_inertia', value=payload['inertia'])])
    assert all(r.successful for r in res)
    for k in range(3, 6):
        pub.publish(state_msg(states[k], T0 + k))
    assert wait_for(lambda: len(h.efforts) == 6)
    loaded = model.with_payload(payload['mass'], payload['com'], payload['inertia'])
    d0, d1 = model.create_data(), loaded.create_data()
    for k, js in enumerate(h.efforts):
        ref = (model if k < 3 else loaded).inverse_dynamics(*states[k], data=d0 if k < 3 else d1)
        np.testing.assert_allclose(js.effort, ref.actuator_efforts, rtol=1e-9, atol=1e-9)
    other = model.inverse_dynamics(*states[4], data=model.create_data()).actuator_efforts
    assert np.max(np.abs(np.array(h.efforts[4].effort) - other)) > 1e-3
