"""One semantics for both backends, over the state corpus and random states.

``test/corpus/states/*.yaml``: one case per file with ``description``, ``robot``, ``entry``
(inverse_dynamics, batch, dynamics_terms, regressor, into), ``input`` (the state; ``position:
home`` = the robot's home) and ``expect: {error: ClassName or null}``. Every case runs on the C
evaluator and on the NumPy fallback: both must give the expected verdict, the same one, and
results within 1e-10 (relative to the size of the numbers). Every non-finite intermediate or
result is a StateError.

The hypothesis tests check the state validation as properties: any finite or non-finite input
gives either finite results or one of the package's own errors (never another exception, never a
NaN), the same verdict on both backends, and a StateError for every non-finite input and every
quaternion off unit by more than QUATERNION_TOLERANCE.
"""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

import pkm_dynamics
from pkm_dynamics import ArtifactError, PkmDynamicsError, load_model
from pkm_dynamics.core.rotations import QUATERNION_TOLERANCE

ROOT = Path(__file__).resolve().parent.parent
CASES = sorted((ROOT / "test" / "corpus" / "states").glob("*.yaml"))
KEYS = ("position", "quaternion_xyzw", "linear_velocity", "angular_velocity", "linear_acceleration",
        "angular_acceleration")
_MODELS = {}


def model(robot, backend):
    key = (robot, backend)
    if key not in _MODELS:
        try:
            _MODELS[key] = load_model(ROOT / "config" / "robots" / f"{robot}.yaml", backend=backend)
        except ArtifactError as exc:
            pytest.skip(f"no {backend} backend: {exc}")
    return _MODELS[key]


def run_case(m, entry, state):
    """(error class name or None, list of result arrays) of one entry point."""
    data = m.create_data()
    try:
        if entry in ("inverse_dynamics", "batch"):
            r = m.inverse_dynamics(*state, data=data)
            out = [r.actuator_efforts, r.platform_wrench, r.leg_joint_positions, r.actuator_velocities]
        elif entry == "into":
            buf = np.empty(m.out_size)
            out = [m.inverse_dynamics_into(data, buf, *state).copy()]
        elif entry == "dynamics_terms":
            out = list(m.dynamics_terms(*state[:4], data=data))
        elif entry == "regressor":
            out = [m.regressor(*state, data=data)[0]]
        else:
            raise AssertionError(f"unknown entry {entry}")
    except PkmDynamicsError as exc:
        assert len(str(exc)) <= 500 and "\n" not in str(exc)
        return type(exc).__name__, []
    assert all(np.all(np.isfinite(o)) for o in out)
    return None, out


def case_state(case, m):
    inp = case["input"]
    batch = case["entry"] == "batch"
    zero = [[0.0] * 3] * len(inp["position"]) if batch else [0.0] * 3
    state = [inp.get(k, zero) for k in KEYS]
    if state[0] == "home":
        state[0] = m.home_position.tolist()
    return [_batch_array(s) if batch else [float(v) for v in s] if isinstance(s, list) else s for s in state]


def _batch_array(rows):
    """An (N, width) array, or the nested lists as they are when they are ragged (a case of its own)."""
    widths = {len(r) for r in rows}
    return np.asarray(rows, dtype=float) if len(widths) == 1 else rows


def test_corpus_is_there():
    assert len(CASES) >= 25
    kinds = {yaml.safe_load(p.read_text())["expect"]["error"] for p in CASES}
    assert {None, "StateError", "IKError"} <= kinds


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_corpus_case_on_both_backends(path):
    case = yaml.safe_load(path.read_text())
    assert set(case) >= {"description", "input", "expect"}
    want = case["expect"]["error"]
    verdicts = {}
    for backend in ("c", "python"):
        m = model(case["robot"], backend)
        verdicts[backend] = run_case(m, case["entry"], case_state(case, m))
    (err_c, out_c), (err_py, out_py) = verdicts["c"], verdicts["python"]
    assert err_c == err_py == want, (case["description"], err_c, err_py)
    for a, b in zip(out_c, out_py):
        scale = max(1.0, float(np.max(np.abs(b))))
        assert np.max(np.abs(a - b)) <= 1e-10 * scale


@pytest.mark.parametrize("backend", ("c", "python"))
def test_one_quaternion_rule(backend):
    """The rule by its behaviour, at the edge of QUATERNION_TOLERANCE: just inside, the quaternion
    is normalised (same efforts as the unit one); just outside, a StateError."""
    m = model("6UPS", backend)
    unit = np.array([0.02, -0.01, 0.03, 1.0]) / np.linalg.norm([0.02, -0.01, 0.03, 1.0])
    rest = [[0.01, 0.0, 0.0], [0.0, 0.1, 0.0], [0.0, 0.0, 1.0], [0.2, 0.0, 0.0]]
    pose = [0.01, -0.02, 0.6]
    err, want = run_case(m, "inverse_dynamics", [pose, unit.tolist()] + rest)
    assert err is None
    for factor in (1 - 0.9 * QUATERNION_TOLERANCE, 1 + 0.9 * QUATERNION_TOLERANCE):
        err, got = run_case(m, "inverse_dynamics", [pose, (factor * unit).tolist()] + rest)
        assert err is None
        np.testing.assert_allclose(got[0], want[0], rtol=1e-9, atol=1e-9)
    for factor in (1 - 1.1 * QUATERNION_TOLERANCE, 1 + 1.1 * QUATERNION_TOLERANCE):
        assert run_case(m, "inverse_dynamics", [pose, (factor * unit).tolist()] + rest)[0] == "StateError"
    assert QUATERNION_TOLERANCE == 1e-6          # the value README.md and docs/robot-definition.md state


# --------------------------------------------------------------------------------------- properties
SPECIAL = st.sampled_from([math.nan, math.inf, -math.inf, 1e308, -1e308, 1e200, 1e160, 0.0])
NUMBER = st.one_of(st.floats(-2.0, 2.0), SPECIAL)


def vectors(n):
    return st.lists(NUMBER, min_size=n, max_size=n)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(pos=vectors(3), quat=vectors(4), v=vectors(3), w=vectors(3), a=vectors(3), dw=vectors(3))
def test_random_6ups_states_have_one_verdict(pos, quat, v, w, a, dw):
    """Arbitrary 6UPS states: both backends agree, non-finite input or a non-unit quaternion is a
    StateError, and whatever passes is finite."""
    state = [pos, quat, v, w, a, dw]
    verdicts = [run_case(model("6UPS", b), "into", state) for b in ("c", "python")]
    assert verdicts[0][0] == verdicts[1][0], verdicts
    if verdicts[0][0] is None:
        assert np.allclose(verdicts[0][1][0], verdicts[1][1][0], rtol=1e-9, atol=1e-9)
    flat = pos + quat + v + w + a + dw
    norm = math.sqrt(sum(x * x for x in quat)) if all(math.isfinite(x) for x in quat) else math.nan
    if not all(math.isfinite(x) for x in flat) or not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        assert verdicts[0][0] == "StateError"


NORM_KINDS = ("unit", "inside tolerance", "outside tolerance")


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(kind=st.sampled_from(NORM_KINDS), about_z=st.booleans(), angle=st.floats(-0.1, 0.1),
       tilt=st.floats(1e-3, 0.5), off=st.floats(0.0, 1.0), outside=st.floats(2.0, 3e5))
@example(kind="unit", about_z=True, angle=0.05, tilt=0.1, off=0.0, outside=2.0)
@example(kind="unit", about_z=False, angle=0.05, tilt=0.1, off=0.0, outside=2.0)
@example(kind="inside tolerance", about_z=True, angle=-0.05, tilt=0.1, off=0.9, outside=2.0)
@example(kind="inside tolerance", about_z=False, angle=-0.05, tilt=0.1, off=0.2, outside=2.0)
@example(kind="outside tolerance", about_z=True, angle=0.0, tilt=0.1, off=0.0, outside=1.1)
@example(kind="outside tolerance", about_z=True, angle=0.0, tilt=0.1, off=0.9, outside=3e5)
def test_quaternion_norm_rule(kind, about_z, angle, tilt, off, outside):
    """3RRR (planar: only rotations about z): a rotation about z with a unit quaternion, or one
    off unit by at most QUATERNION_TOLERANCE, is evaluated; a tilted one violates the DOF rule; a
    norm off by more than the tolerance is refused whatever the rotation. Each branch is drawn
    (the examples make sure) and each outcome is asserted exactly."""
    axis = np.array([0.0, 0.0, 1.0]) if about_z else np.array([math.sin(tilt), 0.0, math.cos(tilt)])
    unit = np.append(math.sin(angle / 2) * axis, math.cos(angle / 2))
    if not about_z:             # tilted by at least 1e-3 rad about x, whatever the turn about the axis
        unit = np.append(math.sin(tilt / 2) * np.array([1.0, 0.0, 0.0]), math.cos(tilt / 2))
    sign = 1.0 if off >= 0.5 else -1.0           # norms above and below 1
    scale = {"unit": 1.0, "inside tolerance": 1.0 + sign * off * 0.99 * QUATERNION_TOLERANCE,
             "outside tolerance": 1.0 + sign * outside * QUATERNION_TOLERANCE}[kind]
    quat = (scale * unit).tolist()
    want = "StateError" if kind == "outside tolerance" or not about_z else None
    m = model("3RRR", "python")
    for entry in ("into", "regressor", "dynamics_terms"):
        err, _ = run_case(m, entry, [[0.01, 0.0, 0.0], quat] + [[0.0] * 3] * 4)
        assert err == want, (entry, kind, about_z, scale, err)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(values=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=1, max_size=6),
       k=st.integers(0, 5))
def test_wrong_shapes_and_types_are_state_errors(values, k):
    state = [[0.01, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]] + [[0.0] * 3] * 4
    width = 4 if k == 1 else 3
    state[k] = values if len(values) != width else values + [0.0]
    for backend in ("c", "python"):
        assert run_case(model("3RRR", backend), "into", state)[0] == "StateError"
