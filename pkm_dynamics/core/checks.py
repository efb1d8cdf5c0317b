"""The package's rules on numbers, one home each: κ₁, the quaternion rule, finiteness, the DOF rules.

Every layer that checks one of these imports it from here (the runtime, the IK, the sweeps, the ROS
boundary, the exporters' constants), so a threshold or a message changes in one place.

- κ₁(A) = ‖A‖₁ ‖A⁻¹‖₁, ‖·‖₁ the maximum absolute column sum: the condition number every
  singularity guard compares with ``max_condition`` (:func:`condition_1norm`).
- The quaternion rule: a quaternion (x, y, z, w) whose norm is off unit by more than
  :data:`QUATERNION_TOLERANCE` is refused, within it q is normalised (:func:`unit_quaternion`,
  :func:`unit_quaternions`).
- Finiteness: :func:`all_finite` (floats, one pass) and :func:`first_non_finite` (arrays).
- The DOF rules (docs/robot-definition.md, ``platform_dof``): the twist axes in the order
  x y z rx ry rz (:data:`TWIST_AXES`), which of them are free (:func:`free_axes`,
  :func:`free_masks`, :func:`free_rows`), and a coordinate that is not free stays at home, its
  velocity and acceleration at 0, within :data:`DOF_TOLERANCE` (:func:`dof_violation`).
- The 3T2R rule (:data:`DEPENDENT_TORSION_DOF`, :func:`dependent_torsion`): x y z and the two tilts
  of the tool axis z_P are free, the rotation about the tool axis is fixed by the legs; the input
  orientation gives the tool axis only, and the input ω and ω̇ have no component along it (the
  model solves the dependent one), within :data:`DOF_TOLERANCE` (:func:`tool_axis_violation`).
- The actuation rule: at least as many actuators as DOF; more is actuation redundancy
  (:func:`actuation_problem`), whose efforts need J_s^qa of full column rank
  (:func:`condition_1norm` of J_s^qa and its pseudo-inverse).
"""

import functools
import math

import numpy as np

QUATERNION_TOLERANCE = 1e-6   # |‖q‖ − 1| above this is an error (library, CLI, node); below, q is normalised
DOF_TOLERANCE = 1e-9          # allowed violation of the reduced-DOF rules (robot-definition.md)
TWIST_AXES = ("x", "y", "z", "rx", "ry", "rz")     # rows of a twist [v; ω] / a wrench [F; M]
DEPENDENT_TORSION_DOF = ("x", "y", "z", "rx", "ry")  # 3T2R: the rotation about the tool axis is dependent
MOTION_NAMES = ("linear_velocity", "angular_velocity", "linear_acceleration", "angular_acceleration")


# ---- κ₁ -------------------------------------------------------------------------------------
def condition_1norm(a, inverse):
    """κ₁ = ‖A‖₁ ‖A⁻¹‖₁ (max absolute column sums), NaN/inf for a singular A.

    ``a`` and ``inverse`` (A⁻¹): NumPy arrays (..., n, n), the matrix in the last two axes (the
    result has the leading shape), or n x n nested lists of floats (a float) or of arrays of the
    same shape (elementwise over the states, as the batch IK holds its Jacobians).
    """
    return _norm1(a) * _norm1(inverse)


def _norm1(m):
    if isinstance(m, np.ndarray):
        return np.abs(m).sum(axis=-2).max(axis=-1)
    n = len(m)
    cols = [sum(abs(m[r][c]) for r in range(n)) for c in range(n)]
    if all(isinstance(c, float) for c in cols):
        return max(cols)
    return functools.reduce(np.maximum, cols)


def condition_1norm_stack(j):
    """κ₁ of a stack of matrices (N, n, n) without A⁻¹ at hand; for n = 3 by cofactors as whole
    (9, N) array operations (np.linalg.inv and reductions over the small axes cost ~1 µs per 3 × 3
    matrix), else from np.linalg.inv; a tall stack (N, n_a, n) (actuation redundancy) from the
    pseudo-inverse: κ₁ = ‖J‖₁ ‖J⁺‖₁. Call under np.errstate: a singular matrix gives inf/NaN."""
    if j.shape[-2] != j.shape[-1]:
        jt = np.swapaxes(j, -1, -2)
        try:
            return condition_1norm(j, np.matmul(np.linalg.inv(np.matmul(jt, j)), jt))
        except np.linalg.LinAlgError:
            return np.full(j.shape[:-2], np.inf)
    if j.shape[-1] != 3:
        return condition_1norm(j, np.linalg.inv(j))
    a = np.ascontiguousarray(j.reshape(-1, 9).T)               # a[3 r + c] = J[:, r, c]
    cof = a[_COF[0]] * a[_COF[1]] - a[_COF[2]] * a[_COF[3]]    # cof[3 r + c] = cofactor (r, c)
    det = (a[0:3] * cof[0:3]).sum(axis=0)
    norm_j = np.abs(a).reshape(3, 3, -1).sum(axis=0).max(axis=0)             # max column sum of |J|
    norm_adj = np.abs(cof).reshape(3, 3, -1).sum(axis=1).max(axis=0)         # J⁻¹[c][r] = cof[r][c] / det
    return norm_j * norm_adj / np.abs(det)


def _cofactor_indices():
    """Flat indices (a[r1 c1], a[r2 c2], a[r1 c2], a[r2 c1]) of the 3 × 3 cofactors, row-major."""
    out = [[], [], [], []]
    for r in range(3):
        for c in range(3):
            r1, r2, c1, c2 = (r + 1) % 3, (r + 2) % 3, (c + 1) % 3, (c + 2) % 3
            for k, idx in enumerate((3 * r1 + c1, 3 * r2 + c2, 3 * r1 + c2, 3 * r2 + c1)):
                out[k].append(idx)
    return [np.array(v) for v in out]


_COF = _cofactor_indices()


# ---- the quaternion rule -----------------------------------------------------------------------
def quaternion_problem(norm):
    """The text of a refused quaternion norm (every caller's message ends with it)."""
    return f"not a unit quaternion (norm {float(norm):.9g}, tolerance {QUATERNION_TOLERANCE:g})"


def unit_quaternion(q):
    """(q/‖q‖ as 4 floats, None), or (None, the problem) when ‖q‖ is off unit by more than
    QUATERNION_TOLERANCE (NaN too). ``q``: 4 floats (x, y, z, w). Plain floats: one state costs
    well under a microsecond, which the C evaluator's stream call needs."""
    x, y, z, w = q
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        return None, quaternion_problem(norm)
    if norm == 1.0:
        return (x, y, z, w), None
    return (x / norm, y / norm, z / norm, w / norm), None


def unit_quaternions(q):
    """The rule of :func:`unit_quaternion` for an array (..., 4): (q/‖q‖, None) or (None, (k, the
    problem)) with k the index of the first refused quaternion along the first axis (0 for one)."""
    norm = np.linalg.norm(q, axis=-1)
    bad = np.atleast_1d(~(np.abs(norm - 1.0) <= QUATERNION_TOLERANCE))
    if np.any(bad):
        k = int(np.argmax(bad))
        return None, (k, quaternion_problem(np.atleast_1d(norm)[k]))
    return q / norm[..., None], None


# ---- finiteness ------------------------------------------------------------------------------
def all_finite(values):
    """True when every float of ``values`` is finite: one sum (NaN/inf propagate); a sum that
    overflows falls back to the element test."""
    total = sum(values)
    return total - total == 0.0 or all(map(math.isfinite, values))


def first_non_finite(a):
    """Index along the first axis of the first row of ``a`` (N, ...) holding NaN/inf, or None
    (a 1-D ``a`` is one row: 0 or None)."""
    finite = np.isfinite(np.asarray(a, dtype=float))
    rows = finite.reshape(finite.shape[0], -1).all(axis=1) if finite.ndim > 1 else np.atleast_1d(finite.all())
    return None if rows.all() else int(np.argmin(rows))


# ---- DOF rules and axes ------------------------------------------------------------------------
def actuation_problem(platform_dof, n_legs, n_actuators):
    """None, or why ``n_actuators`` in ``n_legs`` legs cannot drive a platform of ``platform_dof``:
    it needs at least one actuator per DOF; more actuators than DOF is actuation redundancy."""
    n = len(platform_dof)
    if n_actuators >= n:
        return None
    head = f"the platform has {n} DOF ({', '.join(platform_dof)}), so it needs"
    if n_actuators == n_legs:
        return f"{head} {n} actuated legs, got {n_legs}"
    return f"{head} at least {n} actuators, got {n_actuators} in {n_legs} legs"


def free_axes(platform_dof):
    """(free translational axes, free rotational axes) as 0-based indices into x y z / rx ry rz;
    an unknown entry is a ValueError."""
    unknown = set(platform_dof) - set(TWIST_AXES)
    if unknown:
        raise ValueError(f"unknown platform_dof entries {sorted(unknown)} (allowed: {', '.join(TWIST_AXES)})")
    return ([i for i, c in enumerate(TWIST_AXES[:3]) if c in platform_dof],
            [i for i, c in enumerate(TWIST_AXES[3:]) if c in platform_dof])


def free_masks(platform_dof):
    """(3,) 0/1 float masks of the free translational and rotational axes of ``platform_dof``."""
    lin, ang = free_axes(platform_dof)
    return (np.array([float(i in lin) for i in range(3)]), np.array([float(i in ang) for i in range(3)]))


def free_rows(platform_dof):
    """Indices into [x, y, z, rx, ry, rz] of the free coordinates, in that order (the rows of τ_s)."""
    lin, ang = free_axes(platform_dof)
    return lin + [3 + i for i in ang]


def dependent_torsion(platform_dof):
    """True for the 3T2R DOF set: the legs fix the rotation about the tool axis z_P as a function of
    the five free coordinates (robot-definition.md, "3T2R platforms")."""
    return tuple(platform_dof) == DEPENDENT_TORSION_DOF


def modelled_axes(platform_dof):
    """The twist axes the generated model works on: the free ones, or all six for 3T2R (the
    dependent rotation moves the platform about its tool axis; the runtime reduces to 5 rows)."""
    return TWIST_AXES if dependent_torsion(platform_dof) else tuple(platform_dof)


def tool_axis_violation(rotation, angular_velocity, angular_acceleration):
    """None, or (k, the problem) for the first 3T2R state whose ω or ω̇ has a component along the
    tool axis z = R e_z beyond DOF_TOLERANCE (rad/s, rad/s²); (3, 3)/(3,) or (N, 3, 3)/(N, 3)."""
    rot = np.asarray(rotation, float).reshape(-1, 3, 3)
    axis = rot[:, :, 2]
    for vec, name in ((angular_velocity, MOTION_NAMES[1]), (angular_acceleration, MOTION_NAMES[3])):
        along = np.einsum("ki,ki->k", np.asarray(vec, float).reshape(-1, 3), axis)
        bad = ~(np.abs(along) <= DOF_TOLERANCE)
        if np.any(bad):
            k = int(np.argmax(bad))
            return k, (f"{name} has {along[k]:.9g} along the tool axis z of the orientation; for platform DOF "
                       f"{list(DEPENDENT_TORSION_DOF)} (3T2R) that component is dependent (solved by the model) "
                       f"and must be 0 in the input")
    return None


def dof_violation(platform_dof, free, home_position, position, rotation, motion):
    """None, or (k, the problem) for the first state that breaks the DOF rules of ``platform_dof``.

    ``free``: :func:`free_axes` of ``platform_dof`` (the caller keeps it: this runs on every call).

    ``position`` (3,) or (N, 3) m and ``rotation`` (3, 3) or (N, 3, 3) of P in frame 0, ``motion``
    the four (3,)/(N, 3) vectors v, ω, a, ω̇ (frame 0), ``home_position`` (3,). A translational
    coordinate that is not free stays at home, a velocity or acceleration component that is not
    free is 0, and R rotates only about free axes (R = I with no rotation free, R e_z = e_z with
    only rz free), each within DOF_TOLERANCE; k is 0 for one state. Plain float sequences are
    checked without NumPy (the one-state stream call).
    """
    lin, ang = free
    if len(lin) == 3 and len(ang) == 3:
        return None                  # 3T3R: nothing is fixed
    if len(lin) == 3 and len(ang) == 2 and dependent_torsion(platform_dof):
        return tool_axis_violation(rotation, motion[1], motion[3])
    if not isinstance(position, np.ndarray) or position.ndim == 1:
        return _dof_violation_one(platform_dof, lin, ang, home_position, position, rotation, motion)
    dofs = list(platform_dof)
    for i in range(3):
        if i not in lin:
            dev = np.abs(position[:, i] - home_position[i]) > DOF_TOLERANCE
            if np.any(dev):
                k = int(np.argmax(dev))
                return k, (f"position.{'xyz'[i]} = {position[k, i]:.9g} violates the platform DOF {dofs}: it is "
                           f"fixed at home {home_position[i]:.9g}")
    for j, (vec, name) in enumerate(zip(motion, MOTION_NAMES)):
        free = lin if j % 2 == 0 else ang
        for i in range(3):
            dev = np.abs(vec[:, i]) > DOF_TOLERANCE
            if i not in free and np.any(dev):
                k = int(np.argmax(dev))
                return k, f"{name}.{'xyz'[i]} = {vec[k, i]:.9g} must be 0 for platform DOF {dofs}"
    if len(ang) < 3:
        rot3 = rotation.reshape(-1, 3, 3)
        if not ang:
            dev = np.abs(rot3 - np.eye(3)).reshape(len(rot3), -1).max(axis=1)
        else:   # only rz free: R must be a rotation about z
            dev = np.abs(rot3[:, 2, :] - np.array([0.0, 0.0, 1.0])).max(axis=1)
        if np.any(dev > DOF_TOLERANCE):
            k = int(np.argmax(dev > DOF_TOLERANCE))
            return k, (f"orientation rotates about an axis that is not free (platform DOF {dofs}; deviation "
                       f"{dev[k]:.3g})")
    return None


def _dof_violation_one(platform_dof, lin, ang, home, pos, rot, motion):
    """:func:`dof_violation` of one state given as float sequences."""
    for i in range(3):
        if i not in lin and abs(pos[i] - home[i]) > DOF_TOLERANCE:
            return 0, (f"position.{'xyz'[i]} = {pos[i]:.9g} violates the platform DOF {list(platform_dof)}: it is "
                       f"fixed at home {home[i]:.9g}")
    for j, vec in enumerate(motion):
        free = lin if j % 2 == 0 else ang
        for i in range(3):
            if i not in free and abs(vec[i]) > DOF_TOLERANCE:
                return 0, f"{MOTION_NAMES[j]}.{'xyz'[i]} = {vec[i]:.9g} must be 0 for platform DOF {list(platform_dof)}"
    if len(ang) < 3:
        ref = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
        rows = range(3) if not ang else (2,)
        dev = max(abs(rot[i][j] - ref[i][j]) for i in rows for j in range(3))
        if dev > DOF_TOLERANCE:
            return 0, (f"orientation rotates about an axis that is not free (platform DOF {list(platform_dof)}; "
                       f"deviation {dev:.3g})")
    return None
