"""One semantics for both backends (issue 8 item 5), over the state corpus and random states.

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
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import pkm_dynamics
from pkm_dynamics import ArtifactError, PkmDynamicsError, load_model
from pkm_dynamics.runtime.model import QUATERNION_TOLERANCE as MODEL_TOLERANCE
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
    return [np.asarray(s, dtype=float) if batch else [float(v) for v in s] if isinstance(s, list) else s
            for s in state]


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


def test_one_quaternion_rule():
    assert MODEL_TOLERANCE is QUATERNION_TOLERANCE == 1e-6
    assert not hasattr(pkm_dynamics, "QUATERNION_TOLERANCE") or pkm_dynamics.QUATERNION_TOLERANCE is QUATERNION_TOLERANCE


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


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scale=st.floats(0.0, 3.0), axis=st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4))
def test_quaternion_norm_rule(scale, axis):
    n = math.sqrt(sum(x * x for x in axis))
    if n < 1e-3:
        return
    quat = [scale * x / n for x in axis]
    m = model("3RRR", "python")
    ok = abs(scale - 1.0) <= QUATERNION_TOLERANCE
    for entry in ("into", "regressor", "dynamics_terms"):
        err, _ = run_case(m, entry, [[0.01, 0.0, 0.0], quat] + [[0.0] * 3] * 4)
        if not ok:
            assert err == "StateError"
        else:      # a unit quaternion of the planar robot: only rotations about z are allowed
            assert err in (None, "StateError")


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(values=st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=1, max_size=6),
       k=st.integers(0, 5))
def test_wrong_shapes_and_types_are_state_errors(values, k):
    state = [[0.01, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]] + [[0.0] * 3] * 4
    width = 4 if k == 1 else 3
    state[k] = values if len(values) != width else values + [0.0]
    for backend in ("c", "python"):
        assert run_case(model("3RRR", backend), "into", state)[0] == "StateError"
