"""Streaming: platform/state and the three stamped topics give the library's efforts exactly."""
import numpy as np
import pytest

from pkm_dynamics import load_model
from ros_helpers import part_msgs, reference_results, state_msg, trajectory, wait_for

T0 = 1_700_000_000_000_000_000


def check_against_library(h, model, states, received):
    ref = reference_results(model, states)
    assert len(received) == len(states)
    received = sorted(received, key=lambda m: (m.header.stamp.sec, m.header.stamp.nanosec))
    for k, (js, r) in enumerate(zip(received, ref)):
        assert js.header.stamp.sec * 10**9 + js.header.stamp.nanosec == T0 + k * 5_000_000
        assert list(js.name) == list(model.actuator_names)
        np.testing.assert_allclose(js.effort, r.actuator_efforts, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(js.position, r.actuator_positions, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(js.velocity, r.actuator_velocities, rtol=1e-9, atol=1e-12)
    # a moving robot: the efforts change along the trajectory (the comparison is not vacuous)
    e = np.array([js.effort for js in received])
    assert np.ptp(e, axis=0).max() > 1e-3


@pytest.mark.parametrize('robot', ['3RRR', '6UPS'])
def test_state_topic_matches_library(harness_factory, robot):
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot=robot)
    model = load_model(robot)
    states = trajectory(model, 40)
    pub = h.pub(PlatformState, '/platform/state')
    for k, s in enumerate(states):
        pub.publish(state_msg(s, T0 + k * 5_000_000))
    assert wait_for(lambda: len(h.efforts) >= len(states), 20)
    check_against_library(h, model, states, h.efforts)
    st = h.node.stats.snapshot()
    assert st['samples_in'] == st['samples_out'] == len(states)
    assert st['rejected_total'] == 0


@pytest.mark.parametrize('robot', ['3RRR', '6UPS'])
def test_three_topics_match_library(harness_factory, robot):
    from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
    h = harness_factory(robot=robot)
    model = load_model(robot)
    states = trajectory(model, 40)
    pp = h.pub(PoseStamped, '/platform/pose')
    pt = h.pub(TwistStamped, '/platform/twist')
    pa = h.pub(AccelStamped, '/platform/accel')
    for k, s in enumerate(states):
        p, t, a = part_msgs(s, T0 + k * 5_000_000)
        # vary the arrival order; the matcher pairs by stamp
        order = [(pp, p), (pt, t), (pa, a)]
        for pub, m in (order if k % 2 else order[::-1]):
            pub.publish(m)
    assert wait_for(lambda: len(h.efforts) >= len(states), 20)
    check_against_library(h, model, states, h.efforts)
    st = h.node.stats.snapshot()
    assert st['samples_out'] == len(states) and st['rejected_total'] == 0


def test_sync_tolerance_pairs_near_stamps_and_counts_unmatched(harness_factory):
    from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
    h = harness_factory(robot='3RRR', sync_tolerance=0.001)
    model = load_model('3RRR')
    states = trajectory(model, 3)
    pp = h.pub(PoseStamped, '/platform/pose')
    pt = h.pub(TwistStamped, '/platform/twist')
    pa = h.pub(AccelStamped, '/platform/accel')
    p, t, a = part_msgs(states[0], T0)
    t.header.stamp.nanosec += 400_000          # 0.4 ms off: within tolerance
    a.header.stamp.nanosec += 900_000
    for pub, m in ((pp, p), (pt, t), (pa, a)):
        pub.publish(m)
    assert wait_for(lambda: len(h.efforts) == 1)
    assert h.efforts[0].header.stamp == p.header.stamp     # output carries the pose's stamp
    # a pose and a twist whose accel never comes, then a later complete set far beyond max age
    p2, t2, _ = part_msgs(states[1], T0 + 10_000_000)
    pp.publish(p2)
    pt.publish(t2)
    p3, t3, a3 = part_msgs(states[2], T0 + 2_000_000_000)
    for pub, m in ((pp, p3), (pt, t3), (pa, a3)):
        pub.publish(m)
    assert wait_for(lambda: len(h.efforts) == 2)
    assert wait_for(lambda: h.node.stats.snapshot()['rejected']['unmatched'] == 2)
    st = h.node.stats.snapshot()
    assert st['samples_out'] == 2 and st['rejected_total'] == 2


def test_effort_command_topic_and_joint_names(harness_factory):
    from std_msgs.msg import Float64MultiArray
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR', effort_command_topic='/effort_controller/commands',
                        joint_names=['a1', 'a2', 'a3'], zero_on_shutdown=True)
    cmds = []
    sub = h.client.create_subscription(Float64MultiArray, '/effort_controller/commands',
                                       cmds.append, 10)
    from ros_helpers import wait_matched
    wait_matched([sub])
    model = load_model('3RRR')
    states = trajectory(model, 2)
    pub = h.pub(PlatformState, '/platform/state')
    pub.publish(state_msg(states[0], T0))
    assert wait_for(lambda: len(cmds) == 1 and len(h.efforts) == 1)
    assert list(h.efforts[0].name) == ['a1', 'a2', 'a3']
    ref = reference_results(model, states[:1])[0]
    np.testing.assert_allclose(cmds[0].data, ref.actuator_efforts, rtol=1e-9)
    # zero_on_shutdown: one zero command when the node stops
    h.node.close()
    assert wait_for(lambda: len(cmds) == 2)
    assert list(cmds[1].data) == [0.0, 0.0, 0.0]
    assert wait_for(lambda: len(h.efforts) == 2)
    assert list(h.efforts[1].effort) == [0.0, 0.0, 0.0]


def test_sensor_data_qos_accepts_best_effort_publisher(harness_factory):
    from rclpy.qos import qos_profile_sensor_data
    from pkm_dynamics.ros.interfaces import PlatformState
    from ros_helpers import wait_matched
    h = harness_factory(robot='3RRR', input_qos='sensor_data')
    model = load_model('3RRR')
    states = trajectory(model, 5)
    pub = h.client.create_publisher(PlatformState, '/platform/state', qos_profile_sensor_data)
    wait_matched([pub])
    for k, s in enumerate(states):
        pub.publish(state_msg(s, T0 + k * 5_000_000))
        assert wait_for(lambda: len(h.efforts) == k + 1), k   # one at a time: best effort
    check_against_library(h, model, states, h.efforts)


def test_three_topics_frame_mismatch_counted(harness_factory):
    from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
    h = harness_factory(robot='3RRR')
    model = load_model('3RRR')
    states = trajectory(model, 2)
    pp = h.pub(PoseStamped, '/platform/pose')
    pt = h.pub(TwistStamped, '/platform/twist')
    pa = h.pub(AccelStamped, '/platform/accel')
    p, t, a = part_msgs(states[0], T0)
    t.header.frame_id = 'odom'                  # only the twist is in the wrong frame
    for pub, m in ((pp, p), (pt, t), (pa, a)):
        pub.publish(m)
    p, t, a = part_msgs(states[1], T0 + 5_000_000)
    for pub, m in ((pp, p), (pt, t), (pa, a)):
        pub.publish(m)
    assert wait_for(lambda: len(h.efforts) == 1)
    assert wait_for(lambda: h.node.stats.snapshot()['samples_in'] == 2 and
                    h.node.stats.snapshot()['rejected_total'] == 1)   # counted after samples_in
    st = h.node.stats.snapshot()
    assert st['rejected']['frame_id'] == 1
    assert h.efforts[0].header.stamp.nanosec == (T0 + 5_000_000) % 10**9


def test_state_lane_waits_on_platform_state_alone(harness_factory):
    """The executor serving platform/state waits on that one subscription
    and no event handler (each idle entity is polled for every message); the matched triple is
    served by a stream node of its own."""
    h = harness_factory(robot='3RRR')
    client = h.client
    ns = '/'
    subs = lambda name: sorted(t for t, _ in client.get_subscriber_names_and_types_by_node(name, ns))  # noqa: E731
    assert wait_for(lambda: subs('pkm_dynamics_stream') == ['/platform/state'])
    assert wait_for(lambda: subs('pkm_dynamics_stream_parts') == ['/platform/accel', '/platform/pose',
                                                                  '/platform/twist'])
    assert list(h.node._runner.node.waitables) == []


def test_state_and_parts_served_at_once_stay_exact(harness_factory):
    """Both lanes call the node's one stream workspace (Data, result buffer): samples that
    arrive on platform/state and on the triple at the same time are each computed alone."""
    import threading
    from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='6UPS')
    model = load_model('6UPS')
    n = 150
    states = trajectory(model, 2 * n)
    ps = h.pub(PlatformState, '/platform/state')
    pp, pt, pa = (h.pub(t, f'/platform/{k}') for t, k in ((PoseStamped, 'pose'),
                                                           (TwistStamped, 'twist'), (AccelStamped, 'accel')))

    def state_side():
        for k in range(0, 2 * n, 2):
            ps.publish(state_msg(states[k], T0 + k * 5_000_000))

    def parts_side():
        for k in range(1, 2 * n, 2):
            for pub, m in zip((pp, pt, pa), part_msgs(states[k], T0 + k * 5_000_000)):
                pub.publish(m)
    threads = [threading.Thread(target=f) for f in (state_side, parts_side)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert wait_for(lambda: len(h.efforts) >= 2 * n, 30), len(h.efforts)
    check_against_library(h, model, states, h.efforts)
