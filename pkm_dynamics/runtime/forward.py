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
"""

from dataclasses import dataclass

import numpy as np

from pkm_dynamics.core.checks import dependent_torsion, free_rows
from pkm_dynamics.core.errors import ArtifactError, IKError, SingularityError, StateError
from pkm_dynamics.runtime.data import default_data
from pkm_dynamics.runtime.dynamics_terms import dynamics_terms
from pkm_dynamics.runtime.friction import friction_efforts
from pkm_dynamics.runtime.inverse_dynamics import inverse_dynamics
from pkm_dynamics.runtime.state import input_ndim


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
    inverse_jacobian: np.ndarray       # J_s^qa (n_a, dof)
    leg_joint_positions: np.ndarray
    leg_joint_velocities: np.ndarray
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray
    friction_efforts: np.ndarray = None   # τ_friction(q̇_a) (dof,) the actuators lose, None without friction


def prepare(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data):
    """Kinematics, J_s^qa and M, c + g of one state, with the inverse dynamics' guards.

    position (3,) m and quaternion_xyzw (4,) of P in frame 0, linear_velocity (3,) m/s and
    angular_velocity (3,) rad/s (ω) in frame 0; ``data``: the Data whose warm start the IK uses
    and moves on (required here). Returns a :class:`PreparedState`.
    """
    refuse_dependent_torsion(model)
    r = inverse_dynamics(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data=data)
    m, c, g = dynamics_terms(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data=data)
    losses = None if model.friction is None else friction_efforts(model.friction, r.actuator_velocities)
    return PreparedState(mass_matrix=m, bias=c + g, inverse_jacobian=np.asarray(r.inverse_jacobian, float),
                         leg_joint_positions=r.leg_joint_positions, leg_joint_velocities=r.leg_joint_velocities,
                         actuator_positions=r.actuator_positions, actuator_velocities=r.actuator_velocities,
                         friction_efforts=losses)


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


def refuse_dependent_torsion(model):
    """Forward dynamics and simulation of a 3T2R platform are not implemented: an ArtifactError."""
    if dependent_torsion(model.platform_dof):
        raise ArtifactError(f"{model.name}: forward dynamics and simulation of 3T2R platforms (dependent rotation "
                            "about the tool axis) are not implemented; the inverse dynamics, M/c/g and the "
                            "regressor are")


def forward_dynamics(model, position, quaternion_xyzw, linear_velocity, angular_velocity, actuator_efforts,
                     external_wrench=None, data=None):
    """Platform accelerations s̈ = M⁻¹ (J_s^qaᵀ τ_a + w_ext − c − g) of one state or a batch.

    Arguments (SI, frame 0 = base): position (3,) or (N, 3) m of the origin of P;
    quaternion_xyzw (4,) or (N, 4) of the orientation of P; linear_velocity and angular_velocity
    (3,) or (N, 3) m/s, rad/s (ω, not Euler rates); actuator_efforts (n_a,) or (N, n_a) N·m / N in
    leg order (n_a > n with actuation redundancy: τ_s = J_s^qaᵀ τ_a is still unique); external_wrench (6,) or (N, 6)
    [F; M about the origin of P] in frame 0 acting on
    the platform (None: zero); ``data``: the Data whose warm start the IK uses (None: the calling
    thread's default Data). Returns a :class:`ForwardDynamicsResult`; a state the inverse dynamics
    refuses is refused with its exception (in a batch, naming the state).
    """
    refuse_dependent_torsion(model)
    data = default_data(model) if data is None else data
    batch = _is_batch(position)
    n = np.shape(position)[0] if batch else None
    tau = _vectors(actuator_efforts, model.n_actuators, "actuator_efforts", n)
    wrench = _vectors(np.zeros(6) if external_wrench is None else external_wrench, 6, "external_wrench", n,
                      allow_single=True)
    rows = free_rows(model.platform_dof)
    if not batch:
        prep = prepare(model, position, quaternion_xyzw, linear_velocity, angular_velocity, data)
        s_dd = solve_accelerations(prep, tau, wrench[rows])
        return _result(model, s_dd, prep.leg_joint_positions, prep.actuator_positions, prep.actuator_velocities)
    try:
        arrays = [np.asarray(x, dtype=float) for x in (position, quaternion_xyzw, linear_velocity, angular_velocity)]
    except (TypeError, ValueError):       # ragged or non-numeric lists
        arrays = []
    if len(arrays) != 4 or any(a.ndim != 2 or a.shape[0] != n for a in arrays):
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


def kinetic_energy(prepared, linear_velocity, angular_velocity, platform_dof):
    """T = ½ ṡᵀ M ṡ of a prepared state (J, kg·m²/s²)."""
    s = np.concatenate([np.asarray(linear_velocity, float), np.asarray(angular_velocity, float)])
    s = s[free_rows(platform_dof)]
    return 0.5 * float(s @ prepared.mass_matrix @ s)


__all__ = ["ForwardDynamicsResult", "PreparedState", "forward_dynamics", "prepare", "solve_accelerations",
           "expand", "free_rows", "kinetic_energy"]
