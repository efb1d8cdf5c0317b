"""Actuator friction: the efforts a model adds to the rigid-body τ_a (runtime; no SymPy, no rclpy).

A leg's optional ``friction: {coulomb, viscous, offset}`` (docs/robot-definition.md) or a values
file's ``friction`` gives each actuator i

    τ_a,i += coulomb_i · sign(q̇_a,i) + viscous_i · q̇_a,i + offset_i          (sign(0) = 0)

(N or N·m; viscous N·s/m or N·m·s/rad) on top of τ_a = J_s^qa⁻ᵀ τ_s, with q̇_a = J_s^qa ṡ, in
every backend (C and NumPy, one state, the stream and batches) after the evaluator: the C library
itself gives the rigid-body efforts. The term is linear in its coefficients,

    τ_friction = Y_f(q̇_a) p_f,

with one column per actuator and kind (:func:`friction_regressor`), which identification stacks
beside J_s^qa⁻ᵀ Y. A model without friction (``model.friction`` None) adds nothing: its results are
bit for bit those of the rigid-body model.
"""

import numpy as np

from pkm_dynamics.core.errors import StateError
from pkm_dynamics.core.frozen import read_only
from pkm_dynamics.definition.robot import FRICTION_KINDS

__all__ = ["FRICTION_KINDS", "friction_coefficients", "friction_efforts", "friction_regressor", "add_friction"]


def friction_coefficients(definition, values, overrides=None):
    """(n_a, 3) read-only coefficients [coulomb, viscous, offset] per actuator (``definition``'s
    actuator order: a leg's key applies to each of its actuators) of ``values`` with ``overrides``
    {actuator name: {kind: float}} on top (a values file's), or None when neither gives any friction."""
    overrides = overrides or {}
    if all(leg.friction is None for leg in values.legs) and not overrides:
        return None
    rows = []
    for leg, leg_values in zip(definition.legs, values.legs):
        for name in leg.actuator_names:
            row = np.zeros(len(FRICTION_KINDS)) if leg_values.friction is None else np.array(leg_values.friction, float)
            for kind, value in overrides.get(name, {}).items():
                row[FRICTION_KINDS.index(kind)] = value
            rows.append(row)
    return read_only(np.array(rows))


def friction_efforts(coefficients, actuator_velocities):
    """coulomb·sign(q̇_a) + viscous·q̇_a + offset for q̇_a (..., n_a); ``coefficients`` (n_a, 3)."""
    qd = np.asarray(actuator_velocities, dtype=float)
    return coefficients[:, 0] * np.sign(qd) + coefficients[:, 1] * qd + coefficients[:, 2]


def add_friction(model, flat):
    """τ_a += the friction at q̇_a, in place, in flat evaluator rows (..., out_size) of ``model``
    (layout ``model.out_layout``); nothing for a model without friction. Returns ``flat``."""
    if model.friction is not None:
        lay = model.out_layout
        flat[..., lay["actuator_efforts"]] += friction_efforts(model.friction, flat[..., lay["actuator_velocities"]])
    return flat


def friction_regressor(model, actuator_velocities, kinds=FRICTION_KINDS):
    """(Y_f, column names) with τ_friction = Y_f p_f at q̇_a ``actuator_velocities`` ((n_a,) or
    (N, n_a), m/s or rad/s in leg order); Y_f is (n_a, n_a·len(kinds)) or (N, n_a, ...), kind-major:
    for each of ``kinds`` (a subset of coulomb, viscous, offset, in that order) one column per
    actuator, named '<kind>_<actuator name>' (sign(q̇), q̇ or 1 on that actuator's row). With the
    model's own coefficients p_f (``model.friction``), Y_f p_f is the friction :func:`add_friction`
    adds."""
    kinds = tuple(kinds)
    if not kinds or any(k not in FRICTION_KINDS for k in kinds) or len(set(kinds)) != len(kinds):
        raise StateError(f"kinds: expected distinct entries of {', '.join(FRICTION_KINDS)}, got {kinds!r}"[:300])
    qd = np.asarray(actuator_velocities, dtype=float)
    n = model.n_actuators
    if qd.shape[-1:] != (n,) or qd.ndim not in (1, 2) or not np.all(np.isfinite(qd)):
        raise StateError(f"actuator_velocities: expected {n} finite numbers per state, got shape {qd.shape}")
    columns = {"coulomb": np.sign(qd), "viscous": qd, "offset": np.ones_like(qd)}
    y = np.zeros(qd.shape[:-1] + (n, n * len(kinds)))
    rows = np.arange(n)
    for k, kind in enumerate(kinds):
        y[..., rows, k * n + rows] = columns[kind]
    names = [f"{kind}_{a}" for kind in kinds for a in model.actuator_names]
    return y, names
