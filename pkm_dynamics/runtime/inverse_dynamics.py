"""Inverse dynamics: actuator efforts of one platform state or a batch (runtime; no SymPy, no rclpy).

With s the free coordinates (``model.platform_dof``, rows in the order x y z rx ry rz), ṡ the free
rows of the twist [v; ω] (frame 0) and ṡ' their time derivatives (Job 2018, Studienarbeit, Leibniz
Universität Hannover, eq. 3.48–3.54):

    τ_s = M(x) ṡ' + c(x, ṡ) + g(x)       the platform wrench [F; M about P] in frame 0, free rows
    q̇_a = J_s^qa ṡ                       actuator velocities (J_s^qa: the inverse Jacobian)
    τ_a = J_s^qa⁻ᵀ τ_s                   actuator efforts, refused when κ₁(J_s^qa) > max_condition
    τ_a += coulomb·sign(q̇_a) + viscous·q̇_a + offset     with actuator friction (friction.py)

With actuation redundancy (n_a actuators > n DOF, ``model.redundant``) J_s^qa is n_a x n and τ_a is
the solution of J_s^qaᵀ τ_a = τ_s closest to a preload p in the norm of the actuator weights W
(Moore–Penrose for W = I, p = 0; Job 2018, §5.5.2; :func:`solve_efforts`):

    τ_a = p + W⁻¹ J (Jᵀ W⁻¹ J)⁻¹ (τ_s − Jᵀ p),    J = J_s^qa of full column rank (κ₁(J) ‖J⁺‖₁ guard)

One pipeline, two implementations that apply the same checks in the same order and write the same
flat layout (:func:`out_layout`): the model's C evaluator (``pkm_evaluate``, one state or a batch)
and its NumPy fallback :func:`evaluate_numpy` (one state is a batch of one evaluated on Python
floats). The steps: leg IK from the warm start of the Data (Newton, the plane check, κ₁ of each leg
Jacobian, the assembly mode), τ_s and J_s^qa from the generated code, τ_a with the κ₁ guard, the
joint limits, finiteness of every output.
"""

from dataclasses import dataclass
import math

import numpy as np

from pkm_dynamics.core.checks import condition_1norm, DOF_TOLERANCE, first_non_finite
from pkm_dynamics.core.errors import SingularityError, StateError
from pkm_dynamics.runtime import dependent_torsion as dependent
from pkm_dynamics.runtime import native
from pkm_dynamics.runtime.data import default_data
from pkm_dynamics.runtime.friction import add_friction
from pkm_dynamics.runtime.state import (array, batch_arrays, brief, check_dof, INPUT_NAMES, input_ndim, rotation_rows,
                                        rotations, state_floats, WIDTHS)

BATCH_SHAPES = "inputs must all be single states ((3,), (4,)) or all batches of the same length N"


@dataclass
class InverseDynamicsResult:
    actuator_efforts: np.ndarray       # (n_a,) or (N, n_a): τ_a, N·m / N (n_a = n unless redundant)
    platform_wrench: np.ndarray        # (dof,) τ_s, free rows of [F; M about P] in frame 0
    leg_joint_positions: np.ndarray    # (n_legs, n_leg_joints) or (N, ...)
    leg_joint_velocities: np.ndarray
    leg_joint_accelerations: np.ndarray
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray
    actuator_accelerations: np.ndarray
    inverse_jacobian: np.ndarray       # J_s^qa (n_a, n): q̇_a = J ṡ
    dependent_rotation: object = None  # 3T2R: a dependent_torsion.DependentRotation (or a batch of them)
    redundant: bool = False            # more actuators than DOF: τ_a is the (weighted) minimum-norm solution


@dataclass(frozen=True)
class PreparedBatch:
    """N platform states checked and converted once by :func:`prepare_batch` (read-only arrays)."""

    structure_sha256: str
    position: np.ndarray       # (N, 3) m
    rotation: np.ndarray       # (N, 3, 3) from the normalised quaternions
    motion: tuple              # linear/angular velocity, linear/angular acceleration, (N, 3) each
    fixed_ranges: tuple        # (axis, min, max) of each position coordinate that is not free


def inverse_dynamics(model, position, quaternion_xyzw, linear_velocity=(0, 0, 0), angular_velocity=(0, 0, 0),
                     linear_acceleration=(0, 0, 0), angular_acceleration=(0, 0, 0), data=None, weights=None,
                     preload=None):
    """Inverse dynamics of one state or a batch: τ_a = J_s^qa⁻ᵀ τ_s, τ_s = M ṡ' + c + g.

    Arguments (SI, frame 0 = base):
        position: (3,) or (N, 3) m, origin of the platform frame P in frame 0.
        quaternion_xyzw: (4,) or (N, 4), orientation of P in frame 0 (x, y, z, w); a norm off
            unit by more than QUATERNION_TOLERANCE is a StateError, within it q is normalised.
        linear_velocity: (3,) m/s, velocity of the origin of P in frame 0.
        angular_velocity: (3,) rad/s, ω of P in frame 0 (not Euler-angle rates).
        linear_acceleration: (3,) m/s², d/dt of linear_velocity (gravity is added by the model).
        angular_acceleration: (3,) rad/s², dω/dt in frame 0.
        data: the Data to use (warm start, buffers); None = the calling thread's default Data
            of this model (:func:`~pkm_dynamics.runtime.data.default_data`).
        weights: (n_a,) positive actuator weights W, instead of ``model.actuator_weights``.
        preload: (n_a,) N·m/N, a null-space preload p: τ_a is the solution closest to p (τ_s unchanged).
    Components that are not in ``platform_dof`` must be 0 (or home) within DOF_TOLERANCE.

    Returns an :class:`InverseDynamicsResult`: actuator_efforts τ_a (n,) N·m/N in leg order;
    platform_wrench τ_s (n,) [F; M about P] in frame 0, free rows in the order x y z rx ry rz;
    leg_joint_positions/velocities/accelerations (n_legs, n_leg_joints); actuator_positions,
    velocities (J_s^qa ṡ) and accelerations (n,); inverse_jacobian J_s^qa (n, n). A batch gives
    a leading axis N, warm-started along the batch.

    Raises StateError (bad shape, NaN/inf, non-unit quaternion, DOF violation, a non-finite
    intermediate or result), IKError (outside the workspace or the joint limits, or reachable
    only in another assembly mode), SingularityError (κ₁ of a leg Jacobian or of J_s^qa above
    max_condition). On any error ``data`` keeps its last good solution.
    """
    data = default_data(model) if data is None else data
    actuation = actuation_override(model, weights, preload)
    raw = (position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration, angular_acceleration)
    if input_ndim(position) == 1:
        flat = evaluate_one(model, data, state_floats(raw)).copy()
        return result_single(model, resolve_efforts(model, flat, actuation, True) if actuation else flat)
    arrays = batch_arrays(raw, BATCH_SHAPES)
    rot = rotations(arrays[1])
    check_dof(model, arrays[0], rot, arrays[2:])
    return evaluate_batch(model, data, arrays[0], rot, arrays[2:], actuation)


def inverse_dynamics_into(model, data, out, position, quaternion_xyzw, linear_velocity, angular_velocity,
                          linear_acceleration, angular_acceleration, actuation=None):
    """Stream entry point: one state into the preallocated ``out``; returns ``out``.

    Same arguments, validation, equations and exceptions as :func:`inverse_dynamics` for one
    state (flat sequences of 3 or 4 floats), but the result is written into ``out``, a float64
    NumPy array of shape (``model.out_size``,), with the layout ``model.out_layout`` (name ->
    slice), efforts first:

        [τ_a (n) | q_a actuator positions (n) | q̇_a = J_s^qa ṡ (n) | τ_s (n) |
         q̇ of the leg joints (n_legs·n_t, leg-major) | q̈ of the leg joints (n_legs·n_t) |
         J_s^qa (n·n, row-major) | q of the leg joints (n_legs·n_t)]

    ``data`` is required (one per thread). No result object is built; with the C backend the
    only per-call allocations are the validated input list and the rotation rows (the C call
    writes into the Data's buffers, which are copied into ``out``). On an error ``out`` and the
    warm start are unchanged. ``actuation``: None (the model's weights, no preload) or the
    (weights, preload) of :func:`actuation_override`, checked once by the caller (the stream's node
    parameter ``actuator_preload``).
    """
    if not (isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == (model.out_size,)):
        raise StateError(f"out: expected a float64 NumPy array of shape ({model.out_size},), got "
                         f"{type(out).__name__} {getattr(out, 'shape', '')}")
    flat = evaluate_one(model, data, state_floats((position, quaternion_xyzw, linear_velocity, angular_velocity,
                                                   linear_acceleration, angular_acceleration)))
    out[:] = flat if actuation is None else resolve_efforts(model, flat.copy(), actuation, True)
    return out


def prepare_batch(model, position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration,
                  angular_acceleration):
    """A :class:`PreparedBatch` of N states for :func:`inverse_dynamics_prepared` of ``model`` and of
    every model of the same structure (``with_values``/``with_payload``: the designs of a sweep).

    Arguments as for a batch of :func:`inverse_dynamics` ((N, 3), (N, 4), (N, 3) ...). What that
    call checks and converts that does not depend on the values is done here, once: shapes,
    NaN/inf, unit quaternions (normalised, to rotation matrices), the DOF rules on the motion and
    the rotation; the same StateError as inverse_dynamics if one fails.
    """
    raw = (position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration, angular_acceleration)
    arrays = [np.array(array(x, w, n)) for x, w, n in zip(raw, WIDTHS, INPUT_NAMES)]   # own copies
    if any(a.ndim != 2 for a in arrays) or len({a.shape[0] for a in arrays}) != 1:
        raise StateError("prepare_batch: inputs must all be batches ((N, 3), (N, 4)) of the same length N")
    pos, rot, motion = arrays[0], rotations(arrays[1]), tuple(arrays[2:])
    fixed = [i for i in range(3) if i not in model._lin_free]
    at_home = pos.copy()
    at_home[:, fixed] = model.home_position[fixed]      # the values' rule is checked per model (below)
    check_dof(model, at_home, rot, motion)
    for a in (pos, rot) + motion:
        a.flags.writeable = False
    ranges = tuple((i, pos[:, i].min(), pos[:, i].max()) for i in fixed) if len(pos) else ()
    return PreparedBatch(model.structure_sha256, pos, rot, motion, ranges)


def inverse_dynamics_prepared(model, batch, data=None):
    """:func:`inverse_dynamics` of the states of ``batch`` (:func:`prepare_batch`): the same result,
    numbers and exceptions, without checking and converting the states again. The one rule that
    depends on the values, a coordinate that is not free stays at this model's home, is checked
    here from the batch's ranges (an O(1) test; a violation gives inverse_dynamics' StateError
    naming the first state). ``data`` None: the calling thread's default Data."""
    if not isinstance(batch, PreparedBatch) or batch.structure_sha256 != model.structure_sha256:
        raise StateError(f"inverse_dynamics_prepared: expected a PreparedBatch of structure "
                         f"{model.structure_sha256[:16]} (Model.prepare_batch of a model of this structure)")
    home = model.home_position
    # max_k |p_k - h| > tol exactly when the rounded differences of the extremes exceed it (rounding is monotone)
    if any(max(hi - home[i], home[i] - lo) > DOF_TOLERANCE for i, lo, hi in batch.fixed_ranges):
        check_dof(model, batch.position, batch.rotation, batch.motion)
    return evaluate_batch(model, default_data(model) if data is None else data, batch.position, batch.rotation,
                          batch.motion)


def evaluate_one(model, data, vals):
    """One validated state (19 floats: position, quaternion, v, ω, a, ω̇) -> the flat result in
    ``data``'s buffer (layout ``model.out_layout``); the warm start of ``data`` moves on success."""
    pos, rot = vals[:3], rotation_rows(vals[3:7])
    if not model._all_free:
        check_dof(model, pos, rot, (vals[7:10], vals[10:13], vals[13:16], vals[16:19]))
    if model._dependent and data._ws is None:    # 3T2R in NumPy: the legs' loop closure first (dependent_torsion.py)
        flat, q, rot_closed = dependent.evaluate_one(model, data._q, data.closed_rotation, pos, np.array(rot),
                                                     (vals[7:10], vals[10:13], vals[13:16], vals[16:19]),
                                                     solve_efforts)
        data.out[:], data._q, data.closed_rotation = flat, q, rot_closed
        return add_friction(model, data.out)
    ws = data._ws
    if ws is not None:
        native.pack_state(ws.state, 0, *rot[0], *rot[1], *rot[2], *vals[7:], *pos)
        model._native.evaluate(ws)
        return add_friction(model, ws.out_array)
    x = [*rot[0], *rot[1], *rot[2], *vals[7:]]
    data.out[:], data._q = evaluate_numpy(model, data._q, pos, rot, x, one_state=True)
    return add_friction(model, data.out)


def evaluate_batch(model, data, pos, rot, motion, actuation=None):
    """N checked states (pos (N, 3), rot (N, 3, 3), motion 4 x (N, 3)) -> an InverseDynamicsResult
    with a leading axis N; each state warm-started from the previous one, the first from ``data``.
    ``actuation``: (weights, preload) of :func:`actuation_override`, or None for the model's."""
    x = np.concatenate([rot.reshape(-1, 9)] + list(motion), axis=1)
    if model._dependent and model._native is not None:        # 3T2R in C (artifact/c/pkm_torsion.c)
        flat, q_last, data.closed_rotation = model._native.evaluate_batch(x, pos, data.q, data.closed_rotation)
    elif model._dependent:
        flat, q_last, data.closed_rotation = dependent.evaluate_batch(model, data.q, data.closed_rotation, pos, rot,
                                                                      motion, solve_efforts)
    elif model._native is not None:
        flat, q_last = model._native.evaluate_batch(x, pos, data.q)
    else:
        flat, q_last = evaluate_numpy(model, data._q, pos, rot, x, one_state=False)
    data.q = q_last
    return result_batch(model, resolve_efforts(model, flat, actuation, False) if actuation
                        else add_friction(model, flat))


def actuation_override(model, weights, preload):
    """None (the model's own weights, no preload), or the checked (weights (n_a,), preload (n_a,) or
    None) of a call; a StateError names a wrong length, a non-finite or a non-positive weight."""
    if weights is None and preload is None:
        return None
    n_a = model.n_actuators
    w = model.actuator_weights if weights is None else _actuation_vector(weights, n_a, "weights")
    if not np.all(w > 0):
        raise StateError(f"weights: expected {n_a} positive numbers (one per actuator), got a non-positive one")
    return w, None if preload is None else _actuation_vector(preload, n_a, "preload")


def _actuation_vector(v, n_a, name):
    try:
        a = np.array(v, dtype=float)
    except (TypeError, ValueError):
        a = None
    if a is None or a.shape != (n_a,) or not np.all(np.isfinite(a)):
        raise StateError(f"{name}: expected {n_a} finite numbers (one per actuator), got {brief(v)}")
    return a


def resolve_efforts(model, flat, actuation, one_state):
    """``flat`` (one row or (N, out_size)) with τ_a solved again from its τ_s and J_s^qa for the
    call's (weights, preload): what the evaluators compute for the model's weights and no preload;
    the actuator friction (runtime/friction.py) added to the new τ_a as the evaluators add it."""
    lay, n = model.out_layout, model.dof
    jac = flat[..., lay["inverse_jacobian"]].reshape(flat.shape[:-1] + (model.n_actuators, n))
    flat[..., lay["actuator_efforts"]] = solve_efforts(jac, flat[..., lay["platform_wrench"]][..., :n],
                                                       model.max_condition, one_state, *actuation)
    return add_friction(model, flat)


def evaluate_numpy(model, q_start, pos, rot, x, one_state):
    """The NumPy fallback of ``pkm_evaluate`` (the C evaluator's checks, order and layout).

    ``q_start``: the warm start (leg joints per leg). ``one_state``: ``pos`` (3,), ``rot`` 3 rows
    and ``x`` (21,) [R row-major, v, ω, a, ω̇] are Python floats (the generated code runs on floats,
    many times faster than on arrays of one) and the result is one row (out_size,); else (N, 3),
    (N, 3, 3) and (N, 21) arrays, each state from ``q_start`` (the batch IK is vectorised, not
    chained), and (N, out_size) rows. After the IK every step is the same code for both (arrays
    with or without the leading axis N). Returns (rows, the last state's leg joints); errors name
    the state in a batch.
    """
    solvers = model._solvers
    if one_state:
        legs = [s.solve_inverse(s.target(pos, rot), q0) for s, q0 in zip(solvers, q_start)]
        lib, cols, m = math, x, None
    else:
        m = pos.shape[0]
        target_rot = [[rot[:, i, j] for j in range(3)] for i in range(3)]
        legs = [s.solve_batch_inverse(s.target([pos[:, i] for i in range(3)], target_rot),
                                      [np.full(m, v) for v in q0]) for s, q0 in zip(solvers, q_start)]
        lib, cols = np, [x[:, k] for k in range(21)]
    q_legs, b_inv = [q for q, _, _ in legs], [bi for _, _, bi in legs]
    pw, jinv = _generated_terms(model, lib, cols, q_legs, b_inv, m)
    with np.errstate(all="ignore"):
        efforts = solve_efforts(jinv, pw[..., :model.dof], model.max_condition, one_state,
                                model.actuator_weights if model.redundant else None)
        for s, q in zip(solvers, q_legs):
            s.check_limits(q) if one_state else s.check_limits_batch(q)
        q_flat = _rows([v for q in q_legs for v in q[:model._n_t]], m)     # full-frame legs: all chain joints in q
        q_a = q_flat[..., model._active_index]
        qd_a = np.matmul(jinv, np.asarray(x)[..., model._twist_index, None])[..., 0]      # q̇_a = J_s^qa ṡ
        flat = np.concatenate([efforts, q_a, qd_a, pw, jinv.reshape(jinv.shape[:-2] + (-1,)), q_flat], axis=-1)
    if not np.isfinite(flat).all():
        raise StateError(("" if one_state else f"state {first_non_finite(flat)}: ") + native.NON_FINITE)
    if one_state:
        return flat, [[float(v) for v in q] for q in q_legs]
    return flat, [[float(np.broadcast_to(v, (m,))[-1]) for v in q] for q in q_legs]


def _generated_terms(model, lib, cols, q_legs, b_inv, m):
    """(τ_s (n_pw,) or (m, n_pw), J_s^qa (n, n) or (m, n, n)) from the generated platform_wrench and
    inverse_jacobian (``lib``: math for one state of floats, m None; np for arrays of m states)."""
    f, n, params = model._module, model.dof, model._params
    try:
        with np.errstate(all="ignore"):
            pw = _rows(f.platform_wrench(lib.sin, lib.cos, lib.sqrt, cols, q_legs, b_inv, params), m)
            jinv = _rows(f.inverse_jacobian(lib.sin, lib.cos, lib.sqrt, cols, q_legs, b_inv, params), m)
    except (OverflowError, ZeroDivisionError, ValueError):      # Python floats raise where NumPy gives inf/NaN
        raise StateError(native.NON_FINITE) from None
    return pw, jinv.reshape(jinv.shape[:-1] + (model.n_actuators, n))


def _rows(values, m):
    """A generated function's outputs as a float array: (k,) of floats (m None), else (m, k) of
    arrays and scalars (a constant output is a scalar, broadcast over the states)."""
    if m is None:
        return np.array(values, dtype=float)
    return np.stack([np.broadcast_to(np.asarray(v, float), (m,)) for v in values], axis=1)


def solve_efforts(jinv, tau_s, max_condition, one_state=False, weights=None, preload=None):
    """τ_a = J⁻ᵀ τ_s for J_s^qa ``jinv`` (..., n, n) and τ_s (..., n), refusing a singular J_s^qa
    (κ₁ = ‖J‖₁‖J⁻¹‖₁ above ``max_condition``; the error names the state unless ``one_state``).

    A tall J_s^qa (n_a > n, actuation redundancy), ``weights`` W (n_a,) or a ``preload`` p (n_a,):
    τ_a = p + W⁻¹ J (Jᵀ W⁻¹ J)⁻¹ (τ_s − Jᵀ p), the solution of Jᵀ τ_a = τ_s that minimises
    (τ_a − p)ᵀ W (τ_a − p) (W = I, p = 0: the Moore–Penrose minimum-norm solution; Job 2018, §5.5.2).
    The guard is κ₁ = ‖J‖₁ ‖J⁺‖₁ with J⁺ = (JᵀJ)⁻¹Jᵀ (J⁻¹ when square): J of full column rank."""
    if jinv.shape[-2] != jinv.shape[-1] or weights is not None or preload is not None:
        return _weighted_efforts(jinv, tau_s, max_condition, one_state, weights, preload)
    with np.errstate(all="ignore"):
        try:
            inv = np.linalg.inv(jinv)
        except np.linalg.LinAlgError:
            inv = np.full_like(jinv, np.inf)
        kappa = condition_1norm(jinv, inv)
    _refuse_singular(kappa, max_condition, one_state)
    return np.matmul(np.swapaxes(inv, -1, -2), tau_s[..., None])[..., 0]


def _weighted_efforts(jac, tau_s, max_condition, one_state, weights, preload):
    """:func:`solve_efforts` for a tall J_s^qa, weights or a preload (the normal equations, as the C kernel)."""
    jt = np.swapaxes(jac, -1, -2)
    with np.errstate(all="ignore"):
        try:
            pinv = np.matmul(np.linalg.inv(np.matmul(jt, jac)), jt)         # J⁺ = (JᵀJ)⁻¹Jᵀ
        except np.linalg.LinAlgError:
            pinv = np.full_like(jt, np.inf)
        kappa = condition_1norm(jac, pinv)
    _refuse_singular(kappa, max_condition, one_state)
    w_inv_j = jac / (np.ones(jac.shape[-2]) if weights is None else np.asarray(weights, float))[:, None]
    rhs = tau_s if preload is None else tau_s - np.matmul(jt, preload)
    tau_a = np.matmul(w_inv_j, np.linalg.solve(np.matmul(jt, w_inv_j), rhs[..., None]))[..., 0]
    return tau_a if preload is None else tau_a + preload


def _refuse_singular(kappa, max_condition, one_state):
    refused = ~(kappa <= max_condition)
    if np.any(refused):
        k = "" if one_state or kappa.ndim == 0 else f"state {int(np.argmax(refused))}: "
        raise SingularityError(f"{k}inverse Jacobian J_s^qa is singular or ill-conditioned (condition "
                               f"{float(np.max(kappa)):.3g} > {max_condition:.3g}): parallel singularity")


def out_layout(n, n_legs, n_t, n_a=None, dependent_rotation=False):
    """name -> slice of the flat stream result (csource.py's pkm_evaluate ``out``); ``n_a`` actuators
    (None: n, one per DOF); 3T2R (``dependent_rotation``) appends dependent_torsion.EXTRA_OUTPUTS."""
    n_a = n if n_a is None else n_a
    sizes = [("actuator_efforts", n_a), ("actuator_positions", n_a), ("actuator_velocities", n_a),
             ("platform_wrench", n), ("leg_joint_velocities", n_legs * n_t), ("leg_joint_accelerations", n_legs * n_t),
             ("inverse_jacobian", n_a * n), ("leg_joint_positions", n_legs * n_t)]
    layout, k = {}, 0
    for name, size in sizes:
        layout[name] = slice(k, k + size)
        k += size
    return layout | (dependent.layout_extra(k) if dependent_rotation else {})


def result_single(model, flat):
    """The InverseDynamicsResult of one flat result (views into ``flat``; the stream's hot path, so
    plain 1-D slices rather than :func:`result_batch` of one row)."""
    lay, nl, nt = model.out_layout, len(model._solvers), model._n_t
    qdd = flat[lay["leg_joint_accelerations"]].reshape(nl, nt)
    return InverseDynamicsResult(
        actuator_efforts=flat[lay["actuator_efforts"]], platform_wrench=flat[lay["platform_wrench"]],
        leg_joint_positions=flat[lay["leg_joint_positions"]].reshape(nl, nt),
        leg_joint_velocities=flat[lay["leg_joint_velocities"]].reshape(nl, nt), leg_joint_accelerations=qdd,
        actuator_positions=flat[lay["actuator_positions"]], actuator_velocities=flat[lay["actuator_velocities"]],
        actuator_accelerations=qdd[model._actuator_legs, model._active],
        inverse_jacobian=flat[lay["inverse_jacobian"]].reshape(model.n_actuators, model.dof),
        dependent_rotation=_dependent_rotation(lay, flat), redundant=model.redundant)


def result_batch(model, flat):
    """The InverseDynamicsResult of (N, out_size) rows."""
    lay, nl, nt, n = model.out_layout, len(model._solvers), model._n_t, model.dof
    m = flat.shape[0]
    qdd = flat[:, lay["leg_joint_accelerations"]].reshape(m, nl, nt)
    return InverseDynamicsResult(
        actuator_efforts=flat[:, lay["actuator_efforts"]], platform_wrench=flat[:, lay["platform_wrench"]],
        leg_joint_positions=flat[:, lay["leg_joint_positions"]].reshape(m, nl, nt),
        leg_joint_velocities=flat[:, lay["leg_joint_velocities"]].reshape(m, nl, nt), leg_joint_accelerations=qdd,
        actuator_positions=flat[:, lay["actuator_positions"]], actuator_velocities=flat[:, lay["actuator_velocities"]],
        actuator_accelerations=qdd[:, model._actuator_legs, model._active],
        inverse_jacobian=flat[:, lay["inverse_jacobian"]].reshape(m, model.n_actuators, n),
        dependent_rotation=_dependent_rotation(lay, flat), redundant=model.redundant)


def _dependent_rotation(lay, flat):
    """The DependentRotation of 3T2R results (one row or (N, out_size) rows), else None."""
    if "torsion" not in lay:
        return None
    part = {name: flat[..., lay[name]] for name, _ in dependent.EXTRA_OUTPUTS}
    return dependent.DependentRotation(torsion=part["torsion"][..., 0], quaternion_xyzw=part["orientation"],
                                       angular_velocity=part["angular_velocity"],
                                       angular_acceleration=part["angular_acceleration"],
                                       full_wrench=part["full_wrench"])
