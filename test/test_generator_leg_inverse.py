"""The evaluator's τ_s and J_s^qa take each leg's B⁻¹ from the IK (issue 10 §4: one leg inverse per
call). Checked against an independent rendering: the same generator forming the leg inverses
symbolically from the leg joints alone (build_source(inverse_input=False), the form the thesis
comparison counts). Physics is test_reference.py's job; here the two code paths must agree, the
generated leg functions must really contain no inverse of their own, and the geometry's constant
cos/sin (G_TRIG) must be those of the MDH rows."""

import math
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.artifact.format import exec_verified
from pkm_dynamics.generator.generate import build_source
from pkm_dynamics.runtime.native import geometry_vector
from pkm_dynamics.core.rotations import quaternion_rows
from pkm_dynamics.kinematics.trajectory import random_states

HERE = Path(__file__).resolve().parent
# 3T3R in the leg frame, planar (reduced rows), 3T0R, and one robot outside config/robots
ROBOTS = [HERE.parent / "config" / "robots" / f"{r}.yaml" for r in ("6UPS", "3RRR", "delta")] + \
         [HERE / "robots" / "3PRR.yaml"]


@pytest.fixture(scope="module", params=ROBOTS, ids=lambda p: p.stem)
def pair(request):
    model = load_model(request.param, backend="python")
    source = build_source(model.definition, model.info["parameters"], inverse_input=False)[0]
    return model, exec_verified(source.encode(), f"pkm_self_contained_{model.name}")


def _rotation_rows(quaternion):
    return [list(r) for r in quaternion_rows(*quaternion)]


def test_ik_inverse_path_agrees_with_symbolic_inverse(pair):
    model, self_contained = pair
    states = random_states(model.definition, model.values, n=12, rng=np.random.default_rng(11))
    f, p = model._module, model._params
    for k in range(12):
        pos, rot = states.position[k].tolist(), _rotation_rows(states.quaternion[k].tolist())
        legs = [s.solve_inverse(s.target(pos, rot), s.home) for s in model._solvers]
        q, b_inv = [leg[0] for leg in legs], [leg[2] for leg in legs]
        x = [v for row in rot for v in row] + [float(v) for a in (states.linear_velocity, states.angular_velocity,
                                                                  states.linear_acceleration,
                                                                  states.angular_acceleration) for v in a[k]]
        for name in ("platform_wrench", "inverse_jacobian"):
            got = np.array(getattr(f, name)(math.sin, math.cos, math.sqrt, x, q, b_inv, p))
            want = np.array(getattr(self_contained, name)(math.sin, math.cos, math.sqrt, x, q, p))
            scale = max(1.0, float(np.max(np.abs(want))))
            assert np.max(np.abs(got - want)) <= 1e-10 * scale, (model.name, name, k, np.max(np.abs(got - want)))


def test_leg_functions_hold_no_inverse(pair):
    """The artifact's wrench and J-row leg functions read B and divide by nothing but constants; the
    self-contained form divides by the leg Jacobian's determinant."""
    model, _ = pair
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


def test_geometry_carries_the_rows_constant_cos_sin(pair):
    model, _ = pair
    n_t = model.definition.n_leg_joints
    g = geometry_vector(model._solvers, n_t)
    trig = g[-4 * n_t:]
    for j, row in enumerate(model._solvers[0].chain):
        assert trig[4 * j:4 * j + 4] == [math.cos(row["gamma"]), math.sin(row["gamma"]), math.cos(row["alpha"]),
                                         math.sin(row["alpha"])]
