"""The node's stream core without ROS (pkm_dynamics.ros.stream_core): results against the
library's own inverse_dynamics, every rejection reason, one Model per active model, model swaps
between samples and the pose/twist/accel matcher. No rclpy here (a test checks it stays so)."""
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.ros.stream_core import InverseDynamicsStream, Rejected, Sample

ROBOTS = Path(__file__).resolve().parent / 'robots'
PAYLOAD = (1.5, (0.01, -0.02, 0.03), (0.02, 0.02, 0.03, 0.0, 0.0, 0.0))


def states(model, n, dt=0.01):
    """19-float samples of a small motion around home in the free axes (rz rotation if free)."""
    free = set(model.platform_dof)
    home = np.asarray(model.home_position, float)
    lin = np.array([c in free for c in 'xyz'], float)
    out = []
    for k in range(n):
        t = k * dt
        pos = home + lin * 0.01 * np.sin(3 * t)
        v = lin * 0.03 * np.cos(3 * t)
        a = -lin * 0.09 * np.sin(3 * t)
        th = 0.03 * math.sin(2 * t) if 'rz' in free else 0.0
        thd = 0.06 * math.cos(2 * t) if 'rz' in free else 0.0
        quat = [0.0, 0.0, math.sin(th / 2), math.cos(th / 2)]
        out.append(tuple(pos) + tuple(quat) + tuple(v) + (0.0, 0.0, thd) + tuple(a) +
                   (0.0, 0.0, 0.0))
    return out


def split(values):
    v = list(values)
    return v[0:3], v[3:7], v[7:10], v[10:13], v[13:16], v[16:19]


@pytest.mark.parametrize('robot', ['6UPS', '3RRR', str(ROBOTS / '3PRR.yaml')])
def test_samples_equal_the_library_with_the_payload(robot):
    base = load_model(robot)
    core = InverseDynamicsStream(base, payload=PAYLOAD)
    reference = base.with_payload(*PAYLOAD)
    data = reference.create_data()
    for values in states(base, 20):
        out = core.process('base', values)
        assert isinstance(out, Sample), out
        r = reference.inverse_dynamics(*split(values), data=data)
        np.testing.assert_allclose(out.effort, r.actuator_efforts, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(out.position, r.actuator_positions, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(out.legs_q, r.leg_joint_positions.ravel(), atol=1e-10)
        assert out.names == list(base.actuator_names)
    s = core.stats.snapshot()
    assert (s['samples_in'], s['samples_out'], s['rejected_total']) == (20, 20, 0)


def test_every_rejection_has_its_reason_and_never_raises():
    base = load_model('6UPS')
    core = InverseDynamicsStream(base, base_frame='base')
    good = states(base, 1)[0]
    nan = (math.nan,) + good[1:]
    bad_quat = good[:3] + (0.0, 0.0, 0.0, 2.0) + good[7:]
    singular = (0.0, 0.0, 0.0) + good[3:]            # the platform in the base plane
    cases = [('world', good, 'frame_id'), ('base', nan, 'non_finite'),
             ('base', bad_quat, 'bad_quaternion'), ('base', singular, None)]
    for frame, values, reason in cases:
        out = core.process(frame, values)
        assert isinstance(out, Rejected), (frame, reason)
        if reason is not None:
            assert out.reason == reason, out
        assert '\n' not in out.detail and len(out.detail) < 500
    assert core.process('base', good, other_frame_ids=('base', 'map')).reason == 'frame_id'
    assert isinstance(core.process('base', good), Sample)      # the stream goes on
    assert core.stats.snapshot()['rejected_total'] == 5


class CountingBase:
    """A base model that counts the Models made from it (with_payload)."""

    def __init__(self, model):
        self.model, self.made = model, 0

    def __getattr__(self, name):
        return getattr(self.model, name)

    def with_payload(self, *payload):
        self.made += 1
        return self.model.with_payload(*payload)


def test_one_model_per_active_model_and_swaps_between_samples():
    base = CountingBase(load_model('3RRR'))
    core = InverseDynamicsStream(base)
    samples = states(base.model, 3)
    first = core.process('base', samples[0])
    assert base.made == 1 and first.model is core.model
    core.set_payload((0.0, (0.0, 0.0, 0.0), (0.0,) * 6))        # unchanged: no new Model
    assert base.made == 1
    core.set_payload(PAYLOAD)
    assert base.made == 2                                        # one Model, shared by all users
    second = core.process('base', samples[1])
    assert second.model is core.model and second.model is not first.model
    assert core.stats.snapshot()['model_swaps'] == 1
    heavier = CountingBase(load_model('3RRR').with_values(gravity=[0.0, 0.0, -20.0]))
    core.install(heavier)
    assert heavier.made == 1 and core.base is heavier
    third = core.process('base', samples[2])
    ref = heavier.model.with_payload(*PAYLOAD).inverse_dynamics(*split(samples[2]))
    np.testing.assert_allclose(third.effort, ref.actuator_efforts, rtol=1e-10, atol=1e-10)
    model, r = core.evaluate('base', samples[2])
    assert model is core.model
    np.testing.assert_allclose(r.actuator_efforts, ref.actuator_efforts, rtol=1e-10, atol=1e-10)


def test_joint_names_override_and_refusal():
    base = load_model('3RRR')
    core = InverseDynamicsStream(base, joint_names=['a', 'b', 'c'])
    assert core.process('base', states(base, 1)[0]).names == ['a', 'b', 'c']
    with pytest.raises(ValueError, match='joint_names'):
        core.set_settings('base', ['a', 'b'], 0.0)
    with pytest.raises(ValueError, match='joint_names'):
        InverseDynamicsStream(base, joint_names=['a'])


def test_triple_is_matched_and_losses_counted():
    base = load_model('3RRR')
    core = InverseDynamicsStream(base, sync_tolerance=0.001)
    t = 1_700_000_000_000_000_000
    assert core.add_part('pose', t, 'p') == (None, [])
    assert core.add_part('twist', t + 500_000, 't') == (None, [])
    matched, rejected = core.add_part('accel', t, 'a')
    assert matched == {'pose': 'p', 'twist': 't', 'accel': 'a'} and rejected == []
    core.add_part('pose', t + 10**6, 'lonely')
    matched, rejected = core.add_part('pose', t + 10**9, 'later')      # the lonely one ages out
    assert matched is None and [r.reason for r in rejected] == ['unmatched']
    assert core.stats.snapshot()['rejected']['unmatched'] == 1


def test_the_core_imports_no_ros():
    code = ('import sys, pkm_dynamics.ros.stream_core; '
            'sys.exit(int(any(m.split(".")[0] in ("rclpy", "rosidl_runtime_py") for m in sys.modules)))')
    assert subprocess.run([sys.executable, '-c', code]).returncode == 0
