"""The node's ``values_file`` parameter: set at run time, it applies between two samples without
regeneration (two files in turn, then back to the definition's values); a bad file is refused
with the reason and the old values stay. The efforts are compared with the library's model with
the same file (test/test_values_model.py checks that model against the definition's values)."""
import numpy as np

from pkm_dynamics import load_model
from pkm_dynamics.artifact.values_file import write_values_file
from ros_helpers import state_msg, trajectory, wait_for

T0 = 1_700_000_000_000_000_000


def _files(model, folder):
    """Two DynPar 2 values files of 3RRR: masses and moments x1.25; the same plus friction."""
    p = {n: 1.25 * v for n, v in zip(model.info['regressor_parameters'], model.dynamics_parameters())}
    heavier, rubbing = folder / 'heavier.yaml', folder / 'rubbing.yaml'
    write_values_file(heavier, model.definition, 2, p)
    write_values_file(rubbing, model.definition, 2, p, friction={'leg2_q1': {'viscous': 2.0, 'offset': 0.3}})
    bad = folder / 'bad.yaml'
    bad.write_text(heavier.read_text().replace('  m1: ', '  m1: .nan #', 1))
    return heavier, rubbing, bad


def test_values_file_switches_between_samples(harness_factory, tmp_path):
    from rclpy.parameter import Parameter
    from pkm_dynamics.ros.interfaces import PlatformState
    model = load_model('3RRR')
    heavier, rubbing, bad = _files(model, tmp_path)
    h = harness_factory(robot='3RRR')
    states = trajectory(model, 12)
    pub = h.pub(PlatformState, '/platform/state')
    expected = []
    phases = [('', model), (str(heavier), model.with_values_file(heavier)),
              (str(rubbing), model.with_values_file(rubbing)), ('', model)]
    for k, (path, reference) in enumerate(phases):
        res = h.node.set_parameters([Parameter('values_file', value=path)])[0]
        assert res.successful, res.reason
        if k == 2:       # a bad file between two good ones: refused, the rubbing values stay
            refused = h.node.set_parameters([Parameter('values_file', value=str(bad))])[0]
            assert not refused.successful and 'parameters.m1: expected a finite number' in refused.reason
            assert '\n' not in refused.reason and h.node.get_parameter('values_file').value == str(rubbing)
            other = h.node.set_parameters([Parameter('values_file', value=str(tmp_path / 'missing.yaml'))])[0]
            assert not other.successful and 'cannot read' in other.reason
        data = reference.create_data()
        for j in range(3 * k, 3 * k + 3):
            pub.publish(state_msg(states[j], T0 + j))
            expected.append(reference.inverse_dynamics(*states[j], data=data).actuator_efforts)
        assert wait_for(lambda: len(h.efforts) == 3 * k + 3)
    got = np.array([js.effort for js in h.efforts])
    np.testing.assert_allclose(got, np.array(expected), rtol=1e-9, atol=1e-9)
    plain = np.array([model.inverse_dynamics(*states[j], data=model.create_data()).actuator_efforts for j in range(12)])
    assert np.abs(got[3:9] - plain[3:9]).max() > 1e-3         # the files did change the efforts
    assert h.node.stats.snapshot()['model_swaps'] >= 3


def test_values_file_at_configure(harness_factory, tmp_path):
    from pkm_dynamics.ros.interfaces import PlatformState
    model = load_model('3RRR')
    _, rubbing, _ = _files(model, tmp_path)
    h = harness_factory(robot='3RRR', values_file=str(rubbing))
    reference = model.with_values_file(rubbing)
    s = trajectory(model, 2)[1]
    h.pub(PlatformState, '/platform/state').publish(state_msg(s, T0))
    assert wait_for(lambda: len(h.efforts) == 1)
    np.testing.assert_allclose(h.efforts[0].effort, reference.inverse_dynamics(*s, data=reference.create_data())
                               .actuator_efforts, rtol=1e-9, atol=1e-9)


def test_a_dynpar3_values_file_loads_the_base_parameter_model(harness_factory, tmp_path):
    from rclpy.parameter import Parameter
    from pkm_dynamics.ros.interfaces import PlatformState
    base3 = load_model('3RRR', parameters=3)       # generated here: the node never generates
    path = tmp_path / 'base.yaml'
    write_values_file(path, base3.definition, 3, {n: 1.2 * v for n, v in base3.base_parameters.items()},
                      base_parameters=list(base3.base_parameters))
    reference = load_model('3RRR', values=path)
    h = harness_factory(robot='3RRR')
    res = h.node.set_parameters([Parameter('values_file', value=str(path))])[0]
    assert res.successful, res.reason
    s = trajectory(reference, 2)[1]
    h.pub(PlatformState, '/platform/state').publish(state_msg(s, T0))
    assert wait_for(lambda: len(h.efforts) == 1)
    assert h.node.stream.model.info['parameter_form'] == 3
    np.testing.assert_allclose(h.efforts[0].effort, reference.inverse_dynamics(*s, data=reference.create_data())
                               .actuator_efforts, rtol=1e-9, atol=1e-9)
