"""Lifecycle, parameters, QoS events, the stream's failure handling and the watchdog."""
import threading
import time

import numpy as np
import pytest

from pkm_dynamics import load_model
from ros_helpers import state_msg, trajectory, wait_for

T0 = 1_700_000_000_000_000_000


def _diag_values(h):
    h.diagnostics.clear()
    h.node.publish_diagnostics()
    assert wait_for(lambda: len(h.diagnostics) >= 1)
    st = h.diagnostics[-1].status[0]
    return st, {kv.key: kv.value for kv in st.values}


def test_lifecycle_transitions_gate_publishing(harness_factory):
    from lifecycle_msgs.msg import State  # noqa: F401  (the message package is a run depend)
    from rclpy.lifecycle import TransitionCallbackReturn as R
    from pkm_dynamics.ros.interfaces import EvaluateInverseDynamics, PlatformState
    h = harness_factory(robot='3RRR', autostart=False, zero_on_shutdown=True)
    n = h.node
    model = load_model('3RRR')
    s = trajectory(model, 3)
    assert n.lifecycle_state == 'unconfigured'
    req = EvaluateInverseDynamics.Request(state=state_msg(s[0], T0))
    res = h.call(EvaluateInverseDynamics, '/pkm_dynamics/evaluate', req)
    assert res.status == res.INTERNAL and 'configure' in res.message
    assert n.trigger_configure() == R.SUCCESS and n.lifecycle_state == 'inactive'
    pub = h.pub(PlatformState, '/platform/state')
    pub.publish(state_msg(s[0], T0))
    assert wait_for(lambda: n.stats.snapshot()['samples_inactive'] == 1)
    assert h.efforts == []
    assert h.call(EvaluateInverseDynamics, '/pkm_dynamics/evaluate', req).status == res.OK
    assert n.trigger_activate() == R.SUCCESS and n.lifecycle_state == 'active'
    pub.publish(state_msg(s[1], T0 + 1))
    assert wait_for(lambda: len(h.efforts) == 1)
    assert n.trigger_deactivate() == R.SUCCESS
    assert wait_for(lambda: len(h.efforts) == 2)          # zero_on_shutdown: one zero command
    assert list(h.efforts[1].effort) == [0.0] * model.dof
    pub.publish(state_msg(s[2], T0 + 2))
    assert wait_for(lambda: n.stats.snapshot()['samples_inactive'] == 2)
    time.sleep(0.1)
    assert len(h.efforts) == 2
    assert n.trigger_cleanup() == R.SUCCESS and n.lifecycle_state == 'unconfigured'


def test_missing_model_fails_configure_with_the_command(ros_context, tmp_path):
    from rclpy.lifecycle import TransitionCallbackReturn as R
    from rclpy.parameter import Parameter
    from pkm_dynamics.ros.node import PkmDynamicsNode, StartupError
    params = [Parameter('robot', value='3RPR'), Parameter('model_dir', value=str(tmp_path))]
    with pytest.raises(StartupError) as exc:
        PkmDynamicsNode(context=ros_context, parameter_overrides=params)
    assert 'pkm-dynamics generate' in str(exc.value) and len(str(exc.value)) <= 500
    n = PkmDynamicsNode(context=ros_context, parameter_overrides=params +
                        [Parameter('autostart', value=False)])
    try:
        assert n.trigger_configure() == R.FAILURE and n.lifecycle_state == 'unconfigured'
        assert not any(tmp_path.iterdir())               # and nothing was generated
    finally:
        n.close()


def test_parameters_sim_time_robot_and_descriptors(harness_factory):
    from rclpy.parameter import Parameter
    h = harness_factory(robot='3RRR')
    n = h.node
    assert n.set_parameters([Parameter('use_sim_time', value=True)])[0].successful
    assert n.get_parameter('use_sim_time').value is True
    assert not n.set_parameters([Parameter('robot', value='6UPS')])[0].successful
    assert n.get_parameter('joint_names').type_ == Parameter.Type.STRING_ARRAY
    assert list(n.get_parameter('joint_names').value) == []   # empty: the definition's names
    assert n.set_parameters([Parameter('joint_names', value=['a', 'b', 'c'])])[0].successful
    d = n.describe_parameter('sync_tolerance')
    assert d.floating_point_range[0].from_value == 0.0 and d.floating_point_range[0].to_value == 1.0
    assert n.describe_parameter('input_qos').read_only
    assert n.describe_parameter('regeneration_memory_mib').integer_range[0].from_value == 64


def test_yaml_and_code_defaults_agree():
    import yaml
    from pathlib import Path
    from pkm_dynamics.ros.params import defaults
    cfg = yaml.safe_load((Path(__file__).resolve().parents[2] / 'config' / 'pkm_dynamics.yaml').read_text())
    assert list(cfg) == ['/**']
    yaml_params = cfg['/**']['ros__parameters']
    code = defaults()
    for k, v in yaml_params.items():
        assert code[k] == v, k


def test_best_effort_publisher_on_state_is_reported(harness_factory):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR')
    h.client.create_publisher(PlatformState, '/platform/state',
                              QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    assert wait_for(lambda: h.node.stats.snapshot()['incompatible_qos'] >= 1, 10)
    _, vals = _diag_values(h)
    assert int(vals['incompatible_qos']) >= 1


def test_stream_callback_failure_is_counted_and_shown(harness_factory, monkeypatch):
    from diagnostic_msgs.msg import DiagnosticStatus
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR')
    model = load_model('3RRR')
    s = trajectory(model, 3)
    real = h.node.stream.process
    calls = []

    def broken(*a):
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError('injected failure')
        return real(*a)
    monkeypatch.setattr(h.node.stream, 'process', broken)
    pub = h.pub(PlatformState, '/platform/state')
    pub.publish(state_msg(s[0], T0))
    assert wait_for(lambda: h.node._runner.errors == 1)
    st, vals = _diag_values(h)
    assert st.level == DiagnosticStatus.ERROR and vals['stream_errors'] == '1'
    assert 'injected failure' in vals['last_stream_error']
    pub.publish(state_msg(s[1], T0 + 1))                      # the stream goes on
    assert wait_for(lambda: len(h.efforts) == 1)


def test_watchdog_error_when_samples_are_not_served(harness_factory, monkeypatch):
    from diagnostic_msgs.msg import DiagnosticStatus
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR')
    s = trajectory(load_model('3RRR'), 2)
    release = threading.Event()
    real = h.node.stream.process

    def stuck(*a):
        release.wait(5)
        return real(*a)
    monkeypatch.setattr(h.node.stream, 'process', stuck)
    h.diagnostics.clear()
    h.pub(PlatformState, '/platform/state').publish(state_msg(s[0], T0))
    try:
        assert wait_for(lambda: any(d.status[0].level == DiagnosticStatus.ERROR
                                    for d in h.diagnostics), 2.0)
    finally:
        release.set()
    err = [d.status[0] for d in h.diagnostics if d.status[0].level == DiagnosticStatus.ERROR][0]
    assert 'not served' in err.message
    assert wait_for(lambda: len(h.efforts) == 1)
    assert wait_for(lambda: h.node._watchdog.problem == '')


def test_leg_joint_states_have_the_efforts_stamp(harness_factory):
    from sensor_msgs.msg import JointState
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='6UPS')
    got = []
    sub = h.client.create_subscription(JointState, '/pkm_dynamics/leg_joint_states', got.append, 100)
    from ros_helpers import wait_matched
    wait_matched([sub])
    model = load_model('6UPS')
    s = trajectory(model, 2)[1]
    h.pub(PlatformState, '/platform/state').publish(state_msg(s, T0))
    # two messages per sample (at most 50 Hz for the second): the leg joints with velocities, and
    # the coupling-row angles (positions only; test_leg_joint_states.py checks them)
    assert wait_for(lambda: len(got) == 2 and len(h.efforts) == 1)
    r = model.inverse_dynamics(*s, data=model.create_data())
    (legs,) = [m for m in got if m.velocity]
    assert all(m.header.stamp == h.efforts[0].header.stamp for m in got)
    n_legs, n_j = r.leg_joint_positions.shape
    assert len(legs.name) == n_legs * n_j and legs.name[0] == 'leg1_q1'
    np.testing.assert_allclose(legs.position, np.ravel(r.leg_joint_positions), atol=1e-12)
    np.testing.assert_allclose(legs.velocity, np.ravel(r.leg_joint_velocities), atol=1e-9)


def test_record_path_never_overwrites(ros_context, tmp_path):
    from rclpy.parameter import Parameter
    from pkm_dynamics.ros.node import PkmDynamicsNode, StartupError
    load_model('3RRR')
    old = tmp_path / 'old.mcap'
    old.write_bytes(b'precious' * 1000)
    with pytest.raises(StartupError, match='refusing to overwrite'):
        PkmDynamicsNode(context=ros_context, parameter_overrides=[
            Parameter('robot', value='3RRR'), Parameter('record_path', value=str(old))])
    assert old.read_bytes() == b'precious' * 1000


def test_recorder_stamps_with_the_node_clock(harness_factory, tmp_path):
    """use_sim_time: the recording's log times follow /clock, not the wall clock."""
    from mcap.reader import make_reader
    from rosgraph_msgs.msg import Clock
    from pkm_dynamics.ros.interfaces import PlatformState
    path = tmp_path / 'sim.mcap'
    h = harness_factory(robot='3RRR', record_path=str(path), use_sim_time=True)
    clock = h.pub(Clock, '/clock')
    from builtin_interfaces.msg import Time
    clock.publish(Clock(clock=Time(sec=42)))
    assert wait_for(lambda: h.node.get_clock().now().nanoseconds == 42 * 10**9)
    s = trajectory(load_model('3RRR'), 2)[1]
    h.pub(PlatformState, '/platform/state').publish(state_msg(s, T0))
    assert wait_for(lambda: len(h.efforts) == 1)
    h.node.close()
    with open(path, 'rb') as f:
        times = {m.log_time for _, _, m in make_reader(f).iter_messages()}
    assert times == {42 * 10**9}


def test_dropped_input_is_counted_with_input_qos_latest(harness_factory):
    """A burst into a KEEP_LAST 1 input loses samples; every one of them is
    counted (publication sequence gaps), so served + lost == sent, and /diagnostics shows it."""
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='6UPS', input_qos='latest')
    s = trajectory(load_model('6UPS'), 50)
    pub = h.pub(PlatformState, '/platform/state')
    snap = h.node.stats.snapshot
    pub.publish(state_msg(s[0], T0))         # gaps count from the first message taken
    assert wait_for(lambda: snap()['samples_in'] == 1)
    n = 2000
    for k in range(1, n):
        pub.publish(state_msg(s[k % 50], T0 + k))
    assert wait_for(lambda: snap()['samples_in'] + snap()['input_lost'] >= n - 1, 20), (
        snap()['samples_in'], snap()['input_lost'], h.node._runner.gaps)
    time.sleep(0.2)
    st = snap()
    assert st['input_lost'] > 0
    # the very last sample can still be in flight when the burst ends: allow it, never more
    assert n - 1 <= st['samples_in'] + st['input_lost'] <= n
    _, vals = _diag_values(h)
    assert int(vals['input_lost']) == st['input_lost']


def test_publisher_of_another_type_on_state_is_logged(harness_factory, monkeypatch):
    """The stream nodes carry no event handlers; the once-a-second graph check names a publisher
    the subscription cannot hear because of its type (once, not every second)."""
    from std_msgs.msg import String
    h = harness_factory(robot='3RRR')
    warned = []
    real = h.node.get_logger()

    class Logger:
        def __getattr__(self, name):
            return getattr(real, name)

        def warn(self, text, **kw):
            warned.append(text)
    monkeypatch.setattr(h.node, 'get_logger', lambda: Logger())
    import rclpy
    from rclpy.context import Context
    ctx = Context()        # a participant of its own: DDS refuses two types on one topic in one
    rclpy.init(context=ctx, domain_id=h.node.context.get_domain_id())
    try:
        other = rclpy.create_node('string_publisher', context=ctx)
        other.create_publisher(String, '/platform/state', 10)
        assert wait_for(lambda: any('another type' in w for w in warned), 10), warned
        (line,) = [w for w in warned if 'another type' in w]
        assert 'std_msgs/msg/String' in line and '/platform/state' in line
        assert 'string_publisher' in line
        time.sleep(2.2)
        assert len([w for w in warned if 'another type' in w]) == 1
        other.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)
