"""The node with a redundantly actuated robot (test/robots/redundant/4RRR.yaml, 4 actuators for 3
DOF): every actuator in the JointState, the library's efforts, and the run-time
``actuator_preload`` parameter (applied between samples; a preload that does not fit is refused
with a reason and the old one stays)."""
from pathlib import Path

import numpy as np

from pkm_dynamics import load_model
from ros_helpers import state_msg, trajectory, wait_for

T0 = 1_700_000_000_000_000_000
PLANAR = str(Path(__file__).resolve().parents[1] / 'robots' / 'redundant' / '4RRR.yaml')


def _stream(h, model, states, k0, preload=None):
    from pkm_dynamics.ros.interfaces import PlatformState
    pub = h.pub(PlatformState, '/platform/state')
    before = len(h.efforts)
    for k, s in enumerate(states):
        pub.publish(state_msg(s, T0 + (k0 + k) * 5_000_000))
    assert wait_for(lambda: len(h.efforts) >= before + len(states), 20)
    got = sorted(h.efforts[before:], key=lambda m: (m.header.stamp.sec, m.header.stamp.nanosec))
    for js, s in zip(got, states):
        r = model.inverse_dynamics(*s, data=model.create_data(), preload=preload)
        assert list(js.name) == list(model.actuator_names) and len(js.effort) == 4
        np.testing.assert_allclose(js.effort, r.actuator_efforts, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(js.position, r.actuator_positions, rtol=1e-12, atol=1e-12)
    return np.array([js.effort for js in got])


def test_redundant_robot_streams_all_actuators_with_preload(harness_factory):
    from rclpy.parameter import Parameter
    h = harness_factory(robot=PLANAR)
    model = load_model(PLANAR)
    assert model.redundant
    states = trajectory(model, 5)
    plain = _stream(h, model, states, 0)
    preload = [20.0, -20.0, 20.0, -20.0]
    assert h.node.set_parameters([Parameter('actuator_preload', value=preload)])[0].successful
    loaded = _stream(h, model, states, 10, preload=preload)
    assert np.abs(loaded - plain).max() > 1.0                  # the preload moves the efforts ...
    jt = [model.inverse_dynamics(*s).inverse_jacobian.T for s in states]
    for j, a, b in zip(jt, plain, loaded):                     # ... in the null space: the same τ_s
        np.testing.assert_allclose(j @ a, j @ b, rtol=0, atol=1e-9)
    bad = h.node.set_parameters([Parameter('actuator_preload', value=[1.0, 2.0, 3.0])])[0]
    assert not bad.successful and 'actuator_preload: 3 numbers for 4 actuators' in bad.reason
    assert list(h.node.get_parameter('actuator_preload').value) == preload
    st = h.node.stats.snapshot()
    assert st['rejected_total'] == 0
