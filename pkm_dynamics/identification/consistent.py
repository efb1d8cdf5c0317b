"""The physically consistent solution: the base parameters closest to the weighted least-squares fit
(in its own metric, AᵀA of the weighted rows) that come from standard parameters with every body's
mass positive and its pseudo-inertia positive definite (Wensing, Kim & Slotine 2017):

    J_b = [[½ tr(I_b) 1 − I_b, h_b], [h_bᵀ, m_b]] ⪰ ε 1,   h_b = m_b r_com,b,   I_b about the body origin

a semidefinite program (CVXPY, solved by Clarabel or SCS). p_base = K p_std is linear in the
DynPar 2 parameters; K is fitted from the regressors at random states (Y_std = Y_base K).
"""

import warnings

import numpy as np

from pkm_dynamics.core.optional import require
from pkm_dynamics.identification import regression as reg
from pkm_dynamics.kinematics.trajectory import random_states
from pkm_dynamics.runtime.regressor import regressor_batch

MARGIN = 1e-6            # ε: kg, kg·m² (strictly positive definite)
FIELDS = ("m", "mx", "my", "mz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")


def regrouping_matrix(model, n_states=60):
    """K (n_base, n_std) with p_base = K p_std, and the DynPar 2 names."""
    states = random_states(model.definition, model.values, n=n_states, rng=11).arrays()
    y_std, std_names, _ = regressor_batch(model, *states, base=False)
    y_base, _, _ = regressor_batch(model, *states, base=True)
    k, *_ = np.linalg.lstsq(y_base.reshape(-1, y_base.shape[-1]), y_std.reshape(-1, y_std.shape[-1]), rcond=None)
    return k, std_names


def _bodies(std_names):
    """{suffix: [index of m, mx, ..., Iyz]} of every body of the DynPar 2 names."""
    out = {}
    for i, name in enumerate(std_names):
        for f in sorted(FIELDS, key=len, reverse=True):
            if name.startswith(f):
                out.setdefault(name[len(f):], {})[f] = i
                break
    return {b: [d[f] for f in FIELDS] for b, d in out.items() if len(d) == len(FIELDS)}


def consistent_solution(model, stacked, efforts, estimate):
    """({name: value} of the consistent base parameters (friction refitted with them), the solver status)."""
    cp = require("cvxpy")
    a, tau = reg.masked(stacked, efforts)
    w = (1.0 / estimate.actuator_sigma)[None, :, None]
    aw, yw = (a * w).reshape(-1, a.shape[-1]), (tau * w[..., 0]).reshape(-1)
    k, std_names = regrouping_matrix(model)
    n_base = k.shape[0]
    n_fric = a.shape[-1] - n_base
    scale = np.maximum(np.linalg.norm(aw, axis=0), 1e-300)       # columns of unit norm: a well-scaled problem
    q, r = np.linalg.qr(aw / scale)
    p_std, fric = cp.Variable(len(std_names)), cp.Variable(n_fric)
    x = cp.hstack([k @ p_std, fric]) if n_fric else k @ p_std
    objective = cp.Minimize(cp.sum_squares(r @ cp.multiply(scale, x) - q.T @ yw))
    constraints = []
    for idx in _bodies(std_names).values():
        m, mx, my, mz, ixx, iyy, izz, ixy, ixz, iyz = (p_std[i] for i in idx)
        inertia = cp.bmat([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        half_trace = 0.5 * (ixx + iyy + izz)
        sigma = half_trace * np.eye(3) - inertia
        h = cp.reshape(cp.hstack([mx, my, mz]), (3, 1), order="F")
        pseudo = cp.bmat([[sigma, h], [h.T, cp.reshape(m, (1, 1), order="F")]])
        constraints += [m >= MARGIN, 0.5 * (pseudo + pseudo.T) >> MARGIN * np.eye(4)]
    problem = cp.Problem(objective, constraints)
    solver = "CLARABEL" if "CLARABEL" in cp.installed_solvers() else "SCS"
    with warnings.catch_warnings():       # an inaccurate solution is reported by its status instead
        warnings.simplefilter("ignore", UserWarning)
        problem.solve(solver=solver)
    if problem.status not in ("optimal", "optimal_inaccurate"):
        raise reg.IdentificationError(f"the physically consistent problem is {problem.status} ({solver})")
    values = np.concatenate([k @ p_std.value, fric.value if n_fric else []])
    return dict(zip(stacked.names, (float(v) for v in values))), f"{problem.status} ({solver.lower()})"
