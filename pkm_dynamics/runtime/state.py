"""Validation of the platform states the runtime's algorithms take (shapes, finiteness, the
quaternion rule, the DOF rules), with the message naming the input and, in a batch, the state.

A state is (SI, frame 0 = robot base): position (3,) m of the origin of P; quaternion_xyzw (4,)
of the orientation of P; linear_velocity (3,) m/s of the origin of P; angular_velocity (3,)
rad/s, ω (not Euler rates); linear_acceleration (3,) m/s² and angular_acceleration (3,) rad/s²,
their time derivatives. A batch gives each a leading axis N. The rules themselves live in
:mod:`pkm_dynamics.core.checks`.
"""

import math

import numpy as np

from pkm_dynamics.core.checks import all_finite, dof_violation, unit_quaternion, unit_quaternions
from pkm_dynamics.core.errors import StateError
from pkm_dynamics.core.rotations import quaternion_rows, quaternion_to_matrix

WIDTHS = (3, 4, 3, 3, 3, 3)
INPUT_NAMES = ("position", "quaternion_xyzw", "linear_velocity", "angular_velocity", "linear_acceleration",
               "angular_acceleration")


def floats(x, width, name):
    """``x`` as a list of ``width`` finite floats, or a StateError naming ``name``."""
    try:
        vals = list(map(float, x))
    except (TypeError, ValueError, OverflowError):
        raise StateError(f"{name}: expected {width} numbers, got {brief(x)}") from None
    if len(vals) != width:
        raise StateError(f"{name}: expected {width} numbers, got {len(vals)}")
    if not all(map(math.isfinite, vals)):
        raise StateError(f"{name}: contains NaN or inf ({vals})")
    return vals


def state_floats(raw):
    """The 19 floats of one state (position, quaternion_xyzw, v, ω, a, ω̇), validated as
    :func:`floats` does each input: one pass for a good state, its message otherwise."""
    try:
        if tuple(map(len, raw)) == WIDTHS:
            vals = [*map(float, raw[0]), *map(float, raw[1]), *map(float, raw[2]), *map(float, raw[3]),
                    *map(float, raw[4]), *map(float, raw[5])]
            if all_finite(vals):
                return vals
    except (TypeError, ValueError, OverflowError):
        pass
    return [v for x, wd, n in zip(raw, WIDTHS, INPUT_NAMES) for v in floats(x, wd, n)]


def rotation_rows(quaternion):
    """Rows of R of one quaternion (4 floats x, y, z, w) under the quaternion rule (StateError)."""
    unit, problem = unit_quaternion(quaternion)
    if problem:
        raise StateError(f"quaternion is {problem}")
    return quaternion_rows(*unit)


def rotations(quaternions):
    """R (..., 3, 3) of an array of quaternions (..., 4) under the quaternion rule (StateError
    naming the first refused state of a batch)."""
    unit, problem = unit_quaternions(quaternions)
    if problem:
        k, text = problem
        raise StateError(f"{prefix(quaternions, k)}quaternion is {text}")
    return quaternion_to_matrix(unit)


def check_dof(model, position, rotation, motion):
    """StateError if the state(s) break the DOF rules of ``model.platform_dof`` (core.checks)."""
    found = dof_violation(model.platform_dof, model._free, model.home_position, position, rotation, motion)
    if found:
        raise StateError(prefix(position, found[0]) + found[1])


def array(x, width, name):
    """``x`` as a float array of finite numbers, shape (width,) or (N, width), or a StateError."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise StateError(f"{name}: expected numbers, got {brief(x)}") from None
    if a.shape[-1:] != (width,) or a.ndim not in (1, 2):
        raise StateError(f"{name}: expected shape ({width},) or (N, {width}), got {a.shape}")
    finite = np.isfinite(a).all(axis=-1)
    if not np.all(finite):
        k = int(np.argmin(np.atleast_1d(finite)))
        raise StateError(f"{prefix(a, k)}{name}: contains NaN or inf")
    return a


def batch_arrays(raw, what):
    """The six inputs of a batch as arrays (N, width), all of one N, or a StateError."""
    arrays = [array(x, w, n) for x, w, n in zip(raw, WIDTHS, INPUT_NAMES)]
    if any(a.ndim != 2 for a in arrays) or len({a.shape[0] for a in arrays}) != 1:
        raise StateError(what)
    return arrays


def prefix(a, k):
    """'state k: ' for a batch (2-D ``a``), '' for one state."""
    return f"state {k}: " if np.ndim(a) == 2 else ""


def input_ndim(x):
    """Dimensions of an input array, -1 for a ragged or non-numeric one (np.ndim raises a bare
    ValueError on ragged lists; -1 sends them to the shape checks, which raise StateError)."""
    try:
        return np.ndim(x)
    except (TypeError, ValueError):
        return -1


def brief(x):
    """repr of ``x`` shortened to 80 characters (a message never carries a whole input)."""
    text = repr(x)
    return text if len(text) <= 80 else text[:77] + "..."
