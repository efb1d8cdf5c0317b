"""The node with robots beyond Job 2018's restriction (Job 2018, Studienarbeit, Leibniz
Universität Hannover, §5.5.1): an asymmetric PKM (test/robots/asymmetric/3RRR_PRR_RPR.yaml: an
RRR, a PRR and an RPR leg) and full-frame legs (test/robots/full_frame/4RUU.yaml: a 3T1R
Schönflies robot whose universal-joint crosses move before the coupling joint). Each streams the
efforts and actuator positions of a library model of the same definition (its own Data); the
physics of these models is checked against the Pinocchio reference in test_asymmetric.py and
test_full_frame.py. Redundant robots and 3T2R platforms have their own node tests
(test_node_redundant.py, test_node_tool_axis.py)."""
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from ros_helpers import state_msg, trajectory, wait_for

T0 = 1_700_000_000_000_000_000
ROBOTS = Path(__file__).resolve().parents[1] / 'robots'


@pytest.mark.parametrize('robot', ['asymmetric/3RRR_PRR_RPR.yaml', 'full_frame/4RUU.yaml'])
def test_robot_beyond_the_restriction_streams_the_library_efforts(harness_factory, robot):
    from pkm_dynamics.ros.interfaces import PlatformState
    path = str(ROBOTS / robot)
    h = harness_factory(robot=path)
    model = load_model(path)
    assert model.definition.asymmetric or model.definition.full_frame
    states = trajectory(model, 8)
    pub = h.pub(PlatformState, '/platform/state')
    for k, s in enumerate(states):
        pub.publish(state_msg(s, T0 + k * 5_000_000))
    assert wait_for(lambda: len(h.efforts) >= len(states), 20)
    got = sorted(h.efforts[:len(states)], key=lambda m: (m.header.stamp.sec, m.header.stamp.nanosec))
    data = model.create_data()
    for js, s in zip(got, states):
        r = model.inverse_dynamics(*s, data=data)
        assert list(js.name) == list(model.actuator_names)
        assert np.all(np.isfinite(js.effort)) and np.abs(r.actuator_efforts).max() > 1e-3
        np.testing.assert_allclose(js.effort, r.actuator_efforts, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(js.position, r.actuator_positions, rtol=1e-12, atol=1e-12)
    assert h.node.stats.snapshot()['rejected_total'] == 0
