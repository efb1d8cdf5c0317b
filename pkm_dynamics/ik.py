"""Numeric leg inverse kinematics (Newton on the generated coupling-point kinematics).

Each leg solves S_t (R_A x_K(q) + a) = S_t (r_P + R_P p) for its joints q (S_t: the free
translational rows), with the generated Jacobian. Works on Python floats (one state, fast) and
on NumPy arrays (a batch, vectorised across states). The same small explicit 2x2/3x3 solve is
used for both, so there is one code path.
"""

import functools
import math

import numpy as np

from .errors import IKError, SingularityError

IK_TOLERANCE = 1e-12       # m, norm of the coupling-point residual in the free directions
PLANE_TOLERANCE = 1e-9     # m, residual allowed in the non-free direction (planar robots)
MAX_ITERATIONS = 60
MAX_STEP = 0.5             # rad or m per Newton step (keeps a bad start from jumping branches)


def solve_small(b, e):
    """x with b x = e for a 2x2 or 3x3 ``b`` (nested lists) of floats or arrays, and b⁻¹."""
    if len(e) == 2:
        (a, bb), (c, d) = b
        det = a * d - bb * c
        inv = [[d, -bb], [-c, a]]
    else:
        (a, bb, c), (d, ee, f), (g, h, i) = b
        inv = [[ee * i - f * h, c * h - bb * i, bb * f - c * ee],
               [f * g - d * i, a * i - c * g, c * d - a * f],
               [d * h - ee * g, bb * g - a * h, a * ee - bb * d]]
        det = a * inv[0][0] + bb * inv[1][0] + c * inv[2][0]
    if isinstance(det, float):
        inv_det = 1.0 / det if det != 0.0 else math.inf
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            inv_det = 1.0 / det
    inv = [[x * inv_det for x in row] for row in inv]
    if len(e) == 2:
        x = [inv[0][0] * e[0] + inv[0][1] * e[1], inv[1][0] * e[0] + inv[1][1] * e[1]]
    else:
        x = [r[0] * e[0] + r[1] * e[1] + r[2] * e[2] for r in inv]
    return x, inv


def condition_1norm(b, inv):
    """κ₁ = ‖B‖₁ ‖B⁻¹‖₁ (max column sums), elementwise for batches."""
    n = len(b)

    def norm1(m):
        cols = [sum(abs(m[r][c]) for r in range(n)) for c in range(n)]
        if all(isinstance(c, float) for c in cols):
            return max(cols)
        return functools.reduce(np.maximum, cols)

    return norm1(b) * norm1(inv)


class LegSolver:
    """IK of one leg; ``fn`` is the generated ``leg_ik`` (coupling point and Jacobian in frame A)."""

    def __init__(self, fn, params, base_rotation, base_position, coupling, free_rows, n_joints,
                 leg_index, max_condition):
        self.fn, self.params = fn, params
        self.ra = [[float(x) for x in row] for row in base_rotation]
        self.a = [float(x) for x in base_position]
        self.p = [float(x) for x in coupling]
        self.rows = list(free_rows)
        self.other = [i for i in range(3) if i not in self.rows]
        self.n = n_joints
        self.leg = leg_index
        self.max_condition = max_condition

    def target(self, position, rotation):
        """Coupling point in frame 0 for a platform pose (lists of floats or arrays)."""
        p = self.p
        return [position[i] + rotation[i][0] * p[0] + rotation[i][1] * p[1] + rotation[i][2] * p[2] for i in range(3)]

    def _linearise(self, q, target, sin, cos, sqrt):
        out = self.fn(sin, cos, sqrt, q, self.params)
        n, ra = self.n, self.ra
        x, jac = out[:3], out[3:]
        e0 = [target[i] - self.a[i] - (ra[i][0] * x[0] + ra[i][1] * x[1] + ra[i][2] * x[2]) for i in range(3)]
        b = [[ra[i][0] * jac[c] + ra[i][1] * jac[n + c] + ra[i][2] * jac[2 * n + c] for c in range(n)]
             for i in self.rows]
        return e0, b

    def solve(self, target, q0, sin=math.sin, cos=math.cos, sqrt=math.sqrt):
        """Newton from ``q0`` for one state (floats); returns (q, κ₁ of B)."""
        q = list(q0)
        rows = self.rows
        for _ in range(MAX_ITERATIONS):
            e0, b = self._linearise(q, target, sin, cos, sqrt)
            err = [e0[i] for i in rows]
            res = math.sqrt(math.fsum([e * e for e in err]))
            if res < IK_TOLERANCE:
                break
            dq, _ = solve_small(b, err)
            step = math.sqrt(sum(d * d for d in dq))
            if not math.isfinite(step):
                break
            scale = min(1.0, MAX_STEP / max(step, 1e-300))
            q = [qi + scale * d for qi, d in zip(q, dq)]
        else:
            res = math.inf if not math.isfinite(res) else res
        if not res < IK_TOLERANCE:
            raise IKError(f"leg {self.leg + 1}: inverse kinematics did not converge (residual {res:.3g} m): "
                          "pose outside the workspace or at a leg singularity")
        off = max((abs(e0[i]) for i in self.other), default=0.0)
        if off > PLANE_TOLERANCE:
            raise IKError(f"leg {self.leg + 1}: the coupling point cannot reach the pose "
                          f"(residual {off:.3g} m in a direction the leg cannot move)")
        _, inv = solve_small(b, err)
        kappa = condition_1norm(b, inv)
        if not kappa <= self.max_condition:
            raise SingularityError(f"leg {self.leg + 1}: leg Jacobian is singular or ill-conditioned "
                                   f"(condition {kappa:.3g} > {self.max_condition:.3g})")
        return q, kappa

    def solve_batch(self, target, q0):
        """Newton for N states at once (arrays); states that fail raise with the first index."""
        q = [np.array(v, dtype=float) for v in q0]
        rows = self.rows
        with np.errstate(all="ignore"):
            for _ in range(MAX_ITERATIONS):
                e0, b = self._linearise(q, target, np.sin, np.cos, np.sqrt)
                err = [e0[i] for i in rows]
                res = np.sqrt(sum(e * e for e in err))
                if np.all(res < IK_TOLERANCE):
                    break
                dq, _ = solve_small(b, err)
                step = np.sqrt(sum(d * d for d in dq))
                scale = np.where(np.isfinite(step), np.minimum(1.0, MAX_STEP / np.maximum(step, 1e-300)), 0.0)
                q = [qi + scale * np.nan_to_num(d) for qi, d in zip(q, dq)]
            _, inv = solve_small(b, err)
            kappa = condition_1norm(b, inv)
        bad = ~(res < IK_TOLERANCE)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise IKError(f"leg {self.leg + 1}, state {k}: inverse kinematics did not converge (residual "
                          f"{float(res[k]):.3g} m): pose outside the workspace or at a leg singularity")
        off = np.max([np.abs(e0[i]) for i in self.other], axis=0) if self.other else np.zeros_like(res)
        if np.any(off > PLANE_TOLERANCE):
            k = int(np.argmax(off))
            raise IKError(f"leg {self.leg + 1}, state {k}: the coupling point cannot reach the pose "
                          f"(residual {float(off[k]):.3g} m in a direction the leg cannot move)")
        if np.any(~(kappa <= self.max_condition)):
            k = int(np.argmax(~(kappa <= self.max_condition)))
            raise SingularityError(f"leg {self.leg + 1}, state {k}: leg Jacobian is singular or ill-conditioned "
                                   f"(condition {float(kappa[k]):.3g} > {self.max_condition:.3g})")
        return q, kappa
