"""The platform twist and acceleration of a 3T2R platform from the actuators' rates, in the
tool-axis input form of its inverse dynamics (robot-definition.md, "3T2R platforms"; runtime).

At a closed pose J_s^qa (5 × 5) maps the five free quasi-velocities ṡ = [v; ω·x_P; ω·y_P] to
q̇_a, and q̈_a = J_s^qa s̈ + J̇ ṡ with s̈ = [a; ω̇·x_P; ω̇·y_P]. The inputs are ω_in = z × ż and
ω̇_in = z × z̈, the parts of ω and of ω̇ − λ ż normal to the tool axis z (ω = ω_in + λ z,
ω̇ = ω̇_in + λ ż + μ z, ż = ω × z; runtime/dependent_torsion.py). So, with x_P, y_P, z the closed
orientation's axes:

    ṡ = J_s^qa⁻¹ q̇_a,   ω_in = [x_P y_P] ṡ_ω,
    J̇ ṡ = q̈_a of the inverse dynamics at ṡ and s̈ = 0, i.e. a = 0, ω̇_in = −λ ż,
    s̈ = J_s^qa⁻¹ (q̈_a − J̇ ṡ),   ω̇_in = [x_P y_P] s̈_ω − λ ż,

λ = ω·z of the full ω the inverse dynamics closes for (v, ω_in). Batches of states in, batches out.
"""

import numpy as np

from pkm_dynamics.core.rotations import quaternion_to_matrix


def tool_axis_motion(model, position, quaternion, actuator_velocities, actuator_accelerations, data):
    """(v, ω_in, a, ω̇_in), each (N, 3), of the closed poses ``position`` (N, 3), ``quaternion``
    (N, 4) and the actuators' q̇_a, q̈_a (N, 5): the inverse dynamics' inputs of that motion."""
    zero = np.zeros((len(position), 3))
    r = model.inverse_dynamics(position, quaternion, zero, zero, zero, zero, data=data)
    axes = quaternion_to_matrix(np.asarray(r.dependent_rotation.quaternion_xyzw, dtype=float))
    tilt, z = axes[:, :, :2], axes[:, :, 2]
    jac = np.asarray(r.inverse_jacobian)
    twist = np.linalg.solve(jac, np.asarray(actuator_velocities, dtype=float)[..., None])[..., 0]
    v, w_in = twist[:, :3], np.einsum("nij,nj->ni", tilt, twist[:, 3:])
    w = np.asarray(model.inverse_dynamics(position, quaternion, v, w_in, zero, zero,
                                          data=data).dependent_rotation.angular_velocity)
    lam_zdot = np.sum(w * z, axis=1, keepdims=True) * np.cross(w, z)          # λ ż
    bias = np.asarray(model.inverse_dynamics(position, quaternion, v, w_in, zero, -lam_zdot,
                                             data=data).actuator_accelerations)   # J̇ ṡ at s̈ = 0
    accel = np.linalg.solve(jac, (np.asarray(actuator_accelerations, dtype=float) - bias)[..., None])[..., 0]
    return v, w_in, accel[:, :3], np.einsum("nij,nj->ni", tilt, accel[:, 3:]) - lam_zdot
