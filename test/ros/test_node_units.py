"""Pure-Python parts of the node: parameter validation, conversions, throttle; and the node's
last lines of defence (NaN results, unexpected exceptions) with a real rclpy node."""
import math
import time

import numpy as np
import pytest

from pkm_dynamics.ros import params
from pkm_dynamics.ros.convert import SampleError, finite_lists, state_vectors
from pkm_dynamics.ros.stats import REASONS, Stats, Throttle
from ros_helpers import state_msg, trajectory, wait_for

T0 = 1_700_000_000_000_000_000


@pytest.mark.parametrize('name,value', [
    ('robot', ''), ('robot', 'a\nb'), ('base_frame', 'has space'), ('base_frame', '/base'),
    ('input_qos', 'system_default'), ('sync_tolerance', 2.0), ('sync_tolerance', math.inf),
    ('effort_command_topic', 'bad topic'), ('effort_command_topic', '/x//y'),
    ('joint_names', ['ok', '9bad']), ('joint_names', 'notalist'), ('zero_on_shutdown', 1),
    ('payload_mass', True), ('payload_mass', -0.1), ('payload_com', [0, 0, math.nan]),
    ('payload_inertia', [0.1, 0.1, 0.1, 0, 0]), ('payload_inertia', [-1, 1, 1, 0, 0, 0]),
    ('realtime_priority', -1), ('realtime_priority', 100), ('realtime_priority', 50.0),
    ('realtime_priority', True), ('cpu_dma_latency_us', -2), ('cpu_dma_latency_us', '0'),
    ('values_file', 'a\nb'), ('values_file', 3), ('values_file', ['a.yaml']),
])
def test_bad_values_refused(name, value):
    with pytest.raises(ValueError) as exc:
        params.validate(name, value)
    assert name in str(exc.value)


def test_good_values_and_defaults():
    d = params.defaults()
    for name, value in d.items():
        params.validate(name, value)
    assert params.validate('joint_names', ['']) == []
    assert params.validate('effort_command_topic', '/effort_controller/commands')
    assert params.validate('payload_inertia', [0.01, 0.02, 0.025, 0.001, 0, 0])[1] == 0.02
    assert params.validate('sync_tolerance', 0) == 0.0
    with pytest.raises(ValueError):
        params.validate('no_such_parameter', 1)


class _V:
    def __init__(self, x=0.0, y=0.0, z=0.0, w=None):
        self.x, self.y, self.z = x, y, z
        if w is not None:
            self.w = w


class _Pose:
    def __init__(self, pos, quat):
        self.position, self.orientation = _V(*pos), _V(*quat)


class _Twist:
    def __init__(self, lin=(0, 0, 0), ang=(0, 0, 0)):
        self.linear, self.angular = _V(*lin), _V(*ang)


def test_state_vectors_checks_and_normalises():
    pos, quat, v, w, a, dw = state_vectors(_Pose((1, 2, 3), (0, 0, 0, 1 + 5e-7)),
                                           _Twist((1, 0, 0)), _Twist((0, 0, 0), (0, 0, 5)))
    assert pos == [1, 2, 3] and quat == [0, 0, 0, 1.0] and v == [1, 0, 0] and dw == [0, 0, 5]
    for q in ((0, 0, 0, 0), (0, 0, 0, 2.0), (0, 0, 0, 1 + 2e-6)):
        with pytest.raises(SampleError) as e:
            state_vectors(_Pose((0, 0, 0), q), _Twist(), _Twist())
        assert e.value.reason == 'bad_quaternion'
    with pytest.raises(SampleError) as e:
        state_vectors(_Pose((0, 0, 0), (0, 0, 0, 1)), _Twist((0, math.nan, 0)), _Twist())
    assert e.value.reason == 'non_finite' and 'twist.linear' in str(e.value)
    # finite values whose sum overflows are still finite
    big = 1.7e308
    out = state_vectors(_Pose((big, big, 0), (0, 0, 0, 1)), _Twist(), _Twist())
    assert out[0][0] == big
    assert finite_lists([big, big], [1.0]) and not finite_lists([1.0, math.inf])


def test_throttle():
    t = Throttle(0.05)
    assert t('a') == 0 and t('a') is None and t('a') is None and t('b') == 0
    time.sleep(0.06)
    assert t('a') == 2


def test_stats_counters():
    s = Stats()
    s.reject('frame_id')
    s.reject('unmatched', 3)
    s.latency(0.002)
    s.latency(0.001)
    snap = s.snapshot()
    assert snap['rejected_total'] == 4 and set(REASONS) <= set(snap['rejected'])
    assert snap['last_latency'] == 0.001 and snap['worst_latency'] == 0.002
    assert s.rejected_since_last_report() == 4 and s.rejected_since_last_report() == 0


class _NaNModel:
    """Wraps a real model but returns NaN efforts (a library bug the node must not publish)."""

    def __init__(self, model, mode):
        self._m, self._mode = model, mode

    def __getattr__(self, k):
        return getattr(self._m, k)

    def with_payload(self, *payload):     # the stream core applies the payload to a base model
        return _NaNModel(self._m.with_payload(*payload), self._mode)

    def inverse_dynamics(self, *args, **kw):
        if self._mode == 'raise':
            raise ZeroDivisionError('boom')
        r = self._m.inverse_dynamics(*args, **kw)
        r.actuator_efforts = r.actuator_efforts * math.nan
        return r

    def inverse_dynamics_into(self, data, out, *args):     # the stream's lean call
        if self._mode == 'raise':
            raise ZeroDivisionError('boom')
        self._m.inverse_dynamics_into(data, out, *args)
        out[self._m.out_layout['actuator_efforts']] = math.nan
        return out


@pytest.mark.parametrize('mode,reason', [('nan', 'non_finite_output'), ('raise', 'internal_error')])
def test_node_never_publishes_nan_nor_crashes(harness_factory, mode, reason):
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR')
    real = h.node.stream.base
    good = trajectory(real, 2)
    h.node.stream.install(_NaNModel(real, mode))
    pub = h.pub(PlatformState, '/platform/state')
    pub.publish(state_msg(good[0], T0))
    assert wait_for(lambda: h.node.stats.snapshot()['rejected'][reason] == 1)   # counted after samples_in
    h.node.stream.install(real)
    pub.publish(state_msg(good[1], T0 + 1))
    assert wait_for(lambda: len(h.efforts) == 1)
    assert all(np.isfinite(h.efforts[0].effort))
    assert h.node.stats.snapshot()['rejected_total'] == 1


def test_platform_state_from_cdr_reads_what_rclpy_serializes():
    """The raw platform/state path reads header and the 19 floats straight from the CDR: equal
    to rclpy's own deserialization for frame ids of every length mod 8 (alignment), non-ASCII
    text, extreme values; a truncated buffer or garbage is a ValueError, never a wrong state."""
    import random
    from rclpy.serialization import deserialize_message, serialize_message
    from pkm_dynamics.ros.convert import flat_state, platform_state_from_cdr
    from pkm_dynamics.ros.interfaces import PlatformState
    rnd = random.Random(7)
    for k, frame in enumerate(['', 'b', 'base', 'base_lnk', 'base_link', 'wörld/β', 'x' * 61]):
        m = PlatformState()
        m.header.frame_id = frame
        m.header.stamp.sec, m.header.stamp.nanosec = rnd.randrange(-2**31, 2**31), rnd.randrange(2**32)
        vals = [rnd.uniform(-1e3, 1e3) for _ in range(19)]
        vals[k % 19] = (math.nan, math.inf, -0.0, 1.7e308, 5e-324, -math.inf, 0.1)[k]
        (m.pose.position.x, m.pose.position.y, m.pose.position.z, m.pose.orientation.x,
         m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w,
         m.twist.linear.x, m.twist.linear.y, m.twist.linear.z, m.twist.angular.x,
         m.twist.angular.y, m.twist.angular.z, m.accel.linear.x, m.accel.linear.y,
         m.accel.linear.z, m.accel.angular.x, m.accel.angular.y, m.accel.angular.z) = vals
        data = serialize_message(m)
        header, values = platform_state_from_cdr(data)
        ref = deserialize_message(data, PlatformState)
        assert header == ref.header and header.frame_id == frame
        expected = flat_state(ref.pose, ref.twist, ref.accel)
        assert len(values) == 19
        assert all((a == b and math.copysign(1, a) == math.copysign(1, b)) or
                   (math.isnan(a) and math.isnan(b)) for a, b in zip(values, expected))
        for cut in (3, 15, len(data) - 1):
            with pytest.raises(ValueError):
                platform_state_from_cdr(data[:cut])
    with pytest.raises(ValueError):
        platform_state_from_cdr(b'\x01\x00\x00\x00' + bytes(40))    # not plain LE CDR: rclpy refuses
