"""The lean stream call: one validation pass over the 19 input numbers, one foreign
argument (pkm_evaluate_packed). Its errors must still name the offending input, as the per-input
validation does, and the packed call must be the eight-argument pkm_evaluate bit for bit."""

from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import StateError, load_model
from pkm_dynamics.kinematics.trajectory import smooth_trajectory

ROBOT = Path(__file__).resolve().parent.parent / "config" / "robots" / "6UPS.yaml"
NAMES = ("position", "quaternion_xyzw", "linear_velocity", "angular_velocity", "linear_acceleration",
         "angular_acceleration")


@pytest.fixture(scope="module", params=["c", "python"])
def model(request):
    m = load_model(ROBOT, backend="auto" if request.param == "c" else "python")
    if m.backend != request.param:
        pytest.skip("no C compiler")
    return m


def _home(model):
    return [model.home_position.tolist(), model.home_quaternion.tolist(), [0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3]


@pytest.mark.parametrize("k", range(6))
def test_bad_input_is_named(model, k):
    out, data = np.empty(model.out_size), model.create_data()
    for bad, why in ((float("nan"), "contains NaN or inf"), (float("-inf"), "contains NaN or inf")):
        state = _home(model)
        state[k] = list(state[k])
        state[k][-1] = bad
        with pytest.raises(StateError, match=f"^{NAMES[k]}: {why}"):
            model.inverse_dynamics_into(data, out, *state)
    state = _home(model)
    state[k] = state[k][:-1]
    with pytest.raises(StateError, match=f"^{NAMES[k]}: expected {len(_home(model)[k])} numbers, got "):
        model.inverse_dynamics_into(data, out, *state)
    state[k] = ["a"] * len(_home(model)[k])
    with pytest.raises(StateError, match=f"^{NAMES[k]}: expected"):
        model.inverse_dynamics(*state, data=data)


def test_finite_inputs_whose_sum_overflows_are_not_called_nan(model):
    """The one-pass check sums the numbers; a sum that overflows must fall back, not refuse them."""
    state = _home(model)
    state[4] = [1e308, 1e308, 0.0]
    with pytest.raises(StateError) as err:
        model.inverse_dynamics_into(model.create_data(), np.empty(model.out_size), *state)
    assert "contains NaN" not in str(err.value), err.value
    state[4] = [5.0, -3.0, 1.0]
    r = model.inverse_dynamics(*state, data=model.create_data())
    assert np.all(np.isfinite(r.actuator_efforts))


def test_packed_call_is_the_eight_argument_call(model):
    if model.backend != "c":
        pytest.skip("C evaluator only")
    ev = model._native
    tr = smooth_trajectory(model.definition, model.values, duration=0.05, rate=1000.0)
    d_packed, d_plain = model.create_data(), model.create_data()
    out = np.empty(model.out_size)
    for k in range(len(tr.position)):
        s = [a[k].tolist() for a in (tr.position, tr.quaternion, tr.linear_velocity, tr.angular_velocity,
                                     tr.linear_acceleration, tr.angular_acceleration)]
        model.inverse_dynamics_into(d_packed, out, *s)
        ws = d_plain._ws
        ws.state[:] = d_packed._ws.state[:]          # the same inputs, then the plain ABI
        status = ev.lib.pkm_evaluate(ws.x, ws.pos, ws.q, ev._parameter_array, ev._g, ev._opts, ws.out, ws.info)
        assert status == 0
        assert np.array_equal(np.frombuffer(ws.out), out) and list(ws.q) == list(d_packed._ws.q), k
