"""A forward kinematics of the MDH chain written for the tests, independent of the library's IK,
leg_frames and generated code (robot-definition.md: T = Rz(γ) Tz(b) Rx(α) Tx(d) Rz(θ) Tz(r), the
joint value added to θ for R, to r for P), and an IK by scipy's least squares on it.

Test modules import it as a plain helper (like corpus_cases.py).
"""

import math

import numpy as np
from scipy.optimize import least_squares


def _rot(axis, angle):
    c, s = math.cos(angle), math.sin(angle)
    t = np.eye(4)
    i, j = {"x": (1, 2), "z": (0, 1)}[axis]
    t[i, i], t[i, j], t[j, i], t[j, j] = c, -s, s, c
    return t


def _shift(axis, length):
    t = np.eye(4)
    t["xyz".index(axis), 3] = length
    return t


def mdh_transform(row, q):
    """4×4 transform of one MDH row with joint value ``q``."""
    theta, r = (row["theta"] + q, row["r"]) if row["type"] == "R" else (row["theta"], row["r"] + q)
    return _rot("z", row["gamma"]) @ _shift("z", row["b"]) @ _rot("x", row["alpha"]) @ _shift("x", row["d"]) @ \
        _rot("z", theta) @ _shift("z", r)


def frames(chain, upto, q):
    """Transforms of MDH frames 1..upto in the leg base frame; joints past ``q`` at 0."""
    t, out = np.eye(4), []
    for j in range(upto):
        t = t @ mdh_transform(chain[j], q[j] if j < len(q) else 0.0)
        out.append(t)
    return out


def coupling_point(chain, coupling_joint, q):
    """Origin of MDH frame ``coupling_joint`` in the leg base frame."""
    return frames(chain, coupling_joint, q)[-1][:3, 3]


def leg_point_in_base(leg, chain, coupling_joint, q):
    """The coupling point in frame 0 for the leg values ``leg`` (base_position, base_rotation)."""
    return leg.base_position + leg.base_rotation @ coupling_point(chain, coupling_joint, q)


def branch_offset(q, home, types):
    """q − home with revolute joints wrapped to (−π, π]: zero for the same solution."""
    d = np.asarray(q, dtype=float) - np.asarray(home, dtype=float)
    wrapped = (d + math.pi) % (2 * math.pi) - math.pi
    return np.where(np.asarray(types) == "R", wrapped, d)


def other_solutions(leg, chain, coupling_joint, target, home, n_seeds=60, seed=5):
    """Leg joint solutions reaching ``target`` (frame 0) that differ from ``home``, found by least
    squares on this module's forward kinematics from random seeds (distinct up to 2π)."""
    n = len(home)
    types = [row["type"] for row in chain[:n]]
    rng = np.random.default_rng(seed)
    scale = max(1.0, float(np.max(np.abs(home))))
    found = []
    for _ in range(n_seeds):
        q0 = np.array([h + (rng.uniform(-math.pi, math.pi) if t == "R" else rng.uniform(-1.0, 1.0) * scale)
                       for h, t in zip(home, types)])
        fit = least_squares(lambda q: leg_point_in_base(leg, chain, coupling_joint, q) - target, q0,
                            xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.max(np.abs(fit.fun)) > 1e-11:
            continue
        off = branch_offset(fit.x, home, types)
        if np.max(np.abs(off)) > 1e-4 and all(np.max(np.abs(off - branch_offset(f, home, types))) > 1e-6
                                              for f in found):
            found.append(fit.x)
    return found
