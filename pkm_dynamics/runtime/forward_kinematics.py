"""Forward kinematics of the PKM: the platform pose, twist and acceleration of given actuator
positions, velocities and accelerations (what an encoder log gives).

The inverse kinematics q_a(x) and its Jacobian J_s^qa (q̇_a = J_s^qa ṡ, ṡ = free rows of
[v; ω] in frame 0) come from one inverse-dynamics call of the model, so the forward kinematics
shares the leg IK, its assembly-mode check, the joint limits and the singularity guard. Newton on
the loop closure, in the twist coordinates:

    Δs = −J_s^qa(x)⁻¹ (q_a(x) − q_a,measured),   r_P ← r_P + Δs_lin,   R_P ← exp(skew(Δs_ang)) R_P

(the rotation update on the left: Δs_ang is an angle vector in frame 0, as ω is). A rotation
about an axis that is not free is never produced, so every iterate keeps the DOF rules.
Velocities and accelerations follow from q̇_a = J ṡ and q̈_a = J s̈ + J̇ ṡ:

    ṡ = J⁻¹ q̇_a,   s̈ = J⁻¹ (q̈_a − J̇ ṡ),   J̇ ṡ = q̈_a(x, ṡ, s̈ = 0) (the model's actuator
    accelerations at zero platform acceleration).

A PKM's forward kinematics has several solutions (assembly modes of the platform), separated by
the parallel singularities det J_s^qa = 0. The mode is the one of the definition's home: a
solution whose det J_s^qa has the other sign than at home is refused, never returned.
3T2R platforms give their twist and acceleration in the tool-axis input form (ω_in, ω̇_in) of
their inverse dynamics: runtime/tool_axis_motion.py.
"""

from dataclasses import dataclass
import weakref

import numpy as np

from pkm_dynamics.core.checks import dependent_torsion
from pkm_dynamics.core.errors import ForwardKinematicsError, IKError, PkmDynamicsError, StateError
from pkm_dynamics.core.rotations import matrix_to_quaternion, quaternion_to_matrix, rotation_vector_to_matrix
from pkm_dynamics.runtime.tool_axis_motion import tool_axis_motion

FK_TOLERANCE = 1e-12      # |q_a(x) − q_a| (m or rad) at which Newton stops
# a residual that stops shrinking ends Newton too (the leg IK's own precision, 1e-12 m, is the floor)
# if it is below this
FK_STALL_TOLERANCE = 1e-9
FK_MAX_ITERATIONS = 50
FK_MAX_STEP = 0.1         # m or rad per Newton step (a longer step is scaled down)
AXES = ("x", "y", "z", "rx", "ry", "rz")


@dataclass(frozen=True)
class PlatformMotion:
    """The platform state of one sample, in the conventions of ``Model.inverse_dynamics``."""

    position: np.ndarray              # (3,) m, origin of P in frame 0
    quaternion: np.ndarray            # (4,) x, y, z, w
    linear_velocity: np.ndarray       # (3,) m/s, frame 0
    angular_velocity: np.ndarray      # (3,) rad/s, ω in frame 0
    linear_acceleration: np.ndarray   # (3,) m/s²
    angular_acceleration: np.ndarray  # (3,) rad/s², dω/dt
    iterations: int                   # Newton iterations of the pose


def _free_rows(model):
    return [AXES.index(c) for c in model.definition.platform_dof]


def _expand(model, s):
    """Free coordinates (dof,) -> the twist-like 6-vector [lin; ang] with zeros elsewhere."""
    full = np.zeros(6)
    full[_free_rows(model)] = s
    return full[:3], full[3:]


def _evaluate(model, position, rotation, data, twist=None):
    zero = np.zeros(3)
    v, w = (zero, zero) if twist is None else _expand(model, twist)
    return model.inverse_dynamics(position, matrix_to_quaternion(rotation), v, w, zero, zero, data=data)


_MODE_SIGNS = weakref.WeakKeyDictionary()   # Model -> sign at home (a Model is immutable, so is its home)


def home_mode_sign(model, data=None):
    """sign(det J_s^qa) at the definition's home: the platform's assembly mode (once per model)."""
    sign = _MODE_SIGNS.get(model)
    if sign is None:
        values = model.values
        r = _evaluate(model, np.asarray(values.home_position, float), np.asarray(values.home_rotation, float),
                      model.create_data())
        sign = _MODE_SIGNS[model] = float(np.sign(np.linalg.det(r.inverse_jacobian)))
    return sign


def refuse_redundant(model):
    """Forward kinematics needs a square J_s^qa: with actuation redundancy (n_a > n) the actuator
    positions over-determine the pose, and det J_s^qa, which names the assembly mode, is not
    defined. Such a robot is refused with a ForwardKinematicsError (the exported C leaves the
    function out for the same reason)."""
    if model.redundant:
        raise ForwardKinematicsError(f"{model.name}: forward kinematics of a robot with actuation redundancy "
                                     f"({model.n_actuators} actuators for {len(_free_rows(model))} DOF) is not "
                                     "defined (the actuator positions over-determine the pose)")


def _tilt_step(model, result, step, lin, ang):
    """The Newton step's rotation vector in frame 0. J_s^qa's angular columns are, for most robots,
    the free frame-0 axes (``ang`` as :func:`_expand` gives it); for a 3T2R platform they are the
    tilts ω·x_P, ω·y_P about the closed orientation's x and y axes (runtime/dependent_torsion.py),
    and the rotation about the tool axis is the legs' (the next closure finds it)."""
    if not dependent_torsion(model.platform_dof):
        return lin, ang
    rotation = np.asarray(quaternion_to_matrix(np.asarray(result.dependent_rotation.quaternion_xyzw, dtype=float)))
    return lin, rotation[:, :2] @ step[3:5]


def forward_kinematics(model, actuator_positions, data=None, initial_pose=None, mode_sign=None):
    """Platform pose of the actuator positions q_a (n,) (m for prismatic, rad for revolute).

    ``initial_pose``: (position (3,), quaternion (4,)) to start Newton from (the previous sample
    along a stream; default the definition's home). ``data``: the Data of the IK warm start.
    ``mode_sign``: :func:`home_mode_sign` of the model (computed when None; pass it along a stream).
    Returns (position (3,), quaternion (4,), iterations). Raises ForwardKinematicsError (no
    convergence, another assembly mode of the platform), SingularityError (J_s^qa or a leg
    Jacobian singular on the way), StateError (q_a not (n,) finite numbers).
    """
    refuse_redundant(model)
    target = np.asarray(actuator_positions, dtype=float)
    if target.shape != (len(model.actuator_names),) or not np.all(np.isfinite(target)):
        raise StateError(f"actuator positions must be {len(model.actuator_names)} finite numbers")
    if initial_pose is None:
        position = np.array(model.values.home_position, dtype=float)
        rotation = np.array(model.values.home_rotation, dtype=float)
    else:
        position = np.array(initial_pose[0], dtype=float)
        rotation = quaternion_to_matrix(np.asarray(initial_pose[1], dtype=float) / np.linalg.norm(initial_pose[1]))
    sign = home_mode_sign(model, data) if mode_sign is None else mode_sign
    previous = np.inf
    for iteration in range(1, FK_MAX_ITERATIONS + 1):
        try:
            r = _evaluate(model, position, rotation, data)
        except IKError as exc:
            raise ForwardKinematicsError(f"Newton left the workspace at iteration {iteration} ({exc})") from None
        residual = np.asarray(r.actuator_positions) - target
        jac = np.asarray(r.inverse_jacobian)
        step = -np.linalg.solve(jac, residual)
        error = np.max(np.abs(residual))
        if error <= FK_TOLERANCE or (error <= FK_STALL_TOLERANCE and error > 0.5 * previous):
            if np.sign(np.linalg.det(jac)) != sign:
                raise ForwardKinematicsError("the actuator positions are reached in another assembly mode of "
                                             "the platform (det J_s^qa has the other sign than at home)")
            return position, matrix_to_quaternion(rotation), iteration
        previous = error
        longest = np.max(np.abs(step))
        if longest > FK_MAX_STEP:
            step *= FK_MAX_STEP / longest
        lin, ang = _tilt_step(model, r, step, *_expand(model, step))
        position = position + lin
        rotation = rotation_vector_to_matrix(ang) @ rotation
    raise ForwardKinematicsError(f"Newton did not converge in {FK_MAX_ITERATIONS} iterations "
                                 f"(actuator residual {np.max(np.abs(residual)):.3g})")


def platform_motion(model, actuator_positions, actuator_velocities, actuator_accelerations, data=None,
                    initial_pose=None, mode_sign=None):
    """Pose, twist and acceleration of the platform from q_a, q̇_a, q̈_a (each (n,)): a :class:`PlatformMotion`
    (3T2R: ω and ω̇ in the tool-axis input form ω_in, ω̇_in, runtime/tool_axis_motion.py)."""
    position, quaternion, iterations = forward_kinematics(model, actuator_positions, data, initial_pose, mode_sign)
    rotation = quaternion_to_matrix(quaternion)
    qd, qdd = (np.asarray(x, dtype=float) for x in (actuator_velocities, actuator_accelerations))
    if not (np.all(np.isfinite(qd)) and np.all(np.isfinite(qdd))):
        raise StateError("actuator velocities and accelerations must be finite")
    if dependent_torsion(model.platform_dof):
        motion = tool_axis_motion(model, position[None], quaternion[None], qd[None], qdd[None], data)
        return PlatformMotion(position, quaternion, *(m[0] for m in motion), iterations)
    r = _evaluate(model, position, rotation, data)
    jac = np.asarray(r.inverse_jacobian)
    twist = np.linalg.solve(jac, qd)
    bias = np.asarray(_evaluate(model, position, rotation, data, twist).actuator_accelerations)   # J̇ ṡ
    accel = np.linalg.solve(jac, qdd - bias)
    v, w = _expand(model, twist)
    a, dw = _expand(model, accel)
    return PlatformMotion(position, quaternion, v, w, a, dw, iterations)


def platform_trajectory(model, actuator_positions, actuator_velocities, actuator_accelerations, data=None):
    """:func:`platform_motion` of every sample of (N, n) arrays, all samples at once (Newton on the
    whole batch from home: one batch inverse-dynamics call per iteration, each state's leg IK
    warm-started from the previous state); returns the six (N, ·) arrays of
    ``Model.inverse_dynamics``'s batch input. The same checks and errors as :func:`forward_kinematics`
    (the error names the first sample that fails)."""
    refuse_redundant(model)
    q, qd, qdd = (np.asarray(x, dtype=float) for x in (actuator_positions, actuator_velocities, actuator_accelerations))
    if q.ndim != 2 or q.shape != qd.shape or q.shape != qdd.shape or q.shape[1] != len(model.actuator_names):
        raise StateError("actuator positions, velocities and accelerations must be (N, n) arrays of one shape")
    if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd)) and np.all(np.isfinite(qdd))):
        raise StateError("actuator positions, velocities and accelerations must be finite")
    data = model.create_data() if data is None else data
    if dependent_torsion(model.platform_dof):
        position, quaternion = _tool_axis_poses(model, q, data)
        return (position, quaternion, *tool_axis_motion(model, position, quaternion, qd, qdd, data))
    position, quaternion, r = _batch_pose(model, q, data)
    zero = np.zeros((len(q), 3))
    jac = np.asarray(r.inverse_jacobian)
    twist = np.linalg.solve(jac, qd[..., None])[..., 0]
    v, w = _expand_batch(model, twist)
    bias = np.asarray(model.inverse_dynamics(position, quaternion, v, w, zero, zero, data=data).actuator_accelerations)
    a, dw = _expand_batch(model, np.linalg.solve(jac, (qdd - bias)[..., None])[..., 0])
    return position, quaternion, v, w, a, dw


def _tool_axis_poses(model, target, data):
    """3T2R: (positions (N, 3), quaternions (N, 4)) of q_a = ``target`` (N, n), sample by sample, each
    Newton from the pose before (the tilt steps turn with the closed orientation, _tilt_step)."""
    sign, pose, out = home_mode_sign(model, data), None, []
    for k, qa in enumerate(target):
        try:
            pose = forward_kinematics(model, qa, data, pose, sign)[:2]
        except PkmDynamicsError as exc:           # the same type, naming the sample
            raise type(exc)(f"sample {k}: {exc}") from None
        out.append(pose)
    return np.array([p for p, _ in out]), np.array([q for _, q in out])


def _expand_batch(model, s):
    full = np.zeros((len(s), 6))
    full[:, _free_rows(model)] = s
    return full[:, :3], full[:, 3:]


def _batch_pose(model, target, data):
    """(positions (N, 3), quaternions (N, 4), the batch result at them) with q_a = ``target`` (N, n)."""
    n_states = len(target)
    position = np.tile(np.asarray(model.values.home_position, dtype=float), (n_states, 1))
    quaternion = np.tile(matrix_to_quaternion(np.asarray(model.values.home_rotation, dtype=float)), (n_states, 1))
    zero = np.zeros((n_states, 3))
    sign = home_mode_sign(model, data)
    for iteration in range(1, FK_MAX_ITERATIONS + 1):
        try:
            r = model.inverse_dynamics(position, quaternion, zero, zero, zero, zero, data=data)
        except IKError as exc:
            raise ForwardKinematicsError(f"Newton left the workspace at iteration {iteration} ({exc})") from None
        residual = np.asarray(r.actuator_positions) - target
        error = np.max(np.abs(residual), axis=1)
        if np.all(error <= FK_STALL_TOLERANCE):
            wrong = np.nonzero(np.sign(np.linalg.det(np.asarray(r.inverse_jacobian))) != sign)[0]
            if len(wrong):
                raise ForwardKinematicsError(f"sample {wrong[0]}: the actuator positions are reached in another "
                                             "assembly mode of the platform (det J_s^qa has the other sign than "
                                             "at home)")
            if np.all(error <= FK_TOLERANCE) or iteration > 3:
                return position, quaternion, r
        step = -np.linalg.solve(np.asarray(r.inverse_jacobian), residual[..., None])[..., 0]
        longest = np.max(np.abs(step), axis=1, keepdims=True)
        step *= np.minimum(1.0, FK_MAX_STEP / np.maximum(longest, 1e-300))
        lin, ang = _expand_batch(model, step)
        position = position + lin
        quaternion = _rotate_quaternions(ang, quaternion)
    worst = int(np.argmax(error))
    raise ForwardKinematicsError(f"Newton did not converge in {FK_MAX_ITERATIONS} iterations at sample {worst} "
                                 f"(actuator residual {error[worst]:.3g})")


def _rotate_quaternions(theta, quaternion):
    """exp(θ) ⊗ q for (N, 3) rotation vectors θ (frame 0) and (N, 4) xyzw quaternions, renormalised."""
    angle = np.linalg.norm(theta, axis=1, keepdims=True)
    half = 0.5 * angle
    k = np.where(angle < 1e-4, 0.5 - angle ** 2 / 48.0, np.sin(half) / np.maximum(angle, 1e-300))
    ax, ay, az = (k * theta).T
    aw = np.cos(half)[:, 0]
    bx, by, bz, bw = quaternion.T
    out = np.stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                    aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz], axis=1)
    return out / np.linalg.norm(out, axis=1, keepdims=True)
