"""Bad input: nothing published for the sample, the node stays alive, the right counter moves."""
import math

import numpy as np
import pytest

from pkm_dynamics import load_model
from ros_helpers import reference_results, state_msg, trajectory, wait_for

T0 = 1_700_000_000_000_000_000


def _bad(kind, good):
    pos, quat, v, w, a, dw = [list(x) for x in good]
    frame = 'base'
    if kind == 'frame_id':
        frame = 'world'
    elif kind == 'nan_position':
        pos[0] = math.nan
    elif kind == 'inf_accel':
        dw[2] = math.inf
    elif kind == 'zero_quaternion':
        quat = [0.0, 0.0, 0.0, 0.0]
    elif kind == 'dof_position':          # 3RRR: z is fixed
        pos[2] = 0.01
    elif kind == 'dof_rotation':          # 3RRR: rotation about x is not free
        quat = [math.sin(0.05), 0.0, 0.0, math.cos(0.05)]
    elif kind == 'dof_twist':
        w[0] = 0.1
    elif kind == 'unreachable':           # far outside the workspace: IK fails
        pos[0] = 5.0
    else:
        raise AssertionError(kind)
    return (pos, quat, v, w, a, dw), frame


CASES = {
    'frame_id': 'frame_id',
    'nan_position': 'non_finite',
    'inf_accel': 'non_finite',
    'zero_quaternion': 'bad_quaternion',
    'dof_position': 'invalid_state',
    'dof_rotation': 'invalid_state',
    'dof_twist': 'invalid_state',
    'unreachable': 'ik_failure',
}


def test_every_bad_sample_dropped_and_counted(harness_factory):
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR')
    model = load_model('3RRR')
    good = trajectory(model, len(CASES) + 1)
    pub = h.pub(PlatformState, '/platform/state')
    expected = {}
    sent_good = []
    stamp = T0
    # good, bad, good, bad, ... : each bad sample between two good ones
    for k, (case, reason) in enumerate(CASES.items()):
        pub.publish(state_msg(good[k], stamp))
        sent_good.append((stamp, good[k]))
        stamp += 5_000_000
        bad, frame = _bad(case, good[k])
        pub.publish(state_msg(bad, stamp, frame=frame))
        stamp += 5_000_000
        expected[reason] = expected.get(reason, 0) + 1
        n_good = len(sent_good)
        assert wait_for(lambda: len(h.efforts) >= n_good and
                        h.node.stats.snapshot()['samples_in'] == 2 * n_good and
                        h.node.stats.snapshot()['rejected'][reason] == expected[reason]), case
    pub.publish(state_msg(good[-1], stamp))
    sent_good.append((stamp, good[-1]))
    assert wait_for(lambda: len(h.efforts) == len(sent_good))
    st = h.node.stats.snapshot()
    for reason in st['rejected']:
        assert st['rejected'][reason] == expected.get(reason, 0), reason
    assert st['samples_out'] == len(sent_good)
    assert st['samples_in'] == len(sent_good) + len(CASES)
    # only the good samples were published, in order, with the library's values and no NaN
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in h.efforts]
    assert stamps == [s for s, _ in sent_good]
    for m in h.efforts:
        assert all(math.isfinite(x) for x in list(m.effort) + list(m.position) + list(m.velocity))
    ref = reference_results(model, [g for _, g in sent_good])
    for m, r in zip(h.efforts, ref):
        np.testing.assert_allclose(m.effort, r.actuator_efforts, rtol=1e-9, atol=1e-9)


def test_singular_pose_counted(harness_factory):
    """6UPS with the platform in the base plane: a parallel singularity, never a crash."""
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='6UPS')
    model = load_model('6UPS')
    good = trajectory(model, 2)
    pub = h.pub(PlatformState, '/platform/state')
    pos, quat, v, w, a, dw = good[0]
    bad = ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], v, w, a, dw)
    with pytest.raises(Exception) as exc:
        model.inverse_dynamics(*bad, data=model.create_data())
    assert exc.value.reason == 'singular'
    pub.publish(state_msg(bad, T0))
    pub.publish(state_msg(good[1], T0 + 5_000_000))
    assert wait_for(lambda: len(h.efforts) == 1 and h.node.stats.snapshot()['samples_in'] == 2)
    st = h.node.stats.snapshot()
    assert st['rejected']['singular'] == 1
    assert st['rejected_total'] == 1
    assert h.efforts[0].header.stamp.nanosec == (T0 + 5_000_000) % 10**9


def test_one_quaternion_rule(harness_factory):
    """The library's rule: |norm - 1| <= QUATERNION_TOLERANCE is normalised and
    gives the unit quaternion's result; norm 2, 1000 or 1e-5 are rejected as bad_quaternion."""
    from pkm_dynamics.runtime.model import QUATERNION_TOLERANCE
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR')
    model = load_model('3RRR')
    s = trajectory(model, 2)[1]
    pub = h.pub(PlatformState, '/platform/state')
    stamp = T0
    for scale in (2.0, 1000.0, 1e-5, 1 + 3 * QUATERNION_TOLERANCE):
        pub.publish(state_msg((s[0], [scale * c for c in s[1]]) + s[2:], stamp))
        stamp += 1
    near = 1 + 0.5 * QUATERNION_TOLERANCE
    pub.publish(state_msg((s[0], [near * c for c in s[1]]) + s[2:], stamp))
    assert wait_for(lambda: len(h.efforts) == 1)
    assert wait_for(lambda: h.node.stats.snapshot()['rejected']['bad_quaternion'] == 4)
    ref = reference_results(model, [s])[0]
    np.testing.assert_allclose(h.efforts[0].effort, ref.actuator_efforts, rtol=1e-9, atol=1e-9)


def test_diagnostics_report_counters(harness_factory):
    from pkm_dynamics.ros.interfaces import PlatformState
    from diagnostic_msgs.msg import DiagnosticStatus
    h = harness_factory(robot='3RRR')
    model = load_model('3RRR')
    good = trajectory(model, 1)[0]
    pub = h.pub(PlatformState, '/platform/state')
    pub.publish(state_msg(good, T0))
    pub.publish(state_msg(good, T0 + 1, frame='map'))
    assert wait_for(lambda: h.node.stats.snapshot()['samples_in'] == 2 and
                    h.node.stats.snapshot()['rejected']['frame_id'] == 1)
    h.diagnostics.clear()
    h.node.publish_diagnostics()
    assert wait_for(lambda: len(h.diagnostics) >= 1)
    st = h.diagnostics[-1].status[0]
    vals = {kv.key: kv.value for kv in st.values}
    assert st.hardware_id == '3RRR' and vals['model'] == '3RRR'
    assert vals['structure_sha256'] == model.structure_sha256
    assert vals['samples_in'] == '2' and vals['samples_out'] == '1'
    assert vals['rejected_frame_id'] == '1' and vals['rejected_non_finite'] == '0'
    assert float(vals['last_latency_ms']) > 0
    assert float(vals['worst_latency_ms']) >= float(vals['last_latency_ms'])
    assert vals['regeneration'].startswith('idle')
    assert st.level == DiagnosticStatus.WARN     # a rejection in this period
    # the 1 Hz timer publishes on its own
    h.diagnostics.clear()
    assert wait_for(lambda: len(h.diagnostics) >= 1, 3.0)
