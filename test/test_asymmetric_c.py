"""Asymmetric PKMs in the C evaluator (artifact/c/pkm_asym.c: the kernel's leg functions on each leg's
view of G, with the leg's own chain rows, pairs, limits, joint types and leg_ik). backend='auto'
picks it; it agrees with the NumPy evaluator (their own IK: kinematics/ik.py) to 1e-12 on single
states, batches, the home solve and its assembly mode, and reports the same errors. Agreement
with physics is test_asymmetric.py's (the Pinocchio reference, the power balance, MuJoCo), whose
models now run on this evaluator."""

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from pkm_dynamics import IKError, OutsideLimitsError, SingularityError, StateError, load_model
from pkm_dynamics.artifact import c_kernel
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.runtime import native
from pkm_reference.states import random_gravity, random_state
from test_export_c import Built, check_eval, check_value_setters, compare, good_rows, lines_of, python_stream
from test_full_frame import _errors

PLANAR = Path(__file__).resolve().parent / "robots" / "asymmetric" / "3RRR_PRR_RPR.yaml"
FIELDS = ("actuator_efforts", "actuator_positions", "actuator_velocities", "actuator_accelerations",
          "platform_wrench", "leg_joint_positions", "leg_joint_velocities", "leg_joint_accelerations",
          "inverse_jacobian")


@pytest.fixture(scope="module")
def pair():
    """The C and the NumPy evaluator of the planar RRR/PRR/RPR robot, at a random gravity."""
    g = list(random_gravity(np.random.default_rng(17)))
    fast = load_model(str(PLANAR)).with_values(gravity=g)
    return fast, load_model(str(PLANAR), backend="python").with_values(gravity=g)


def _states(model, n, seed):
    rng = np.random.default_rng(seed)
    return [random_state(model.values, model.definition.platform_dof, rng) for _ in range(n)]


def _args(s):
    return s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"]


def _deviation(a, b, k=None):
    """Max relative deviation of every result field of ``a`` (state ``k`` of a batch) from ``b``."""
    worst = 0.0
    for f in FIELDS:
        x, y = np.asarray(getattr(a, f)), np.asarray(getattr(b, f))
        x = x if k is None else x[k]
        assert x.shape == y.shape, (f, x.shape, y.shape)
        worst = max(worst, float(np.max(np.abs(x - y)) / max(1e-300, np.max(np.abs(y)))))
    return worst


def test_auto_picks_the_c_evaluator_with_the_same_home(pair):
    fast, slow = pair
    assert fast.backend == "c" and fast.backend_reason is None and slow.backend == "python"
    assert load_model(str(PLANAR), backend="c").backend == "c"
    assert np.allclose(fast._home_solution, slow._home_solution, atol=1e-12)
    assert [s.branch for s in fast._solvers] == [s.branch for s in slow._solvers]
    geometry = list(fast._native._g)
    assert len(geometry) == c_kernel.asymmetric_geometry_size(3, 2)
    # each view carries its own leg's chain: leg 2 (PRR) starts with a prismatic row at alpha = -pi/2
    stride = len(geometry) // 3
    chain = 15 * 3
    assert geometry[stride + chain + 2] == pytest.approx(-np.pi / 2) and geometry[chain + 2] == 0.0


def test_single_states_and_batches_agree_with_numpy(pair):
    fast, slow = pair
    states = _states(fast, 12, seed=23)
    fast_data, slow_data = fast.create_data(), slow.create_data()
    singles, worst = [], 0.0
    for s in states:                 # warm-started along, each from the previous solution
        singles.append(slow.inverse_dynamics(*_args(s), data=slow_data))
        worst = max(worst, _deviation(fast.inverse_dynamics(*_args(s), data=fast_data), singles[-1]))
    assert np.allclose(np.concatenate(fast_data.q), np.concatenate(slow_data.q), atol=1e-12)
    stack = [np.array([s[k] for s in states]) for k in ("position", "quaternion", "v", "w", "a", "dw")]
    batch = fast.inverse_dynamics(*stack, data=fast.create_data())
    for k, one in enumerate(singles):
        worst = max(worst, _deviation(batch, one, k))
    print(f"\n{fast.name}: C against NumPy evaluator: max relative deviation {worst:.2e}")
    assert worst < 1e-12


def test_errors_are_those_of_the_numpy_evaluator(pair, tmp_path):
    """Out of reach, a non-finite input, an ill-conditioned leg, another assembly mode of leg 2 and
    the limits of leg 2's own chain: the same exception (and, where both say it alike, message)."""
    fast, slow = pair
    zero = np.zeros(3)
    home = (fast.home_position, fast.home_quaternion, zero, zero, zero, zero)
    far = (fast.home_position + [2.0, 0.0, 0.0],) + home[1:]
    (t1, m1), (t2, m2) = _errors(pair, lambda m: m.inverse_dynamics(*far))
    assert t1 is t2 is IKError, (m1, m2)
    (t1, _), (t2, _) = _errors(pair, lambda m: m.inverse_dynamics(*((home[0] + [1e200, 0.0, 0.0],) + home[1:])))
    assert t1 is t2 is StateError
    stiff = [load_model(str(PLANAR), backend=b, max_condition=1.01) for b in ("c", "python")]
    (t1, m1), (t2, m2) = _errors(stiff, lambda m: m.inverse_dynamics(*home))
    assert t1 is t2 is SingularityError and m1.split(":")[0] == m2.split(":")[0] == "leg 1", (m1, m2)
    # leg 2's home branch flipped (its elbow bit), in its view of G and in its solver
    leg = fast._native.solvers[1]
    flipped = leg.with_home(leg.home, leg.branch ^ 1)
    g = list(fast._native._g)
    g[c_kernel.asymmetric_branch_offsets(3, 2)[1]] = float(flipped.branch)
    solvers = (fast._solvers[0], flipped, fast._solvers[2])
    other = native.NativeEvaluator(fast._native.lib, fast._params, g, fast._options(), 3, 3, 2, solvers)
    ws = other.workspace(fast._home_solution)
    native.pack_state(ws.state, 0, *np.eye(3).ravel(), *np.zeros(12), *fast.home_position)
    with pytest.raises(IKError) as exc:
        other.evaluate(ws)
    with pytest.raises(IKError) as py_exc:
        flipped.solve(flipped.target(fast.home_position, np.eye(3)), flipped.home)
    assert str(exc.value) == str(py_exc.value) and str(exc.value).startswith("leg 2: ")
    # the carriage of leg 2 (its own prismatic joint 1) limited around home: 2 cm along x leaves it
    data = yaml.safe_load(PLANAR.read_text())
    q1 = fast._home_solution[1][0]
    data["legs"][1]["chain"][0]["limits"] = [q1 - 0.005, q1 + 0.005]
    path = tmp_path / "asym_limited.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    limited = [load_model(str(path), backend=b) for b in ("c", "python")]
    moved = (fast.home_position + [0.02, 0.0, 0.0],) + home[1:]
    (t1, m1), (t2, m2) = _errors(limited, lambda m: m.inverse_dynamics(*moved))
    assert t1 is t2 is OutsideLimitsError and m1 == m2 and "leg 2" in m1, (m1, m2)
    limited[0].inverse_dynamics(*home)          # leg 1's joints (shared chain, no limits) are not limited


def test_a_view_runs_its_own_legs_kinematics(pair):
    """The check can fail: leg 2's view marked as leg 1's (G_LEG) runs leg 1's leg_ik and joint types on
    leg 2's chain, and the state is no longer the NumPy evaluator's."""
    fast, slow = pair
    g = list(fast._native._g)
    stride = len(g) // 3
    g[2 * stride - 1] = 0.0
    other = native.NativeEvaluator(fast._native.lib, fast._params, g, fast._options(), 3, 3, 2, fast._solvers)
    s = _states(fast, 1, seed=5)[0]
    ws = other.workspace(fast._home_solution)
    native.pack_state(ws.state, 0, *fast.values.home_rotation.ravel(), *np.zeros(12), *s["position"])
    try:
        other.evaluate(ws)
    except PkmDynamicsError:
        return
    want = slow.inverse_dynamics(s["position"], fast.home_quaternion, *[np.zeros(3)] * 4)
    assert not np.allclose(ws.out_array[:3], want.actuator_efforts, rtol=1e-6)


# ---------------------------------------------------------------------------------- export --lang c
@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The strict-C99 export of the planar robot (test_export_c.Built: library, eval tool, driver)."""
    if not shutil.which("gcc"):
        pytest.skip("no C compiler (gcc) on PATH")
    return Built("3RRR_PRR_RPR", tmp_path_factory.mktemp("export_asym"))


def test_export_agrees_with_the_library_and_the_reference(exported, tmp_path):
    """The exported eval tool against the Python model (its C evaluator) along a stream with bad
    states, and the Pinocchio reference; then after values_update (the home IK in C), with other
    gravity and with another length of leg 2's own chain (set_constant lp: home solved again)."""
    check_eval(lambda robot: exported, "3RRR_PRR_RPR", tmp_path)
    check_value_setters(exported, "lp", 0.53)


def test_export_packs_the_runtime_vectors_and_each_legs_terms(exported):
    """P bit for bit the runtime's (the legs' own chain entries and links in their places), G the
    C evaluator's; M, c, g, the regressor and J_s^qa those of the Python model."""
    model = load_model(exported.path)
    default, updated, status = exported.run(exported.driver, ["params"])
    assert np.array_equal([float(x) for x in default.split()], model._params)
    assert status == "0" and np.allclose([float(x) for x in updated.split()], model._params, rtol=1e-15, atol=0)
    # G: the C evaluator's, and values_update packs the legs' views (own rows, pairs, limits) as the runtime does
    default, updated, status = exported.run(exported.driver, ["geometry"])
    runtime = np.array(model._native._g).reshape(3, -1)
    home = c_kernel.geometry_size(3, 2) - 4 * 2 - 3 - 3 * 2        # G_HOME of a view
    assert status == "0"
    for packed in (default, updated):
        views = np.array([float(x) for x in packed.split()]).reshape(3, -1)
        for i, view in enumerate(views):                 # every entry the kernel reads from leg i's view
            read = np.r_[15 * i:15 * i + 15, 15 * 3:home, home + 2 * i:home + 2 * i + 2, home + 6 + i,
                         home + 9:len(view)]
            assert np.allclose(view[read], runtime[i][read], rtol=1e-12, atol=1e-12), (i, view - runtime[i])
    header = next((exported.dir / "include").glob("pkm_*.h")).read_text()
    assert '"c3_d_leg2"' in header and '_LINK_NAMES {"1", "2", "1_leg2", "2_leg2", "1_leg3", "2_leg3"}' in header
    rows = good_rows(model, 6)
    out = exported.run(exported.driver, ["terms"], lines_of(rows))
    n = model.dof
    for k, r in enumerate(rows):
        terms, y, jac = (np.array([float(x) for x in line.split()]) for line in out[3 * k:3 * k + 3])
        m, c, g = model.dynamics_terms(r[:3], r[3:7], r[7:10], r[10:13])
        assert np.allclose(terms, np.concatenate([m.ravel(), c, g]), rtol=0, atol=1e-12)
        yp, _ = model.regressor(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19])
        assert np.allclose(y, yp.ravel(), rtol=0, atol=1e-12)
        res = model.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19])
        assert np.allclose(jac.reshape(n, n), res.inverse_jacobian, rtol=0, atol=1e-12)


def test_export_gives_the_verdicts_of_each_legs_limits(tmp_path_factory):
    """Limits on joint 1 of the shared chain (leg 1) and of leg 2's own chain: across the workspace the
    exported library leaves them where the Python model does (OUTSIDE_JOINT_LIMITS), the other states
    agree; with the default values and after values_update (the limits packed into each leg's view)."""
    built = Built("3RRR_PRR_RPR_limited", tmp_path_factory.mktemp("export_asym_limited"))
    model = load_model(built.path)
    zero = [0.0] * 12
    rows = [np.concatenate([[x, y, 0.0], model.home_quaternion, zero])
            for x in np.linspace(-0.08, 0.04, 7) for y in (0.0, 0.04)]
    expected = python_stream(model, rows)
    verdicts = [e for e in expected if isinstance(e, frozenset)]
    assert verdicts and all(e == {"OUTSIDE_JOINT_LIMITS"} for e in verdicts) and len(verdicts) < len(rows)
    legs = set()
    for r in rows:
        try:
            model.inverse_dynamics(r[:3], r[3:7])
        except OutsideLimitsError as exc:
            legs.add(re.search(r"leg \d joint \d (angle|stroke)", str(exc)).group(0))
    assert legs == {"leg 1 joint 1 angle", "leg 2 joint 1 stroke"}, legs
    compare(built.run(built.eval, stdin=lines_of(rows)), expected, "limited eval")
    compare(built.run(built.driver, ["update"], lines_of(rows)), expected, "limited after values_update")
