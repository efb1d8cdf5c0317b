"""The home IK of a C-backed Model is the library's pkm_home: the same assembly
mode as the Python home IK of the NumPy fallback, an IK solution by the Python solver's own
residual, and the same verdict when home cannot be reached.

The branch signatures fix the assembly mode every later state is held to, so they must be equal
bit for bit; the home solutions may differ in the last bits (C and Python round differently), so
they are compared to 1e-12 and checked as IK solutions with the generated Python ``leg_ik``."""

import math
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.core.errors import DefinitionError
from pkm_dynamics.kinematics.ik import IK_TOLERANCE, PLANE_TOLERANCE
from pkm_dynamics.runtime.data import default_data

REPO = Path(__file__).resolve().parent.parent
ROBOTS = sorted((REPO / "config" / "robots").glob("*.yaml")) + sorted((REPO / "test" / "robots").glob("*.yaml"))


@pytest.fixture(scope="module", params=ROBOTS, ids=lambda p: f"{p.parent.name}/{p.stem}")
def pair(request):
    """(C model, NumPy-fallback model) of one robot."""
    c = load_model(request.param, backend="c")
    return c, load_model(request.param, backend="python")


def assert_same_home(c, py):
    assert c.backend == "c" and py.backend == "python"
    assert [s.branch for s in c._solvers] == [s.branch for s in py._solvers]
    assert np.allclose(c._home_solution, py._home_solution, rtol=0, atol=1e-12)
    pos = [float(x) for x in c.home_position]
    rot = c.values.home_rotation.tolist()
    for s, q in zip(py._solvers, c._home_solution):     # the Python solver judges the C solution
        e0, b, x = s._linearise(list(q), s.target(pos, rot), math.sin, math.cos, math.sqrt)
        assert math.hypot(*[e0[i] for i in s.free_rows]) < 10 * IK_TOLERANCE
        assert all(abs(e0[i]) <= PLANE_TOLERANCE for i in s.fixed_rows)
        assert s.signature(list(q), x, b) == s.branch
    assert [list(q) for q in default_data(c).q] == [list(q) for q in c._home_solution]     # the warm start is that home


def test_home_of_the_definition(pair):
    assert_same_home(*pair)


def test_home_of_designs(pair):
    """Dimensionings within ±3 % of the constants (with_values, the sweep's path)."""
    c, py = pair
    rng = np.random.default_rng(7)
    consts = c.values.constants
    for _ in range(3):
        design = {k: v * rng.uniform(0.97, 1.03) for k, v in consts.items()}
        assert_same_home(c.with_values(constants=design), py.with_values(constants=design))


def _home_message(model, constants):
    with pytest.raises(DefinitionError) as exc:
        model.with_values(constants=constants)
    return str(exc.value)


def test_home_failures_give_the_same_message():
    """No IK solution at home (3RRR with short links) and a home outside the stroke limits (6UPS with a
    wide base): the same DefinitionError naming the leg's ik_seed on both backends."""
    rrr_c, rrr_py = (load_model(REPO / "config" / "robots" / "3RRR.yaml", backend=b) for b in ("c", "python"))
    short = {"l1": rrr_c.values.constants["l1"] * 0.3, "l2": rrr_c.values.constants["l2"] * 0.3}
    msg = _home_message(rrr_c, short)
    assert msg == _home_message(rrr_py, short)
    assert "legs[0].ik_seed" in msg and "did not converge" in msg
    ups_c, ups_py = (load_model(REPO / "config" / "robots" / "6UPS.yaml", backend=b) for b in ("c", "python"))
    wide = {"rb": 1.2}
    msg = _home_message(ups_c, wide)
    assert msg == _home_message(ups_py, wide)
    assert ".ik_seed" in msg and "joint 3 stroke" in msg and "> 0.8" in msg


def test_a_library_without_pkm_home_is_stale():
    """A library of the current layout and version but without pkm_home is refused by the layout check
    (the NumPy fallback with the reason, or ArtifactError for backend='c'), never an AttributeError."""
    from pkm_dynamics.runtime import native
    from pkm_dynamics.artifact.compiler import EVALUATOR_VERSION

    class NoHome:
        def pkm_layout(self, dims):
            dims[3], dims[4], dims[5], dims[6] = 10, 20, native.NINFO, EVALUATOR_VERSION

        def pkm_evaluate_packed(self, args):
            return 0

    reason = native.layout_mismatch(NoHome(), 10, 20)
    assert reason and "stale C evaluator" in reason and "pkm_home" in reason
    NoHome.pkm_home = NoHome.pkm_evaluate_packed
    assert native.layout_mismatch(NoHome(), 10, 20) is None
