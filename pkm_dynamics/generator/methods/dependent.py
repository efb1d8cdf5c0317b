"""3T2R platforms (robot-definition.md, "3T2R platforms") in the two reference projections: the
rotation about the tool axis, fixed by the legs, eliminated at run time in each method's own
coordinates.

Both methods are generated on the whole twist (``Setup.dependent``): six platform coordinates u,
the last of them the rotation about the tool axis z. Each method's generated ``closure_terms``
gives, per leg j, its full-frame closure at the velocity and the acceleration level in those
coordinates,

    C_j q̇_j = E_j u̇,     C_j q̈_j = E_j ü + b_j,

C_j the leg's 6 × n frame matrix (``leg_frames``, rank n), so P_j = I − C_j C_j⁺ are the rows the
leg cannot move. The leg follows u̇ only if P_j E_j u̇ = 0; with the five free rates u̇_f given, the
legs fix the sixth (least squares over the legs, exact on the loop closure):

    u̇_6 = ℓᵀ u̇_f,   ℓ = −Σ_j (P_j E_j,f)ᵀ P_j e_j / Σ_j |P_j e_j|²   (e_j the last column of E_j),
    ü_6 = ℓᵀ ü_f + β,  β = −Σ_j (P_j e_j)ᵀ P_j b_j / Σ_j |P_j e_j|²,

so u̇ = T u̇_f, T = [I; ℓᵀ] (6 × 5). The generated τ (six rows) and actuator rows J_a6 (n_legs × 6)
at the state with these dependent rates reduce by virtual power (the actuators see only motions
u̇ = T u̇_f): τ_a = (J_a6 T)⁻ᵀ Tᵀ τ_6.

- constraint: u = z = (r_P, φ1, φ2, φ3) with R = R_a1(φ1) R_a2(φ2) Rz(φ3) (a convention whose
  last axis is z: φ3 is the rotation about the tool axis, and T(φ)'s last column is z). E_j = A_j,
  b_j = Ȧ_j ż − Ċ_j q̇_j. Adding λ z to ω adds λ to φ̇3 alone, μ z to ω̇ adds μ to φ̈3 alone, so the
  free Euler rates come from the tool axis' motion ω_in, ω̇_in as they are.
- newton_euler: u̇ = [v; Rᵀ ω] (the main model's free ṡ = [v; ω·x_P; ω·y_P] and ω·z), [v; ω] = W u̇
  with W = diag(I, R), E_j = G_j W, G_j = [I, −[r_j]×; 0, I], b_j = [ω × (ω × r_j); 0] − [a_B⁰; ω̇_n⁰]
  (the forward recursion's bias at q̈ = 0); ü = [a; Rᵀ ω̇].

In both, ω̇'s part normal to z is ω̇_in + (ω·z) ω × z (ω̇_in = z × z̈, ż = ω × z).
"""

from dataclasses import dataclass
import math

import numpy as np

from pkm_dynamics.core.checks import tool_axis_violation
from pkm_dynamics.core.errors import IKError, StateError
from pkm_dynamics.core.rotations import skew
from pkm_dynamics.kinematics.tool_axis import TORSION_SENSITIVITY, torsion_singular_message

FRAME_ROWS = 6
N_FREE = 5


def leg_frame_matrices(module, x, q, params, n_q):
    """(C_j (6 × n), C_j⁺ (n × 6)) of every leg from the generated ``leg_frames`` at the joints ``q``:
    the Moore–Penrose inverse (rank n on the platform's DOF manifold: the exact left inverse there)."""
    frames = np.array(module.leg_frames(math.sin, math.cos, math.sqrt, x, q, params), dtype=float)
    frames = frames.reshape(-1, FRAME_ROWS, n_q)
    return list(frames), [np.linalg.pinv(f) for f in frames]


class DependentCoordinate:
    """The sixth coordinate's rate and acceleration as the legs' constraint rows fix them (module doc)."""

    def __init__(self, projectors, matrices):
        self.projectors = projectors
        self.columns = [p @ e[:, -1] for p, e in zip(projectors, matrices)]      # P_j e_j
        self.den = sum(float(c @ c) for c in self.columns)
        if not self.den > TORSION_SENSITIVITY:
            raise IKError(torsion_singular_message(self.den))
        ell = -sum((p @ e[:, :N_FREE]).T @ c for p, e, c in zip(projectors, matrices, self.columns)) / self.den
        self.twist_map = np.vstack([np.eye(N_FREE), ell])

    def acceleration(self, free, biases):
        """(ü (6,) from the five free accelerations and the legs' biases b_j, its part at zero free
        accelerations [0; β])."""
        beta = -sum(float(c @ (p @ b)) for c, p, b in zip(self.columns, self.projectors, biases)) / self.den
        bias = beta * np.eye(FRAME_ROWS)[-1]
        return self.twist_map @ np.asarray(free, float) + bias, bias


class _EulerCoordinates:
    """The constraint method's u = z: X = (z, ż, z̈); closure_terms gives A_j and b_j per leg."""

    def __init__(self, rotation):
        self.rotation = rotation

    @staticmethod
    def rates(x):
        return np.array(x[6:12]), np.array(x[12:18])

    def angular_change(self, x, rates, accelerations):
        """(Δω, Δω̇) that give the state ``x`` the coordinate rates ``rates`` and accelerations
        ``accelerations``: they differ in φ̇3, φ̈3 only, which move ω, ω̇ along T's last column z."""
        z = self.rotation[:, 2]
        return z * (rates[5] - x[11]), z * (accelerations[5] - x[17])

    @staticmethod
    def closure(x, terms):
        e = np.array(terms[:36]).reshape(6, 6)
        return e, np.array(terms[36:42])

    terms_per_leg = 42

    @staticmethod
    def state_map(twist_map):
        """T_X: ż = T ż_f (X holds ż itself)."""
        return twist_map


class _TwistCoordinates:
    """The Newton–Euler method's u̇ = [v; Rᵀ ω]: X = [R, v, ω, a, ω̇]; closure_terms gives r_j and b_j."""

    def __init__(self, rotation):
        self.rotation = rotation
        self.w = np.block([[np.eye(3), np.zeros((3, 3))], [np.zeros((3, 3)), rotation]])

    def rates(self, x):
        rt = self.rotation.T
        return (np.concatenate([x[9:12], rt @ np.array(x[12:15])]),
                np.concatenate([x[15:18], rt @ np.array(x[18:21])]))

    def angular_change(self, x, rates, accelerations):
        """(Δω, Δω̇) that give the state ``x`` the coordinate rates ``rates`` and accelerations
        ``accelerations``."""
        return (self.rotation @ rates[3:] - np.array(x[12:15]),
                self.rotation @ accelerations[3:] - np.array(x[18:21]))

    def closure(self, x, terms):
        r = np.array(terms[:3])
        g = np.block([[np.eye(3), -skew(r)], [np.zeros((3, 3)), np.eye(3)]])
        return g @ self.w, np.array(terms[3:9])

    terms_per_leg = 9

    def state_map(self, twist_map):
        """T_X = W T: [v; ω] = W T ṡ (X holds v and ω)."""
        return self.w @ twist_map


@dataclass
class ClosedState:
    """A 3T2R state of one method with the dependent rates: its X, the legs' C_j⁺ (row-major, the
    generated functions' K), the six-row τ and J_a6 (n_legs × 6) there, T_X (6 × 5: the free rates to
    the velocity coordinates of X) and [0; β] in the coordinates u (ü at zero free accelerations)."""

    x: list
    k: list
    tau: np.ndarray
    jacobian: np.ndarray
    twist_map: np.ndarray
    acceleration_bias: np.ndarray


def evaluate(method, module, params, q, n_q, state, rotation, angular_velocity, angular_acceleration):
    """The :class:`ClosedState` of one 3T2R state: ``state(ω, ω̇)`` builds the method's X for the
    platform's angular rates (frame 0), ``rotation`` the closed orientation, ``angular_velocity`` and
    ``angular_acceleration`` the tool axis' ω_in, ω̇_in (⟂ z)."""
    w_in, dw_in = np.asarray(angular_velocity, float), np.asarray(angular_acceleration, float)
    problem = tool_axis_violation(rotation, w_in, dw_in)
    if problem:
        raise StateError(problem[1])
    coords = (_EulerCoordinates if method == "constraint" else _TwistCoordinates)(rotation)
    z = rotation[:, 2]
    x = state(w_in, dw_in)
    frames, pinvs = leg_frame_matrices(module, x, q, params, n_q)
    k = [[float(v) for v in p.ravel()] for p in pinvs]
    projectors = [np.eye(FRAME_ROWS) - c @ p for c, p in zip(frames, pinvs)]
    n_legs, per = len(q), coords.terms_per_leg

    def closures(x):
        out = np.array(module.closure_terms(math.sin, math.cos, math.sqrt, x, q, params, k), dtype=float)
        return [coords.closure(x, out[j * per:(j + 1) * per]) for j in range(n_legs)]

    dep = DependentCoordinate(projectors, [e for e, _ in closures(x)])       # E_j depends on the pose only
    rates = dep.twist_map @ coords.rates(x)[0][:N_FREE]
    dw, _ = coords.angular_change(x, rates, np.zeros(FRAME_ROWS))
    w = w_in + dw
    x = state(w, dw_in + float(w @ z) * np.cross(w, z))       # ω̇'s part normal to z, the dependent one 0
    accelerations, bias = dep.acceleration(coords.rates(x)[1][:N_FREE], [b for _, b in closures(x)])
    dw, ddw = coords.angular_change(x, rates, accelerations)
    x = state(w + dw, dw_in + float(w @ z) * np.cross(w, z) + ddw)
    tau = np.array(module.tau(math.sin, math.cos, math.sqrt, x, q, params, k), dtype=float)
    jac = np.array(module.jacobian(math.sin, math.cos, math.sqrt, x, q, params, k), dtype=float)
    return ClosedState(x, k, tau, jac.reshape(n_legs, FRAME_ROWS), coords.state_map(dep.twist_map), bias)


def efforts(method, closed):
    """τ_a = (J_a6 T)⁻ᵀ Tᵀ τ_6 (constraint: τ_6 = τ_z; newton_euler: τ_a,tree + the same of y)."""
    jac, t = closed.jacobian @ closed.twist_map, closed.twist_map
    if method == "constraint":
        return np.linalg.solve(jac.T, t.T @ closed.tau)
    n_legs = jac.shape[0]
    return closed.tau[:n_legs] + np.linalg.solve(jac.T, t.T @ closed.tau[n_legs:])


def reduced_terms(module, params, q, closed):
    """The constraint method's (M, c, g) of the five free coordinates z_f (τ_f = Tᵀ τ_z = M z̈_f + c + g)
    from its six-coordinate M_z, c_z, g_z: M = Tᵀ M_z T, c = Tᵀ (c_z + M_z [0; β]), g = Tᵀ g_z."""
    out = np.array(module.dynamics_terms(math.sin, math.cos, math.sqrt, closed.x, q, params, closed.k), dtype=float)
    m6, c6, g6 = out[:36].reshape(6, 6), out[36:42], out[42:48]
    t = closed.twist_map
    return t.T @ m6 @ t, t.T @ (c6 + m6 @ closed.acceleration_bias), t.T @ g6
