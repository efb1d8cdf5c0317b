"""core/checks.py, the one home of κ₁, the quaternion rule, finiteness and the DOF rules: each
checked against an independent computation, and no other module of the library defining them."""

import ast
import math
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics.core import checks
from pkm_dynamics.core.errors import StateError

PACKAGE = Path(__file__).resolve().parent.parent / "pkm_dynamics"


@pytest.mark.parametrize("n", [2, 3, 6])
def test_condition_1norm_is_numpys_1_norm_condition(n):
    """κ₁ of arrays, stacks, nested float lists and nested per-state arrays against np.linalg.cond(A, 1)."""
    rng = np.random.default_rng(n)
    stack = rng.normal(size=(7, n, n)) + np.eye(n) * rng.uniform(0.0, 3.0, size=(7, 1, 1))
    want = np.array([np.linalg.cond(a, 1) for a in stack])
    inverse = np.linalg.inv(stack)
    np.testing.assert_allclose(checks.condition_1norm(stack, inverse), want, rtol=1e-12)
    np.testing.assert_allclose(checks.condition_1norm_stack(stack), want, rtol=1e-9)
    one = checks.condition_1norm(stack[0].tolist(), inverse[0].tolist())
    assert isinstance(one, float) and one == pytest.approx(want[0], rel=1e-12)
    per_state = [[stack[:, r, c] for c in range(n)] for r in range(n)]
    per_state_inv = [[inverse[:, r, c] for c in range(n)] for r in range(n)]
    np.testing.assert_allclose(checks.condition_1norm(per_state, per_state_inv), want, rtol=1e-12)


def test_condition_of_a_singular_matrix_is_not_finite():
    with np.errstate(all="ignore"):
        kappa = checks.condition_1norm_stack(np.array([[[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]]]))
    assert not np.isfinite(kappa[0]) or kappa[0] > 1e15


@pytest.mark.parametrize("scale", [1.0, 1 + 0.9e-6, 1 - 0.9e-6, 1 + 1.1e-6, 1 - 1.1e-6, 5.0, 0.0, math.nan])
def test_quaternion_rule_on_floats_and_arrays(scale):
    u = np.array([0.1, -0.2, 0.3, 0.9])
    u = u / np.sqrt(np.sum(u * u))
    q = u * scale
    accept = abs(scale - 1.0) <= checks.QUATERNION_TOLERANCE      # NaN: False
    unit, problem = checks.unit_quaternion(q.tolist())
    batch, batch_problem = checks.unit_quaternions(np.stack([u, u, q]))
    assert (problem is None) == accept and (batch_problem is None) == accept
    if accept:
        assert np.linalg.norm(unit) == pytest.approx(1.0, abs=1e-15)
        np.testing.assert_allclose(batch[2], unit, rtol=0, atol=1e-15)
    else:
        assert "not a unit quaternion" in problem and batch_problem[0] == 2


def test_all_finite_and_first_non_finite():
    assert checks.all_finite([1.0, 2.0, -3.0]) and checks.all_finite([1e308, 1e308])     # the sum overflows
    assert not checks.all_finite([1.0, math.nan]) and not checks.all_finite([math.inf, -math.inf])
    a = np.zeros((4, 3))
    assert checks.first_non_finite(a) is None
    a[2, 1] = math.inf
    a[3, 0] = math.nan
    assert checks.first_non_finite(a) == 2 and checks.first_non_finite(np.array([0.0, math.nan])) == 0


def test_free_axes_and_rows():
    assert checks.free_axes(("x", "y", "rz")) == ([0, 1], [2])
    assert checks.free_rows(("x", "y", "rz")) == [0, 1, 5]
    assert checks.free_rows(checks.TWIST_AXES) == list(range(6))
    lin, ang = checks.free_masks(("x", "y", "z"))
    assert lin.tolist() == [1, 1, 1] and ang.tolist() == [0, 0, 0]
    with pytest.raises(ValueError):
        checks.free_axes(("x", "roll"))


def test_dof_violation_names_the_first_bad_state():
    dof = ("x", "y", "rz")
    free = checks.free_axes(dof)
    home = np.array([0.0, 0.0, 0.5])
    pos = np.tile(home, (5, 1))
    rot = np.tile(np.eye(3), (5, 1, 1))
    motion = [np.zeros((5, 3)) for _ in range(4)]
    assert checks.dof_violation(dof, free, home, pos, rot, motion) is None
    pos[3, 2] += 2e-9
    k, text = checks.dof_violation(dof, free, home, pos, rot, motion)
    assert k == 3 and "position.z" in text
    k, text = checks.dof_violation(dof, free, home, pos[3].tolist(), rot[3].tolist(), [m[3] for m in motion])
    assert k == 0 and "position.z" in text
    pos[3, 2] = home[2]
    motion[1][1, 0] = 1e-3                     # ω_x of state 1
    assert checks.dof_violation(dof, free, home, pos, rot, motion)[0] == 1
    motion[1][1, 0] = 0.0
    c, s = math.cos(0.1), math.sin(0.1)
    rot[4] = [[1, 0, 0], [0, c, -s], [0, s, c]]          # a rotation about x
    assert checks.dof_violation(dof, free, home, pos, rot, motion)[0] == 4
    assert checks.dof_violation(checks.TWIST_AXES, checks.free_axes(checks.TWIST_AXES), home, pos, rot, motion) is None


def test_simulate_applies_the_quaternion_rule_to_the_initial_state():
    import pkm_dynamics
    import pkm_dynamics.runtime.simulate  # noqa: F401  (pkm_dynamics.simulate is that module, callable)

    model = pkm_dynamics.load_model("3RRR")
    state = (model.home_position, 5.0 * model.home_quaternion, np.zeros(3), np.zeros(3))
    with pytest.raises(StateError, match="not a unit quaternion"):
        pkm_dynamics.simulate(model, state, lambda t, s: np.zeros(model.dof), 0.01, 0.005)


def _module_level_names(path):
    tree = ast.parse(path.read_text())
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else [node.target] if isinstance(node, ast.AnnAssign) \
            else []
        for t in targets:
            if isinstance(t, ast.Name):
                yield t.id
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            yield node.name


ONE_HOME = {"QUATERNION_TOLERANCE": "core/checks.py", "DOF_TOLERANCE": "core/checks.py",
            "TWIST_AXES": "core/checks.py", "condition_1norm": "core/checks.py",
            "free_masks": "core/checks.py", "free_rows": "core/checks.py", "MAX_MESSAGE": "core/errors.py"}


def test_each_rule_is_defined_in_one_module_only():
    """No module but the home defines these names (an import of them is fine)."""
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        for name in _module_level_names(path):
            if name in ONE_HOME:
                found.setdefault(name, []).append(str(path.relative_to(PACKAGE)))
    for name, home in ONE_HOME.items():
        assert found.get(name, []) == ([home] if home else []), (name, found.get(name))
