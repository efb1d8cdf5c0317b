"""The evaluator's τ_s and J_s^qa take each leg's B⁻¹ from the IK (one leg inverse per call), so
that B⁻¹ must be the inverse of the leg Jacobian B = S_t R_A ∂x_K/∂q. Checked here without the
generated code: the coupling point x_K(q) from the tests' own forward kinematics of the MDH rows
(test/mdh_fk.py), B by central differences of it. Physics is test_reference.py's job. Also: the
generated leg functions contain no inverse of their own, and the geometry's constant cos/sin
(G_TRIG) are those of the MDH rows."""

import math
from pathlib import Path

import numpy as np
import pytest

from mdh_fk import coupling_point
from pkm_dynamics import load_model
from pkm_dynamics.core.rotations import quaternion_rows
from pkm_dynamics.kinematics.trajectory import random_states
from pkm_dynamics.runtime.native import geometry_vector

HERE = Path(__file__).resolve().parent
# 3T3R in the leg frame, planar (reduced rows), 3T0R, and one robot outside config/robots
ROBOTS = [HERE.parent / "config" / "robots" / f"{r}.yaml" for r in ("6UPS", "3RRR", "delta")] + \
         [HERE / "robots" / "3PRR.yaml"]


@pytest.fixture(scope="module", params=ROBOTS, ids=lambda p: p.stem)
def model(request):
    return load_model(request.param, backend="python")


def _rotation_rows(quaternion):
    return [list(r) for r in quaternion_rows(*quaternion)]


def test_ik_leg_inverse_is_the_inverse_of_the_finite_difference_jacobian(model):
    d, v = model.definition, model.values
    free = ["xyz".index(c) for c in d.platform_dof if c in ("x", "y", "z")]
    states = random_states(d, v, n=6, rng=np.random.default_rng(11))
    h = 1e-6
    for k in range(6):
        pos, rot = states.position[k].tolist(), _rotation_rows(states.quaternion[k].tolist())
        for leg, solver in zip(v.legs, model._solvers):
            target = np.asarray(pos) + np.asarray(rot) @ leg.coupling
            q, _, b_inv = solver.solve_inverse(target.tolist(), solver.home)
            x0 = leg.base_position + leg.base_rotation @ coupling_point(v.chain, d.coupling_joint, q)
            assert np.max(np.abs(x0 - target)) <= 1e-9, (model.name, k, x0 - target)
            columns = []
            for j in range(len(q)):
                up, down = list(q), list(q)
                up[j] += h
                down[j] -= h
                dx = coupling_point(v.chain, d.coupling_joint, up) - coupling_point(v.chain, d.coupling_joint, down)
                columns.append((leg.base_rotation @ dx)[free] / (2 * h))
            b_fd = np.column_stack(columns)
            product = np.asarray(b_inv).reshape(len(q), len(q)) @ b_fd
            assert np.max(np.abs(product - np.eye(len(q)))) <= 1e-6, (model.name, k, product)


def test_leg_functions_hold_no_inverse(model):
    """The artifact's wrench and J-row leg functions read B and divide by nothing but constants; the
    self-contained form divides by the leg Jacobian's determinant."""
    counts = model.info["operation_counts"]["per_function"]
    legs = [n for n in counts if n.startswith(("_leg_wrench", "_leg_jrow"))]
    assert legs
    source = (model.model_path / model.info["module"]).read_text()
    for name in legs:
        body = source.split(f"def {name}(")[1].split("\ndef ")[0]
        assert body.startswith("sin, cos, sqrt, q, B, X, P, o)"), name
        divisions = [ln for ln in body.splitlines() if "/" in ln]
        assert all("/2.0" in ln.replace(" ", "") for ln in divisions), (name, divisions)
    assert counts[[n for n in legs if n.startswith("_leg_jrow")][0]]["func"] == 0   # no sin/cos of q


def test_geometry_carries_the_rows_constant_cos_sin(model):
    n_t = model.definition.n_leg_joints
    g = geometry_vector(model._solvers, n_t)
    trig = g[-4 * n_t:]
    for j, row in enumerate(model._solvers[0].chain):
        assert trig[4 * j:4 * j + 4] == [math.cos(row["gamma"]), math.sin(row["gamma"]), math.cos(row["alpha"]),
                                         math.sin(row["alpha"])]
