"""Inverse dynamics, M/c/g and the regressor of a 3T2R platform (robot-definition.md, "3T2R
platforms"; runtime, no SymPy).

The generated model of such a robot works on the whole twist [v; ω] (6 rows: τ_s6 and the
actuators' rows J_a6 of q̇_a = J_a6 [v; ω]). Per state the runtime closes the legs' loop for the
rotation ψ about the tool axis and forms the dependent ω, ω̇ (kinematics/tool_axis.py), evaluates
the generated code on the closed state and reduces it to the five free quasi-velocities
ṡ = [v; ω·x_P; ω·y_P] through [v; ω] = T ṡ (virtual power):

    τ_s = Tᵀ τ_s6,   J_s^qa = J_a6 T (5 × 5),   τ_a = J_s^qa⁻ᵀ τ_s,
    M = Tᵀ M6 T,   c = Tᵀ (c6 + M6 [0; z μ_v]),   g = Tᵀ g6,   Y = Tᵀ Y6,

μ_v the dependent angular acceleration at zero free acceleration.
"""

from dataclasses import dataclass
import math

import numpy as np

from pkm_dynamics.core.errors import PkmDynamicsError, StateError
from pkm_dynamics.core.rotations import matrix_to_quaternion
from pkm_dynamics.kinematics.tool_axis import closed_state
from pkm_dynamics.runtime import native

EXTRA_OUTPUTS = (("torsion", 1), ("orientation", 4), ("angular_velocity", 3), ("angular_acceleration", 3),
                 ("full_wrench", 6))


@dataclass
class DependentRotation:
    """The dependent rotation of a 3T2R state (results of the inverse dynamics)."""

    torsion: np.ndarray                # () or (N,) rad: ψ in R = R_in Rz(ψ), R_in the input orientation
    quaternion_xyzw: np.ndarray        # (4,) the platform's orientation R
    angular_velocity: np.ndarray       # (3,) ω = ω_in + (dependent rate) z, frame 0
    angular_acceleration: np.ndarray   # (3,) ω̇ = ω̇_in + (dependent) z, frame 0
    full_wrench: np.ndarray            # (6,) τ_s6 = [F; M about P] in frame 0 (τ_s = Tᵀ τ_s6)


@dataclass
class ClosedMotion:
    """What the forward dynamics of a 3T2R state needs beyond M, c + g and J_s^qa: the map back from
    the five free accelerations s̈ to [a; ω̇] = T s̈ + ``acceleration_bias`` (frame 0), the full
    terms M6, c6 + g6 (τ_s6 = M6 [a; ω̇] + c6 + g6) and the closed orientation and ω."""

    twist_map: np.ndarray              # T (6, 5)
    acceleration_bias: np.ndarray      # (6,) [0; z μ_v]: [a; ω̇] at s̈ = 0
    mass6: np.ndarray                  # M6 (6, 6)
    bias6: np.ndarray                  # c6 + g6 (6,)
    rotation: np.ndarray               # R (3, 3) = R_in Rz(ψ)
    quaternion_xyzw: np.ndarray        # (4,) of R
    angular_velocity: np.ndarray       # (3,) ω = ω_in + λ z
    torsion: float                     # ψ rad


def close_state(model, q_start, previous_rotation, pos, rot_in, motion):
    """The tool_axis.ClosedState of one checked state (pos, R_in 3 x 3, motion v, ω_in, a, ω̇_in)
    from the warm start ``q_start`` (legs) and ``previous_rotation`` (the last closed R)."""
    return closed_state(model._solvers, q_start, previous_rotation, pos, rot_in, motion)


def _call(model, fn, closed):
    try:
        with np.errstate(all="ignore"):
            out = np.array(fn(math.sin, math.cos, math.sqrt, closed.x, closed.q_legs, closed.pinvs, model._params),
                           dtype=float)
    except (OverflowError, ZeroDivisionError, ValueError):
        raise StateError(native.NON_FINITE) from None
    if not np.all(np.isfinite(out)):
        raise StateError(native.NON_FINITE)
    return out


def evaluate_one(model, q_start, previous_rotation, pos, rot_in, motion, solve_efforts):
    """(flat result (layout ``model.out_layout``), the legs' joints, the closed R) of one checked state;
    ``solve_efforts``: inverse_dynamics.solve_efforts (τ_a with the κ₁ guard)."""
    closed = close_state(model, q_start, previous_rotation, pos, rot_in, motion)
    n_legs, t = len(model._solvers), closed.rates.twist_map
    pw = _call(model, model._module.platform_wrench, closed)
    jinv6 = _call(model, model._module.inverse_jacobian, closed).reshape(n_legs, 6)
    tau_s, jinv = t.T @ pw[:6], jinv6 @ t
    with np.errstate(all="ignore"):
        efforts = solve_efforts(jinv, tau_s, model.max_condition, True)
    q_flat = np.array([v for q in closed.q_legs for v in q[:model._n_t]])
    rot = np.array(closed.x[:9]).reshape(3, 3)
    extra = [closed.torsion, *matrix_to_quaternion(rot), *closed.x[12:15], *closed.x[18:21], *pw[:6]]
    flat = np.concatenate([efforts, q_flat[model._active_index], jinv6 @ np.array(closed.x[9:15]), tau_s, pw[6:],
                           jinv.ravel(), q_flat, extra])
    if not np.isfinite(flat).all():
        raise StateError(native.NON_FINITE)
    return flat, [list(q) for q in closed.q_legs], rot


def evaluate_batch(model, q_start, previous_rotation, pos, rot, motion, solve_efforts):
    """(rows (N, out_size), the last state's legs, its R): each state warm-started from the one before."""
    rows, q, prev = [], q_start, previous_rotation
    for k in range(pos.shape[0]):
        try:
            flat, q, prev = evaluate_one(model, q, prev, pos[k], rot[k], [m[k] for m in motion], solve_efforts)
        except PkmDynamicsError as exc:           # the same type, naming the state
            raise type(exc)(f"state {k}: {exc}") from None
        rows.append(flat)
    return np.array(rows).reshape(len(rows), model.out_size), q, prev


def dynamics_terms(model, q_start, previous_rotation, pos, rot_in, motion):
    """((M, c, g) of the five free coordinates, the legs, the closed R) at one checked state (a = ω̇ = 0)."""
    closed = close_state(model, q_start, previous_rotation, pos, rot_in, motion)
    mass, c, g, _ = _reduced_terms(model, closed)
    return (mass, c, g), closed


def _reduced_terms(model, closed):
    """(M, c, g, the full terms (M6, c6 + g6, [0; z μ_v])) of a closed state (a = ω̇ = 0)."""
    out = _call(model, model._module.dynamics_terms, closed)
    rates, t = closed.rates, closed.rates.twist_map
    m6, c6, g6 = out[:36].reshape(6, 6), out[36:42], out[42:48]
    v, w = np.array(closed.x[9:12]), np.array(closed.x[12:15])
    # [0; z μ_v]: ω̇ at zero free accelerations (a = 0, ω̇·x_P = ω̇·y_P = 0, i.e. ω̇_in = −λ ż)
    dw_v, _ = rates.angular_acceleration(v, w, np.zeros(3), -float(w @ rates.z) * np.cross(w, rates.z))
    bias = np.concatenate([np.zeros(3), dw_v])
    return t.T @ m6 @ t, t.T @ (c6 + m6 @ bias), t.T @ g6, (m6, c6 + g6, bias)


def forward_terms(model, q_start, previous_rotation, pos, rot_in, motion, solve_efforts):
    """(M, c + g, J_s^qa (5, 5), the closed state, its :class:`ClosedMotion`) at one checked state
    (motion: v, ω_in and zero accelerations) from one loop closure; ``solve_efforts``:
    inverse_dynamics.solve_efforts, whose κ₁ guard on J_s^qa the inverse dynamics applies."""
    closed = close_state(model, q_start, previous_rotation, pos, rot_in, motion)
    mass, c, g, (m6, bias6, acc_bias) = _reduced_terms(model, closed)
    t = closed.rates.twist_map
    jinv = _call(model, model._module.inverse_jacobian, closed).reshape(len(model._solvers), 6) @ t
    with np.errstate(all="ignore"):
        solve_efforts(jinv, np.zeros(t.shape[1]), model.max_condition, True)
    rot = np.array(closed.x[:9]).reshape(3, 3)
    motion_out = ClosedMotion(twist_map=t, acceleration_bias=acc_bias, mass6=m6, bias6=bias6, rotation=rot,
                              quaternion_xyzw=np.array(matrix_to_quaternion(rot)),
                              angular_velocity=np.array(closed.x[12:15]), torsion=closed.torsion)
    return mass, c + g, jinv, closed, motion_out


def regressor(model, fn, n_params, q_start, previous_rotation, pos, rot_in, motion):
    """(Y (5, n_params) = Tᵀ Y6, the closed state) of the generated regressor ``fn`` at one checked state."""
    closed = close_state(model, q_start, previous_rotation, pos, rot_in, motion)
    y6 = _call(model, fn, closed).reshape(6, n_params)
    return closed.rates.twist_map.T @ y6, closed


def layout_extra(start):
    """name -> slice of the 3T2R outputs appended after the common layout (from ``start``)."""
    out, k = {}, start
    for name, size in EXTRA_OUTPUTS:
        out[name] = slice(k, k + size)
        k += size
    return out
