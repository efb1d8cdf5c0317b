"""Actuator friction (definition key ``friction``, runtime/friction.py) against an independent
expectation: the Pinocchio reference's τ_a and q̇_a with τ_a + coulomb·sign(q̇_a) + viscous·q̇_a +
offset computed here from the formula, in the C and the NumPy backend, one state, the stream call
and batches; forward dynamics takes the friction back out; the regressor columns reproduce it.
A test robot outside config/robots; the friction key is a value, so its model is the artifact of
the robot without it (no generation here)."""

from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.core.errors import DefinitionError, StateError
from pkm_dynamics.definition.load import load_definition, load_definition_text
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_reference.states import random_state

REPO = Path(__file__).resolve().parent.parent
ROBOT = REPO / "test" / "robots" / "3PRR.yaml"
# leg 1 all three kinds (an expression of a constant), leg 2 an offset only, leg 3 none
FRICTION = {0: "friction: {coulomb: 1.5, viscous: 0.4*l, offset: 0.05}", 1: "friction: {offset: -0.3}"}
COEFFICIENTS = np.array([[1.5, 0.4 * 0.45, 0.05], [0.0, 0.0, -0.3], [0.0, 0.0, 0.0]])


def friction_text():
    """3PRR.yaml with FRICTION added to its legs (after each leg's active_joint line)."""
    out, leg = [], -1
    for line in ROBOT.read_text().splitlines():
        out.append(line)
        if line.strip().startswith("active_joint:"):
            leg += 1
            if leg in FRICTION:
                out.append(line[:len(line) - len(line.lstrip())] + FRICTION[leg])
    assert leg == 2
    return "\n".join(out) + "\n"


@pytest.fixture(scope="module")
def robot_files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("friction")
    path = folder / "3PRR.yaml"
    path.write_text(friction_text())
    return path


@pytest.fixture(scope="module")
def models(robot_files):
    return {backend: (load_model(ROBOT, backend=backend), load_model(robot_files, backend=backend))
            for backend in ("c", "python")}


def states(definition, n, seed):
    rng = np.random.default_rng(seed)
    values = definition.values()
    out = [random_state(values, definition.platform_dof, rng) for _ in range(n)]
    out[0] = {**out[0], "v": np.zeros(3), "w": np.zeros(3)}       # q̇_a = 0: sign(0) = 0, the offset only
    return out


def expected(reference, s):
    r = reference.inverse_dynamics(s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
    qd = r["actuator_velocities"]
    return r["actuator_efforts"] + COEFFICIENTS[:, 0] * np.sign(qd) + COEFFICIENTS[:, 1] * qd + COEFFICIENTS[:, 2], qd


def _args(s):
    return s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"]


@pytest.mark.parametrize("backend", ["c", "python"])
def test_friction_efforts_match_the_formula_on_the_reference(backend, models, robot_files):
    plain, model = models[backend]
    assert model.backend == backend and plain.friction is None
    assert np.array_equal(model.friction, COEFFICIENTS)
    assert model.model_path == plain.model_path            # a value: the same artifact, not regenerated
    definition = load_definition(robot_files)
    reference = ReferenceModel(definition, definition.values())
    cases = states(definition, 6, 11)
    want = np.array([expected(reference, s)[0] for s in cases])
    single = np.array([model.inverse_dynamics(*_args(s)).actuator_efforts for s in cases])
    out = np.empty(model.out_size)
    stream = np.array([model.inverse_dynamics_into(model.create_data(), out, *_args(s))[:model.dof].copy()
                       for s in cases])
    batch = model.inverse_dynamics(*(np.array([a[k] for a in map(_args, cases)]) for k in range(6))).actuator_efforts
    scale = np.abs(want).max()
    for got in (single, stream, batch):
        assert np.abs(got - want).max() < 1e-8 * scale, (got, want)
    assert abs(single[0, 0] - (want[0, 0])) < 1e-8 * scale and np.abs(single[0] - plain.inverse_dynamics(
        *_args(cases[0])).actuator_efforts - COEFFICIENTS[:, 2]).max() < 1e-12 * scale     # at rest: the offsets


def test_forward_dynamics_takes_the_friction_back_out(models):
    _, model = models["c"]
    s = states(model.definition, 2, 5)[1]
    tau = model.inverse_dynamics(*_args(s)).actuator_efforts
    f = model.forward_dynamics(s["position"], s["quaternion"], s["v"], s["w"], tau)
    assert np.abs(f.linear_acceleration - s["a"]).max() < 1e-8 and np.abs(f.angular_acceleration - s["dw"]).max() < 1e-8


def test_friction_regressor_columns(models):
    plain, model = models["c"]
    qd = np.array([[0.3, -0.2, 0.0], [-1.0, 0.5, 2.0]])
    y, names = model.friction_regressor(qd)
    assert y.shape == (2, 3, 9) and names[:3] == ["coulomb_leg1_q1", "coulomb_leg2_q1", "coulomb_leg3_q1"]
    p_f = COEFFICIENTS.T.ravel()                       # kind-major, as the columns
    want = COEFFICIENTS[:, 0] * np.sign(qd) + COEFFICIENTS[:, 1] * qd + COEFFICIENTS[:, 2]
    assert np.allclose(y @ p_f, want, rtol=0, atol=1e-15)
    y2, names2 = plain.friction_regressor(qd[0], kinds=("viscous",))
    assert np.array_equal(y2, np.diag(qd[0])) and names2 == ["viscous_leg1_q1", "viscous_leg2_q1", "viscous_leg3_q1"]
    with pytest.raises(StateError, match="kinds"):
        plain.friction_regressor(qd[0], kinds=("stiction",))
    with pytest.raises(StateError, match="actuator_velocities"):
        plain.friction_regressor([0.0, np.nan, 1.0])


def test_without_the_key_the_values_hash_is_unchanged(robot_files):
    plain, with_friction = load_definition(ROBOT).values(), load_definition(robot_files).values()
    assert "friction" not in plain.canonical() and "friction" in with_friction.canonical()
    assert plain.sha256() != with_friction.sha256()
    assert load_definition(ROBOT).structure_sha256() == load_definition(robot_files).structure_sha256()


@pytest.mark.parametrize("leg_text, problem", [
    ("friction: {stiction: 1.0}", "legs[0].friction.stiction: unknown key"),
    ("friction: [1.0, 2.0]", "legs[0].friction: expected a mapping"),
    ("friction: {viscous: unknown_constant}", "legs[0].friction.viscous: unknown name"),
    ("friction: {coulomb: .nan}", "legs[0].friction.coulomb"),
])
def test_bad_friction_keys_are_definition_errors(leg_text, problem):
    text = ROBOT.read_text().replace("    active_joint: 1\n", f"    active_joint: 1\n    {leg_text}\n", 1)
    with pytest.raises(DefinitionError) as err:
        load_definition_text(text, "3PRR-friction.yaml")
    assert problem in str(err.value) and "\n" not in str(err.value)


def test_identification_adds_the_columns_of_the_kinds_the_definition_gives(models):
    """`identify` regresses a friction kind that some leg's key gives (non-zero), plus --friction's."""
    from pkm_dynamics.identification.pipeline import friction_kinds

    plain, with_friction = models["python"]
    assert friction_kinds(plain) == ()
    assert friction_kinds(with_friction) == ("coulomb", "viscous", "offset")
    assert friction_kinds(plain, ("viscous",)) == ("viscous",)
