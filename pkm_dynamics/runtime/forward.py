"""Forward dynamics: platform accelerations from actuator efforts (runtime; no SymPy, no rclpy).

The explicit model in quasi-coordinates (Job 2018, Studienarbeit, Leibniz Universität Hannover,
eq. 3.49–3.52), τ_s = M(z) s̈ + c(z, ṡ) + g(z), solved for the accelerations:

    M s̈ = J_s^qaᵀ τ_a + w_ext − c − g,

with ṡ the free components of [v; ω] (frame 0), J_s^qa the inverse Jacobian (q̇_a = J ṡ, so the
actuators put τ_s = Jᵀ τ_a on the platform by virtual power) and w_ext = [F; M about the origin of
P] in frame 0, reduced to the free rows. The kinematics (leg IK with the caller's warm start, the
IK-branch, singularity and finiteness guards, J) come from ``Model.inverse_dynamics`` at zero
acceleration; M, c, g from ``Model.dynamics_terms``. So forward and inverse dynamics share one set
of guards, and a state the inverse dynamics refuses is refused here with the same exception.
"""

import inspect
from dataclasses import dataclass

import numpy as np

from pkm_dynamics.core.errors import IKError, SingularityError, StateError

AXES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass
class ForwardDynamicsResult:
    linear_acceleration: np.ndarray    # (3,) or (N, 3): d²r_P/dt² in frame 0, zeros on non-free axes
    angular_acceleration: np.ndarray   # (3,) or (N, 3): dω/dt in frame 0, zeros on non-free axes
    platform_acceleration: np.ndarray  # (dof,) or (N, dof): s̈, the free rows in the order x y z rx ry rz
    leg_joint_positions: np.ndarray    # (n_legs, n_leg_joints) or (N, ...): the IK used
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray


@dataclass
class PreparedState:
    """Everything of one platform state that does not depend on the efforts (see :func:`prepare`)."""

    mass_matrix: np.ndarray            # M (dof, dof)
    bias: np.ndarray                   # c + g (dof,)
    inverse_jacobian: np.ndarray       # J_s^qa (dof, dof)
    leg_joint_positions: np.ndarray
    leg_joint_velocities: np.ndarray
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray


def free_rows(platform_dof):
    """Indices into [x, y, z, rx, ry, rz] of the free coordinates, in that order."""
    return [AXES.index(c) for c in AXES if c in platform_dof]


def prepare(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data):
    """Kinematics and M, c + g of one state (guards of ``inverse_dynamics``; warm start ``data``)."""
    r = model.inverse_dynamics(position, quaternion_xyzw, linear_velocity, angular_velocity, data=data)
    m, c, g = _dynamics_terms(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data)
    return PreparedState(mass_matrix=m, bias=c + g, inverse_jacobian=np.asarray(r.inverse_jacobian, float),
                         leg_joint_positions=r.leg_joint_positions, leg_joint_velocities=r.leg_joint_velocities,
                         actuator_positions=r.actuator_positions, actuator_velocities=r.actuator_velocities)


def solve_accelerations(prepared, actuator_efforts, wrench_rows):
    """s̈ = M⁻¹ (Jᵀ τ_a + w_ext − c − g) by Cholesky (M is symmetric positive definite)."""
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
    """(3,), (3,) full linear and angular vectors from the free rows ``reduced`` (zeros elsewhere)."""
    full = np.zeros(reduced.shape[:-1] + (6,))
    full[..., free_rows(model.platform_dof)] = reduced
    return full[..., :3], full[..., 3:]


def forward_dynamics(model, position, quaternion_xyzw, linear_velocity, angular_velocity, actuator_efforts,
                     external_wrench=None, data=None):
    """Platform accelerations of one state ((3,), (4,) inputs) or a batch ((N, 3), (N, 4), ...)."""
    data = data if data is not None else model.data
    batch = np.ndim(position) == 2
    n = np.shape(position)[0] if batch else None
    tau = _vectors(actuator_efforts, model.dof, "actuator_efforts", n)
    wrench = _vectors(np.zeros(6) if external_wrench is None else external_wrench, 6, "external_wrench", n,
                      allow_single=True)
    rows = free_rows(model.platform_dof)
    if not batch:
        prep = prepare(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data)
        s_dd = solve_accelerations(prep, tau, wrench[rows])
        return _result(model, s_dd, prep.leg_joint_positions, prep.actuator_positions, prep.actuator_velocities)
    arrays = [np.asarray(x, dtype=float) for x in (position, quaternion_xyzw, linear_velocity, angular_velocity)]
    if any(a.ndim != 2 or a.shape[0] != n for a in arrays):
        raise StateError("inputs must all be single states ((3,), (4,)) or all batches of the same length N")
    wrenches = wrench if wrench.ndim == 2 else np.broadcast_to(wrench, (n, 6))
    out, legs, qa, qad = [], [], [], []
    for k in range(n):
        try:
            prep = prepare(model, *(a[k] for a in arrays), data)
            out.append(solve_accelerations(prep, tau[k], wrenches[k][rows]))
        except (StateError, IKError, SingularityError) as exc:
            raise type(exc)(f"state {k}: {exc}") from None
        legs.append(prep.leg_joint_positions)
        qa.append(prep.actuator_positions)
        qad.append(prep.actuator_velocities)
    return _result(model, np.array(out), np.array(legs), np.array(qa), np.array(qad))


def _result(model, s_dd, legs, qa, qad):
    lin, ang = expand(model, s_dd)
    return ForwardDynamicsResult(linear_acceleration=lin, angular_acceleration=ang, platform_acceleration=s_dd,
                                 leg_joint_positions=legs, actuator_positions=qa, actuator_velocities=qad)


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


def _dynamics_terms(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data):
    """M, c, g with the IK warm start of ``data`` (the inverse dynamics has just solved this state)."""
    if _takes_data(model.dynamics_terms):
        return model.dynamics_terms(position, quaternion_xyzw, linear_velocity, angular_velocity, data=data)
    # a Model whose dynamics_terms warm-starts from model.data only: lend it the caller's Data
    own = model.data
    model.data = data
    try:
        return model.dynamics_terms(position, quaternion_xyzw, linear_velocity, angular_velocity)
    finally:
        model.data = own


def _takes_data(fn, _cache={}):
    key = getattr(fn, "__func__", fn)
    if key not in _cache:
        try:
            _cache[key] = "data" in inspect.signature(fn).parameters
        except (TypeError, ValueError):
            _cache[key] = False
    return _cache[key]


def kinetic_energy(prepared, linear_velocity, angular_velocity, platform_dof):
    """T = ½ ṡᵀ M ṡ of a prepared state (J, kg·m²/s²)."""
    s = np.concatenate([np.asarray(linear_velocity, float), np.asarray(angular_velocity, float)])
    s = s[free_rows(platform_dof)]
    return 0.5 * float(s @ prepared.mass_matrix @ s)


__all__ = ["ForwardDynamicsResult", "PreparedState", "forward_dynamics", "prepare", "solve_accelerations",
           "expand", "free_rows", "kinetic_energy"]
