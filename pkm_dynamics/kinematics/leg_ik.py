"""The one Newton iteration of every leg inverse kinematics (runtime IK on the generated leg_ik,
the numeric IK of `show`/URDF/MJCF, the coupling-angle closure, the full-frame legs).

Steps are limited to MAX_STEP (a bad start must not jump branches); one state works on Python
floats, a batch on NumPy arrays (one value per state). The assembly-mode check (branch
signatures) is the caller's (ik.LegSolver), on the solution this returns.
"""

import contextlib
import math

import numpy as np

from pkm_dynamics.core.errors import StateError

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


def square_step(jac, err):
    """Newton step of a square 2x2/3x3 system (solve_small)."""
    return solve_small(jac, err)[0]


def least_squares_step(jac, err):
    """Gauss–Newton step of an over-determined consistent system (arrays of one state)."""
    return np.linalg.lstsq(np.asarray(jac, float), np.asarray(err, float), rcond=None)[0]


def _residual(err, batch):
    if batch:
        return np.sqrt(sum(e * e for e in err))
    return math.sqrt(math.fsum([e * e for e in err]))


def _check_finite(res, leg, batch):
    what = "non-finite intermediate result (inverse kinematics residual): an input is too large"
    if not batch and not math.isfinite(res):
        raise StateError(f"leg {leg + 1}: {what}")
    if batch and not np.all(np.isfinite(res)):
        raise StateError(f"state {int(np.argmax(~np.isfinite(res)))}: leg {leg + 1}: {what}")


def _limited_step(q, dq, batch):
    """(q + the step limited to MAX_STEP, False if one state's step is not finite)."""
    if batch:
        step = np.sqrt(sum(d * d for d in dq))
        scale = np.where(np.isfinite(step), np.minimum(1.0, MAX_STEP / np.maximum(step, 1e-300)), 0.0)
        return [qi + scale * np.nan_to_num(d) for qi, d in zip(q, dq)], True
    step = math.sqrt(sum(d * d for d in dq))
    if not math.isfinite(step):
        return q, False
    scale = min(1.0, MAX_STEP / max(step, 1e-300))
    return [qi + scale * d for qi, d in zip(q, dq)], True


def newton(linearise, q0, leg, step=square_step, batch=False, tolerance=IK_TOLERANCE):
    """Newton from ``q0``: (q, residual, err, jac, aux) at the last linearisation.

    ``linearise(q)`` returns (err, jac, aux): the residual rows, their Jacobian with respect to q
    (so that ``step(jac, err)`` is the update) and anything the caller wants back from the last
    linearisation. One state stops when its residual is below ``tolerance`` (a non-converged or
    non-finite one returns residual inf); a batch stops when all are. A non-finite first residual
    (an input too large) is a StateError naming ``leg`` (0-based).
    """
    q = [np.array(v, dtype=float) for v in q0] if batch else list(q0)
    res = math.inf
    with np.errstate(all="ignore") if batch else contextlib.nullcontext():
        for it in range(MAX_ITERATIONS):
            err, jac, aux = linearise(q)
            res = _residual(err, batch)
            if it == 0:
                _check_finite(res, leg, batch)
            if np.all(res < tolerance) if batch else res < tolerance:
                return q, res, err, jac, aux
            q, finite = _limited_step(q, step(jac, err), batch)
            if not finite:
                break
    return q, res if batch or math.isfinite(res) else math.inf, err, jac, aux
