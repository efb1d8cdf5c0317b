"""The dependent rotation of a 3T2R platform (robot-definition.md, "3T2R platforms").

The state gives the position p and an orientation R_in whose z axis is the tool axis z; the legs
(full-frame legs, kinematics/full_frame.py) fix the rotation ψ about z: the platform's orientation
is R = R_in Rz(ψ). Leg j's frame residual e_j = [x_B* − x_B(q_j); log(R_B* R_B(q_j)ᵀ)] (frame 0)
depends on ψ through the target frame, ∂e_j/∂ψ = d_j = [z × r_j; z] (r_j = R p_j), and on q_j
through −J_j. The inputs of the tool axis' motion are ω_in = z × ż and ω̇_in = z × z̈ (both ⟂ z, a
function of the tool path alone); the platform's ω = ω_in + λ z, ω̇ = ω̇_in + λ ż + μ z
(ż = ω_in × z, λ and μ dependent). The loop closure e_j = 0 (all legs) is solved by Gauss–Newton on (ψ, q_1 .. q_n):
with P_j = I − J_j J_j⁺ the projector onto the rows a leg cannot move (its constraints),

    δψ = −Σ_j (P_j d_j)ᵀ (P_j e_j) / Σ_j |P_j d_j|²,   δq_j = J_j⁺ (e_j + d_j δψ),

warm-started like the leg IK (the previous orientation gives ψ's start). The same constraint
rows give the dependent rates: the frame twist G_j ṡ of every leg lies in the range of J_j, so
with ω = ω_in + λ z (ω_in ⟂ z given) λ = ℓᵀ [v; ω_in], ℓ = −Σ G_jᵀ P_j d_j / Σ |P_j d_j|², and
differentiating once more, with ω̇ = ω̇_0 + μ z, ω̇_0 = ω̇_in + λ ż,
μ = −Σ d_jᵀ P_j (a_B,j − J̇_j q̇_j) / Σ |P_j d_j|², a_B,j = [a + ω̇_0 × r + ω × (ω × r); ω̇_0].
"""

from dataclasses import dataclass
import math

import numpy as np

from pkm_dynamics.core.errors import IKError
from pkm_dynamics.core.rotations import skew
from pkm_dynamics.kinematics.chain import chain_transforms
from pkm_dynamics.kinematics.leg_ik import IK_TOLERANCE, MAX_ITERATIONS, MAX_STEP

TORSION_SENSITIVITY = 1e-9    # Σ |P_j d_j|² below this: the legs do not fix the rotation about the tool axis


def torsion_singular_message(sensitivity):
    """The error of a state where the legs do not fix the rotation about the tool axis (both evaluators)."""
    return ("3T2R: the legs do not fix the rotation about the tool axis here (constraint singularity, sensitivity "
            f"{sensitivity:.3g})")


def closure_message(residual):
    """The error of a loop closure that does not converge (both evaluators)."""
    return (f"3T2R: the loop closure of the legs (rotation about the tool axis) did not converge (residual "
            f"{residual:.3g}): pose outside the workspace or at a singularity")


def rz(angle):
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def torsion_start(rotation_in, previous):
    """ψ of R_in Rz(ψ) closest to the orientation ``previous`` (the warm start)."""
    m = np.asarray(rotation_in, float).T @ np.asarray(previous, float)
    return math.atan2(m[1, 0] - m[0, 1], m[0, 0] + m[1, 1])


def _constraint_rows(jac, d, pinv=None):
    """(P = I − J J⁺, P d) of one leg's 6 × n frame Jacobian ``jac`` (``pinv``: its J⁺ if known)."""
    proj = np.eye(6) - jac @ (np.linalg.pinv(jac) if pinv is None else pinv)
    return proj, proj @ d


def _torsion_column(z, r):
    return np.array([z[1] * r[2] - z[2] * r[1], z[2] * r[0] - z[0] * r[2], z[0] * r[1] - z[1] * r[0], *z])


def close_loop(solvers, position, rotation_in, psi, q_start):
    """(ψ, R = R_in Rz(ψ), q of every leg) with every leg's frame residual below IK_TOLERANCE.

    ``solvers``: the model's FullFrameLegSolver per leg; ``psi`` the start; ``q_start`` the legs'
    warm start. IKError when the closure does not converge (outside the workspace) or when the legs
    do not fix the rotation about the tool axis (a constraint singularity).
    """
    return close_loop_linearised(solvers, position, rotation_in, psi, q_start)[:3]


def close_loop_linearised(solvers, position, rotation_in, psi, q_start):
    """:func:`close_loop` and the legs' last linearisations [(residual, frame Jacobian, (frames,
    coupling point))] at the solution (what FullFrameLegSolver.accept and DependentRates take)."""
    position, rotation_in = np.asarray(position, float), np.asarray(rotation_in, float)
    z = rotation_in[:, 2]
    q = [list(map(float, qj)) for qj in q_start]
    worst = math.inf
    for _ in range(MAX_ITERATIONS):
        rot = rotation_in @ rz(psi)
        lin = [s._linearise(s.target(position, rot), qj) for s, qj in zip(solvers, q)]
        worst = max(float(np.linalg.norm(err)) for err, _, _ in lin)
        if worst < IK_TOLERANCE:
            return psi, rot, q, lin
        num = den = 0.0
        rows = []
        for s, (err, jac, _) in zip(solvers, lin):
            pinv = np.linalg.pinv(jac)          # J has full column rank: J⁺ e is the least-squares step
            d = _torsion_column(z, rot @ s.coupling)
            pd, pe = d - jac @ (pinv @ d), err - jac @ (pinv @ err)
            num += float(pd @ pe)
            den += float(pd @ pd)
            rows.append((err, pinv, d))
        if not den > TORSION_SENSITIVITY:
            raise IKError(torsion_singular_message(den))
        dpsi = -num / den
        scale = min(1.0, MAX_STEP / max(abs(dpsi), 1e-300))
        psi += scale * dpsi
        for j, (err, pinv, d) in enumerate(rows):
            dq = pinv @ (err + d * (scale * dpsi))
            step = float(np.linalg.norm(dq))
            dq *= min(1.0, MAX_STEP / max(step, 1e-300))
            q[j] = [float(a + b) for a, b in zip(q[j], dq)]
    raise IKError(closure_message(worst))


def _cross(a, b):
    """a × b of two 3-vectors (np.cross costs ~10 times more on vectors this small)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def frame_jdot_qd(rows, base_rotation, q, qd, m, frames=None):
    """J̇ q̇ (6,, frame 0) of a leg's frame Jacobian at B = origin of frame m (1-based), all chain joints
    (``frames``: chain_transforms at ``q`` when the caller has them)."""
    frames = chain_transforms(rows, list(q)) if frames is None else frames
    axes = [np.array([rot[0][2], rot[1][2], rot[2][2]]) for rot, _ in frames]
    origins = [np.array(org) for _, org in frames]
    revolute = [row["type"] == "R" for row in rows]
    point = origins[m - 1]

    def point_velocity(x, upto):
        return sum((_cross(axes[i], x - origins[i]) if revolute[i] else axes[i]) * qd[i] for i in range(upto))

    v_point = point_velocity(point, len(rows))
    out = np.zeros(6)
    omega = np.zeros(3)
    for k in range(len(rows)):
        z_dot = _cross(omega, axes[k])
        if revolute[k]:
            o_dot = point_velocity(origins[k], k)
            out[:3] += (_cross(z_dot, point - origins[k]) + _cross(axes[k], v_point - o_dot)) * qd[k]
            out[3:] += z_dot * qd[k]
            omega = omega + axes[k] * qd[k]
        else:
            out[:3] += z_dot * qd[k]
    return np.concatenate([base_rotation @ out[:3], base_rotation @ out[3:]])


class DependentRates:
    """The dependent rotation's rate and acceleration at one closed state, and the map T (6 × 5)
    from the five free quasi-velocities ṡ = [v; ω·x_P; ω·y_P] to the twist [v; ω] (frame 0)."""

    def __init__(self, solvers, rotation, q_legs, pinvs, linearised=None):
        """``pinvs``: J_B⁺ (row-major) of each leg at ``q_legs``; ``linearised``: the legs'
        linearisations there (close_loop_linearised), else they are formed here."""
        self.rotation = np.asarray(rotation, float)
        self.z = self.rotation[:, 2]
        self.legs = []
        ell, den = np.zeros(6), 0.0
        for k, (s, q, pinv) in enumerate(zip(solvers, q_legs, pinvs)):
            r = self.rotation @ s.coupling
            pinv = np.asarray(pinv, float).reshape(len(q), 6)
            _, jac, (frames, _) = (s._linearise(s.target(np.zeros(3), self.rotation), q) if linearised is None
                                   else linearised[k])
            proj, pd = _constraint_rows(jac, _torsion_column(self.z, r), pinv)
            transfer = np.block([[np.eye(3), -skew(r)], [np.zeros((3, 3)), np.eye(3)]])
            ell -= transfer.T @ (proj @ pd)
            den += float(pd @ pd)
            self.legs.append((s, q, pinv, r, transfer, proj, pd, frames))
        if not den > TORSION_SENSITIVITY:
            raise IKError(torsion_singular_message(den))
        self.den, self.ell = den, ell / den
        basis = self.rotation[:, :2]
        self.twist_map = np.zeros((6, 5))          # T: [v; ω] = T ṡ
        self.twist_map[:3, :3] = np.eye(3)
        self.twist_map[3:, :3] = np.outer(self.z, self.ell[:3])
        self.twist_map[3:, 3:] = basis + np.outer(self.z, self.ell[3:] @ basis)

    def angular_velocity(self, v, w_in):
        """ω = ω_in + λ z."""
        return np.asarray(w_in, float) + self.z * float(self.ell @ np.concatenate([v, w_in]))

    def angular_acceleration(self, v, w, a, dw_in):
        """(ω̇ = ω̇_in + λ ż + μ z, the legs' chain joint rates q̇_j = J_j⁺ G_j [v; ω]) for the platform's
        ω = ω_in + λ z (:meth:`angular_velocity`) and ω̇_in = z × z̈."""
        twist = np.concatenate([v, w])
        dw_in = np.asarray(dw_in, float) + float(w @ self.z) * _cross(w, self.z)      # + λ ż
        num, rates = 0.0, []
        for s, q, pinv, r, transfer, proj, pd, frames in self.legs:
            qd = pinv @ (transfer @ twist)
            a_b = np.concatenate([a + _cross(dw_in, r) + _cross(w, _cross(w, r)), dw_in])
            bias = frame_jdot_qd(s.chain, s.base_rotation, q, qd, s.m, frames)
            num += float(pd @ (proj @ (a_b - bias)))
            rates.append(qd)
        return dw_in - self.z * (num / self.den), rates


def tool_axis_inputs(rotation, angular_velocity, angular_acceleration):
    """(ω_in = z × ż, ω̇_in = z × z̈) of a platform motion with orientation R (z = R e_z), ω and ω̇
    (3,) or (N, 3) (frame 0): what a 3T2R model takes for that motion of the tool axis."""
    rot = np.asarray(rotation, float)
    z = rot[..., :, 2]
    w, dw = np.asarray(angular_velocity, float), np.asarray(angular_acceleration, float)
    along_w = np.sum(w * z, axis=-1, keepdims=True)
    w_in = w - along_w * z
    dw_in = dw - np.sum(dw * z, axis=-1, keepdims=True) * z + along_w * np.cross(z, w)
    return w_in, dw_in


@dataclass
class ClosedState:
    """One state on the legs' loop closure: x (21 floats [R, v, ω, a, ω̇] of the closed motion), the
    legs' chain joints, their rates and J_B⁺, the dependent rates and ψ."""

    x: list
    q_legs: list
    pinvs: list
    rates: DependentRates
    torsion: float
    qd_legs: list = None


def closed_state(solvers, q_start, previous_rotation, pos, rot_in, motion):
    """The :class:`ClosedState` of one state (pos, R_in 3 x 3, motion v, ω_in, a, ω̇_in) from the
    warm start ``q_start`` (legs) and ``previous_rotation`` (the last closed R), with every leg's
    checks (condition, assembly mode, limits) on the closure's own last linearisation."""
    v, w_in, a, dw_in = (np.asarray(m, float) for m in motion)
    psi, rot, q, lin = close_loop_linearised(solvers, pos, rot_in, torsion_start(rot_in, previous_rotation), q_start)
    # a leg that accept takes to another solution (the assembly-mode retry from home) is linearised again
    legs = [s.accept(s.target(pos, rot), qj, jac, *aux) for s, qj, (_, jac, aux) in zip(solvers, q, lin)]
    lin = [x if leg[0] is qj else s._linearise(s.target(pos, rot), leg[0])
           for s, x, leg, qj in zip(solvers, lin, legs, q)]
    q_legs, pinvs = [leg[0] for leg in legs], [leg[2] for leg in legs]
    for s, qj in zip(solvers, q_legs):
        s.check_limits(qj)
    rates = DependentRates(solvers, rot, q_legs, pinvs, lin)
    w = rates.angular_velocity(v, w_in)
    dw, qd_legs = rates.angular_acceleration(v, w, a, dw_in)
    x = [float(c) for c in (*rot.ravel(), *v, *w, *a, *dw)]
    return ClosedState(x, q_legs, pinvs, rates, math.remainder(psi, 2.0 * math.pi), qd_legs)
