"""The numeric MDH chain (kinematics/chain.py) and the numeric leg IK of show/URDF/MJCF
(kinematics/leg_frames.py on ik.LegSolver): checked against an elementary-matrix product written
here and against the mirrored elbow solution of a planar R-R leg."""
import math

import numpy as np

from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.kinematics import chain, leg_frames


def _elementary(axis, angle=0.0, shift=(0.0, 0.0, 0.0)):
    t = np.eye(4)
    c, s = math.cos(angle), math.sin(angle)
    if axis == "z":
        t[:2, :2] = [[c, -s], [s, c]]
    else:
        t[1:3, 1:3] = [[c, -s], [s, c]]
    t[:3, 3] = shift
    return t


def _row_4x4(row, q):
    theta = row["theta"] + (q if row["type"] == "R" else 0.0)
    r = row["r"] + (q if row["type"] == "P" else 0.0)
    return (_elementary("z", row["gamma"]) @ _elementary("z", 0, (0, 0, row["b"])) @ _elementary("x", row["alpha"])
            @ _elementary("z", 0, (row["d"], 0, 0)) @ _elementary("z", theta) @ _elementary("z", 0, (0, 0, r)))


def test_chain_transforms_match_the_elementary_product():
    rng = np.random.default_rng(7)
    rows = [{"type": t, **{k: float(rng.uniform(-1, 1)) for k in ("gamma", "b", "alpha", "d", "theta", "r")}}
            for t in "RPRRR"]
    q = rng.uniform(-2, 2, len(rows))
    t = np.eye(4)
    for row, qj, (rot, org) in zip(rows, q, chain.chain_transforms(rows, list(q))):
        t = t @ _row_4x4(row, qj)
        assert np.allclose(rot, t[:3, :3], atol=1e-14) and np.allclose(org, t[:3, 3], atol=1e-14)
    jac, _ = chain.frame_jacobian(rows, list(q), t[:3, 3])
    eps = 1e-6          # central differences of the end point and of the rotation
    for j in range(len(rows)):
        dq = np.zeros(len(rows))
        dq[j] = eps
        plus, minus = chain.chain_transforms(rows, list(q + dq))[-1], chain.chain_transforms(rows, list(q - dq))[-1]
        assert np.allclose(jac[:3, j], (np.array(plus[1]) - np.array(minus[1])) / (2 * eps), atol=1e-8)
        rot = np.array(chain.chain_transforms(rows, list(q))[-1][0])
        w = (np.array(plus[0]) - np.array(minus[0])) / (2 * eps) @ rot.T
        assert np.allclose(jac[3:, j], [w[2, 1], w[0, 2], w[1, 0]], atol=1e-8)


def test_numeric_leg_ik_keeps_the_assembly_mode_of_ik_seed():
    d = load_definition(resolve_robot("3RRR"))
    v = d.values()
    legs = leg_frames.LegChains(d, v)
    q_home = legs.solve_legs(v.home_position, v.home_rotation)
    a1, a2 = v.chain[1]["d"], v.chain[2]["d"]
    for i, (q1, q2) in enumerate(q_home):
        point = (_row_4x4(v.chain[0], q1) @ _row_4x4(v.chain[1], q2) @ _row_4x4(v.chain[2], 0.0))[:3, 3]
        assert math.isclose(np.linalg.norm(point[:2]) ** 2, a1 * a1 + a2 * a2 + 2 * a1 * a2 * math.cos(q2))
        psi = math.atan2(point[1], point[0])
        mirrored = [2 * psi - q1, -q2]            # the other elbow: the same coupling point
        target = v.home_position + v.home_rotation @ np.asarray(v.legs[i].coupling)
        q = legs.solve_leg(i, target, mirrored)
        assert np.allclose(q, [q1, q2], atol=1e-9), (q, q1, q2)
