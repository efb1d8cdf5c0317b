"""Forward dynamics: platform accelerations from actuator efforts (runtime; no SymPy, no rclpy).

The explicit model in quasi-coordinates (Job 2018, Studienarbeit, Leibniz Universität Hannover,
eq. 3.49–3.52), τ_s = M(z) s̈ + c(z, ṡ) + g(z), solved for the accelerations:

    M s̈ = J_s^qaᵀ (τ_a − τ_friction(q̇_a)) + w_ext − c − g,

with ṡ the free components of [v; ω] (frame 0), J_s^qa the inverse Jacobian (q̇_a = J ṡ, so the
actuators put τ_s = Jᵀ τ_a on the platform by virtual power) and w_ext = [F; M about the origin of
P] in frame 0, reduced to the free rows, and τ_friction the actuator friction of the model (none
without friction keys; friction.py). The kinematics (leg IK with the caller's warm start, the
IK-branch, singularity and finiteness guards, J) come from the inverse dynamics at zero
acceleration; M, c, g from the dynamics terms (both with the caller's Data). So forward and inverse
dynamics share one set of guards, and a state the inverse dynamics refuses is refused here with the same exception.

3T2R platforms (robot-definition.md, "3T2R platforms"): the same equation in the five free
coordinates s = [x, y, z, ω·x_P, ω·y_P], from one loop closure per state (runtime/dependent_torsion.py:
M = Tᵀ M6 T, J_s^qa = J_a6 T, w_ext reduced to Tᵀ w_ext). The inputs are those of the inverse
dynamics (R_in and ω_in = z × ż, no component along the tool axis z); the accelerations come back
in the same form (a and ω̇_in = z × z̈, so that the inverse dynamics of them gives τ_a back), and
``dependent_rotation`` carries the closed orientation, the full ω and ω̇ = T s̈ + [0; z μ_v].
"""

from dataclasses import dataclass

import numpy as np

from pkm_dynamics.core.checks import free_rows
from pkm_dynamics.core.errors import IKError, SingularityError, StateError
from pkm_dynamics.core.rotations import quaternion_to_matrix
from pkm_dynamics.kinematics.tool_axis import tool_axis_inputs
from pkm_dynamics.runtime import dependent_torsion as dependent
from pkm_dynamics.runtime.data import default_data
from pkm_dynamics.runtime.dynamics_terms import dynamics_terms
from pkm_dynamics.runtime.friction import friction_efforts
from pkm_dynamics.runtime.inverse_dynamics import inverse_dynamics, solve_efforts
from pkm_dynamics.runtime.state import array, check_dof, input_ndim, rotations


@dataclass
class ForwardDynamicsResult:
    linear_acceleration: np.ndarray    # (3,) or (N, 3): d²r_P/dt² in frame 0, zeros on non-free axes
    angular_acceleration: np.ndarray   # (3,) or (N, 3): dω/dt in frame 0, zeros on non-free axes
    platform_acceleration: np.ndarray  # (dof,) or (N, dof): s̈, the free rows in the order x y z rx ry rz
    leg_joint_positions: np.ndarray    # (n_legs, n_leg_joints) or (N, ...): the IK used
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray
    dependent_rotation: object = None  # 3T2R: a dependent_torsion.DependentRotation (full ω, ω̇, ψ, R, τ_s6)


@dataclass
class PreparedState:
    """Everything of one platform state that does not depend on the efforts (see :func:`prepare`)."""

    mass_matrix: np.ndarray            # M (dof, dof)
    bias: np.ndarray                   # c + g (dof,)
    inverse_jacobian: np.ndarray       # J_s^qa (n_a, dof)
    leg_joint_positions: np.ndarray
    leg_joint_velocities: np.ndarray
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray
    friction_efforts: np.ndarray = None   # τ_friction(q̇_a) (dof,) the actuators lose, None without friction
    dependent: object = None              # 3T2R: the dependent_torsion.ClosedMotion of the state


def prepare(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data):
    """Kinematics, J_s^qa and M, c + g of one state, with the inverse dynamics' guards.

    position (3,) m and quaternion_xyzw (4,) of P in frame 0, linear_velocity (3,) m/s and
    angular_velocity (3,) rad/s (ω) in frame 0; ``data``: the Data whose warm start the IK uses
    and moves on (required here). Returns a :class:`PreparedState`.
    """
    if model._dependent:
        return _prepare_dependent(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data)
    r = inverse_dynamics(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data=data)
    m, c, g = dynamics_terms(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data=data)
    losses = None if model.friction is None else friction_efforts(model.friction, r.actuator_velocities)
    return PreparedState(mass_matrix=m, bias=c + g, inverse_jacobian=np.asarray(r.inverse_jacobian, float),
                         leg_joint_positions=r.leg_joint_positions, leg_joint_velocities=r.leg_joint_velocities,
                         actuator_positions=r.actuator_positions, actuator_velocities=r.actuator_velocities,
                         friction_efforts=losses)


def _prepare_dependent(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data):
    """:func:`prepare` of a 3T2R state: the inverse dynamics' checks, one loop closure for J_s^qa and M, c + g."""
    pos, quat = array(position, 3, "position"), array(quaternion_xyzw, 4, "quaternion_xyzw")
    motion = [array(linear_velocity, 3, "linear_velocity"), array(angular_velocity, 3, "angular_velocity"),
              np.zeros(3), np.zeros(3)]
    if pos.ndim != 1 or quat.ndim != 1 or any(m.ndim != 1 for m in motion):
        raise StateError("forward dynamics: one state is position (3,), quaternion (4,), velocities (3,)")
    rot = rotations(quat)
    check_dof(model, pos, rot, motion)
    mass, bias, jinv, closed, closed_motion = dependent.forward_terms(model, data.q, data.closed_rotation, pos, rot,
                                                                      motion, solve_efforts)
    data.q, data.closed_rotation = closed.q_legs, closed_motion.rotation
    n_t = model._n_t
    q_flat = np.array([v for q in closed.q_legs for v in q[:n_t]])
    qd_legs = np.array([list(qd[:n_t]) for qd in closed.qd_legs])
    s_dot = free_velocity(closed_motion, motion[0], closed_motion.angular_velocity, model.platform_dof)
    qd_a = jinv @ s_dot
    losses = None if model.friction is None else friction_efforts(model.friction, qd_a)
    return PreparedState(mass_matrix=mass, bias=bias, inverse_jacobian=jinv,
                         leg_joint_positions=q_flat.reshape(len(closed.q_legs), n_t), leg_joint_velocities=qd_legs,
                         actuator_positions=q_flat[model._active_index], actuator_velocities=qd_a,
                         friction_efforts=losses, dependent=closed_motion)


def free_velocity(closed_motion, linear_velocity, angular_velocity, platform_dof):
    """ṡ (dof,): the free rows of [v; ω] (frame 0), or for 3T2R (``closed_motion`` a
    dependent_torsion.ClosedMotion, else None) [v; ω·x_P; ω·y_P] of the closed platform frame."""
    v, w = np.asarray(linear_velocity, float), np.asarray(angular_velocity, float)
    if closed_motion is None:
        return np.concatenate([v, w])[free_rows(platform_dof)]
    rot = closed_motion.rotation
    return np.concatenate([v, [w @ rot[:, 0], w @ rot[:, 1]]])


def wrench_rows(model, prepared, wrench):
    """The generalised forces of an external ``wrench`` on the free coordinates: its free rows for a
    wrench [F; M about P] (6,) in frame 0, Tᵀ w for a 3T2R platform; a vector of ``model.dof``
    numbers (not 6) is taken as those rows already."""
    w = np.asarray(wrench, float)
    if w.shape != (6,):
        return w
    if prepared.dependent is not None:
        return prepared.dependent.twist_map.T @ w
    return w[free_rows(model.platform_dof)]


def accelerations(model, prepared, s_dd):
    """(dv/dt (3,), dω/dt (3,)) in frame 0 of the free accelerations ``s_dd`` at ``prepared``: zeros
    on the non-free axes, and for 3T2R the full ω̇ = T s̈ + [0; z μ_v] (with its dependent part)."""
    if prepared.dependent is None:
        return expand(model, s_dd)
    acc = prepared.dependent.twist_map @ s_dd + prepared.dependent.acceleration_bias
    return acc[:3], acc[3:]


def solve_accelerations(prepared, actuator_efforts, wrench_rows):
    """s̈ = M⁻¹ (Jᵀ (τ_a − τ_friction) + w_ext − c − g) by Cholesky (M is symmetric positive definite).

    ``prepared``: a :class:`PreparedState`; ``actuator_efforts`` τ_a (n_a,) N·m / N in leg order;
    ``wrench_rows`` w_ext (dof,), the free rows of [F; M about P] in frame 0. Returns s̈ (dof,),
    the free rows of [dv/dt; dω/dt] in frame 0.
    """
    if prepared.friction_efforts is not None:
        actuator_efforts = actuator_efforts - prepared.friction_efforts
    rhs = prepared.inverse_jacobian.T @ actuator_efforts + wrench_rows - prepared.bias
    m = prepared.mass_matrix
    try:
        if not np.all(np.isfinite(m)):
            raise np.linalg.LinAlgError
        chol = np.linalg.cholesky(0.5 * (m + m.T))
    except np.linalg.LinAlgError:
        raise SingularityError("mass matrix M is not finite and positive definite: no forward dynamics "
                               "at this state") from None
    s_dd = np.linalg.solve(chol.T, np.linalg.solve(chol, rhs))
    if not np.all(np.isfinite(s_dd)):
        raise SingularityError("forward dynamics gave a non-finite acceleration (ill-conditioned mass matrix)")
    return s_dd


def expand(model, reduced):
    """(..., 3), (..., 3) full linear and angular vectors (frame 0) from the free rows ``reduced``
    (..., dof) in the order x y z rx ry rz (zeros on the axes that are not free)."""
    full = np.zeros(reduced.shape[:-1] + (6,))
    full[..., free_rows(model.platform_dof)] = reduced
    return full[..., :3], full[..., 3:]


def forward_dynamics(model, position, quaternion_xyzw, linear_velocity, angular_velocity, actuator_efforts,
                     external_wrench=None, data=None):
    """Platform accelerations s̈ = M⁻¹ (J_s^qaᵀ τ_a + w_ext − c − g) of one state or a batch.

    Arguments (SI, frame 0 = base): position (3,) or (N, 3) m of the origin of P;
    quaternion_xyzw (4,) or (N, 4) of the orientation of P; linear_velocity and angular_velocity
    (3,) or (N, 3) m/s, rad/s (ω, not Euler rates); actuator_efforts (n_a,) or (N, n_a) N·m / N in
    leg order (n_a > n with actuation redundancy: τ_s = J_s^qaᵀ τ_a is still unique); external_wrench
    (6,) or (N, 6) [F; M about the origin of P] in frame 0 acting on the platform (None: zero);
    ``data``: the Data whose warm start the IK uses (None: the calling thread's default Data).
    3T2R: the inputs and the returned accelerations in the inverse dynamics' tool-axis form (module
    text). Returns a :class:`ForwardDynamicsResult`; a state the inverse dynamics refuses is refused
    with its exception (in a batch, naming the state).
    """
    data = default_data(model) if data is None else data
    batch = _is_batch(position)
    n = np.shape(position)[0] if batch else None
    tau = _vectors(actuator_efforts, model.n_actuators, "actuator_efforts", n)
    wrench = _vectors(np.zeros(6) if external_wrench is None else external_wrench, 6, "external_wrench", n,
                      allow_single=True)
    if not batch:
        prep = prepare(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data)
        return _result(model, [_solve_one(model, prep, tau, wrench)])
    try:
        arrays = [np.asarray(x, dtype=float) for x in (position, quaternion_xyzw, linear_velocity, angular_velocity)]
    except (TypeError, ValueError):       # ragged or non-numeric lists
        arrays = []
    if len(arrays) != 4 or any(a.ndim != 2 or a.shape[0] != n for a in arrays):
        raise StateError("inputs must all be single states ((3,), (4,)) or all batches of the same length N")
    wrenches = wrench if wrench.ndim == 2 else np.broadcast_to(wrench, (n, 6))
    rows = []
    for k in range(n):
        try:
            prep = prepare(model, *(a[k] for a in arrays), data)
            rows.append(_solve_one(model, prep, tau[k], wrenches[k]))
        except (StateError, IKError, SingularityError) as exc:
            raise type(exc)(f"state {k}: {exc}") from None
    return _result(model, rows, batch=True)


def _solve_one(model, prep, tau, wrench):
    """(s̈, dv/dt, dω/dt as the inputs give ω, prep, the full ω̇ (3T2R) or None) of one prepared state."""
    s_dd = solve_accelerations(prep, tau, wrench_rows(model, prep, wrench))
    lin, ang = accelerations(model, prep, s_dd)
    if prep.dependent is None:
        return s_dd, lin, ang, prep, None
    _, ang_in = tool_axis_inputs(prep.dependent.rotation, prep.dependent.angular_velocity, ang)
    return s_dd, lin, ang_in, prep, ang


def _result(model, rows, batch=False):
    def stack(values):
        return np.array(values) if batch else values[0]

    s_dd, lin, ang, preps, full = zip(*rows)
    dep = None
    if preps[0].dependent is not None:
        closed = [p.dependent for p in preps]
        wrench = [c.mass6 @ np.concatenate([a, w]) + c.bias6 for c, a, w in zip(closed, lin, full)]
        dep = dependent.DependentRotation(torsion=stack([c.torsion for c in closed]),
                                          quaternion_xyzw=stack([c.quaternion_xyzw for c in closed]),
                                          angular_velocity=stack([c.angular_velocity for c in closed]),
                                          angular_acceleration=stack(list(full)), full_wrench=stack(wrench))
    return ForwardDynamicsResult(linear_acceleration=stack(lin), angular_acceleration=stack(ang),
                                 platform_acceleration=stack(s_dd),
                                 leg_joint_positions=stack([p.leg_joint_positions for p in preps]),
                                 actuator_positions=stack([p.actuator_positions for p in preps]),
                                 actuator_velocities=stack([p.actuator_velocities for p in preps]),
                                 dependent_rotation=dep)


def _is_batch(position):
    """True for (N, 3) positions; a ragged list is a StateError (np.ndim raises a bare ValueError)."""
    ndim = input_ndim(position)
    if ndim < 0:
        raise StateError("position: expected 3 numbers per state, got a ragged or non-numeric list")
    return ndim == 2


def _vectors(x, width, name, n, allow_single=False):
    """(width,) for one state, (N, width) for a batch (or (width,) shared when ``allow_single``)."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise StateError(f"{name}: expected {width} numbers per state") from None
    shapes = [(width,)] if n is None else [(n, width)] + ([(width,)] if allow_single else [])
    if a.shape not in shapes:
        raise StateError(f"{name}: expected shape {' or '.join(str(s) for s in shapes)}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise StateError(f"{name}: contains NaN or inf")
    return a


def tool_axis_velocity(model, q, w):
    """ω as the model takes it: ω itself, or for 3T2R ω − (ω·z) z (z the tool axis of q; its
    dependent part along z is the model's to give)."""
    if not model._dependent:
        return w
    z = quaternion_to_matrix(q)[:, 2]
    return w - float(w @ z) * z


def on_closure(q, prep):
    """(q, ω) of a prepared state on the legs' loop closure: ``q`` and ω as they are, or for 3T2R
    the closed orientation (the sign of ``q``) and the full ω."""
    closed = prep.dependent
    q_closed = closed.quaternion_xyzw if float(closed.quaternion_xyzw @ q) >= 0 else -closed.quaternion_xyzw
    return q_closed, closed.angular_velocity


def kinetic_energy(prepared, linear_velocity, angular_velocity, platform_dof):
    """T = ½ ṡᵀ M ṡ of a prepared state (J, kg·m²/s²)."""
    s = free_velocity(prepared.dependent, linear_velocity, angular_velocity, platform_dof)
    return 0.5 * float(s @ prepared.mass_matrix @ s)


__all__ = ["ForwardDynamicsResult", "PreparedState", "forward_dynamics", "prepare", "solve_accelerations",
           "expand", "accelerations", "wrench_rows", "free_velocity", "free_rows", "kinetic_energy",
           "tool_axis_velocity", "on_closure"]
