"""M, c, g of the explicit model in quasi-coordinates at one state (runtime; no SymPy, no rclpy).

With s the free coordinates (``model.platform_dof``) and ṡ the free rows of the twist [v; ω] in
frame 0 (Job 2018, Studienarbeit, Leibniz Universität Hannover, eq. 3.49–3.52):

    τ_s = M(x) s̈ + c(x, ṡ) + g(x)

M (n, n) is the mass matrix of s (kg, kg·m, kg·m²), c (n,) the Coriolis and centrifugal wrench,
g (n,) the gravity wrench; rows and τ_s as the inverse dynamics' platform wrench ([F; M about the
origin of P] in frame 0, free rows in the order x y z rx ry rz).
"""

import math

import numpy as np

from pkm_dynamics.core.errors import StateError
from pkm_dynamics.runtime import dependent_torsion as dependent
from pkm_dynamics.runtime import native
from pkm_dynamics.runtime.data import default_data
from pkm_dynamics.runtime.state import array, check_dof, rotations


def dynamics_terms(model, position, quaternion_xyzw, linear_velocity=(0, 0, 0), angular_velocity=(0, 0, 0),
                   data=None):
    """(M, c, g) at one state: τ_s = M ṡ' + c + g.

    Arguments (SI, frame 0 = base): position (3,) m of the origin of P; quaternion_xyzw (4,) of
    the orientation of P (the quaternion rule of core.checks); linear_velocity (3,) m/s and
    angular_velocity (3,) rad/s (ω, not Euler rates); ``data``: the Data whose warm start the
    leg IK starts from and moves on (None: the calling thread's default Data). The same
    validation and exceptions as the inverse dynamics; a non-finite term is a StateError.
    """
    data = default_data(model) if data is None else data
    pos, quat = array(position, 3, "position"), array(quaternion_xyzw, 4, "quaternion_xyzw")
    if pos.ndim != 1 or quat.ndim != 1:
        raise StateError("dynamics_terms evaluates one state: position (3,) and quaternion (4,)")
    motion = [array(linear_velocity, 3, "linear_velocity"), array(angular_velocity, 3, "angular_velocity"),
              np.zeros(3), np.zeros(3)]
    if any(m.ndim != 1 for m in motion):
        raise StateError("dynamics_terms evaluates one state: velocities of shape (3,)")
    rot = rotations(quat)
    check_dof(model, pos, rot, motion)
    if model._dependent:         # 3T2R: on the legs' loop closure, reduced to the five free coordinates
        terms, closed = dependent.dynamics_terms(model, data.q, data.closed_rotation, pos, rot, motion)
        data.q, data.closed_rotation = closed.q_legs, np.array(closed.x[:9]).reshape(3, 3)
        return terms
    q_legs = solve_legs(model, data, pos.tolist(), rot.tolist())
    x = [float(rot[i, j]) for i in range(3) for j in range(3)] + [float(v) for m in motion for v in m]
    out = call_generated(model, model._module.dynamics_terms, x, q_legs)
    n = model.dof
    return out[:n * n].reshape(n, n), out[n * n:n * n + n], out[n * n + n:]


def solve_legs(model, data, pos, rot):
    """Leg IK of one state (position 3 floats, R as 3 rows of floats, frame 0) from ``data``'s warm
    start, with the assembly-mode, condition and limit checks; ``data.q`` moves on success. Returns
    the leg joints, and for full-frame legs (q_legs, J_B⁺ of every leg): the generated terms' input."""
    legs = [s.solve_inverse(s.target(pos, rot), q0) for s, q0 in zip(model._solvers, data.q)]
    q_legs = [q for q, _, _ in legs]
    for s, q in zip(model._solvers, q_legs):
        s.check_limits(q)
    data.q = q_legs
    return (q_legs, [b for _, _, b in legs]) if model.definition.full_frame else q_legs


def call_generated(model, fn, x, q_legs):
    """A generated function at one state (x: 21 floats [R row-major, v, ω, a, ω̇], the leg joints)
    as a float array; a non-finite value is a StateError. ``q_legs``: :func:`solve_legs`' result."""
    legs = q_legs if model.definition.full_frame else (q_legs,)
    try:
        with np.errstate(all="ignore"):
            out = np.array(fn(math.sin, math.cos, math.sqrt, x, *legs, model._params), dtype=float)
    except (OverflowError, ZeroDivisionError, ValueError):
        raise StateError(native.NON_FINITE) from None
    if not np.all(np.isfinite(out)):
        raise StateError(native.NON_FINITE)
    return out
