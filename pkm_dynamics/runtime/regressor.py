"""The parameter-linear form of the inverse dynamics at one state (runtime; no SymPy, no rclpy).

    τ_s = Y(x, ṡ, ṡ') p

with τ_s the platform wrench of the inverse dynamics (free rows of [F; M about P] in frame 0) and
p the dynamics parameters: DynPar 2 (per link shared by all legs, then the platform: m, m·r_com,
the inertia about the body frame origin) or, for models generated with ``--parameters 3``, the
base parameters p_base of the regrouping (Y_b p_base = Y p).
"""

import numpy as np

from pkm_dynamics.core.errors import ArtifactError, StateError
from pkm_dynamics.definition.parameters import parameter_values
from pkm_dynamics.runtime import dependent_torsion as dependent
from pkm_dynamics.runtime.data import default_data
from pkm_dynamics.runtime.dynamics_terms import call_generated, solve_legs
from pkm_dynamics.runtime.state import check_dof, floats, INPUT_NAMES, rotation_rows, rotations, WIDTHS


def regressor(model, position, quaternion_xyzw, linear_velocity=(0, 0, 0), angular_velocity=(0, 0, 0),
              linear_acceleration=(0, 0, 0), angular_acceleration=(0, 0, 0), base=False, data=None):
    """(Y, parameter names) at one state with τ_s = Y p; Y is (n, n_p).

    Arguments as for the inverse dynamics of one state (SI, frame 0: position (3,) m,
    quaternion_xyzw (4,), v (3,) m/s, ω (3,) rad/s, their derivatives (3,) m/s², rad/s²;
    ``data`` None: the calling thread's default Data). ``base=False``: the DynPar 2 columns and
    p from :func:`dynamics_parameters`; ``base=True`` (DynPar 3 models): the base regressor Y_b
    and p_base (``model.base_parameters``).
    """
    data = default_data(model) if data is None else data
    raw = (position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration, angular_acceleration)
    pos, quat, v, w, a, dw = [floats(x, wd, n) for x, wd, n in zip(raw, WIDTHS, INPUT_NAMES)]
    rot = rotation_rows(quat)
    check_dof(model, pos, rot, (v, w, a, dw))
    if base:
        if model.base_parameters is None:
            raise ArtifactError(f"{model.name}: the base regressor needs a model generated with --parameters 3")
        names, fn = list(model.base_parameters), model._module.base_regressor
    else:
        names, fn = list(model.info["regressor_parameters"]), model._module.regressor
    if model._dependent:         # 3T2R: Y = Tᵀ Y6 on the legs' loop closure
        y, closed = dependent.regressor(model, fn, len(names), data.q, data.closed_rotation, pos, np.array(rot),
                                        (v, w, a, dw))
        data.q, data.closed_rotation = closed.q_legs, np.array(closed.x[:9]).reshape(3, 3)
        return y, names
    q_legs = solve_legs(model, data, pos, rot)
    y = call_generated(model, fn, [*rot[0], *rot[1], *rot[2], *v, *w, *a, *dw], q_legs)
    return y.reshape(model.dof, len(names)), names


def dynamics_parameters(model):
    """p (DynPar 2) of the regressor columns for the model's values: per link shared by all legs,
    then the platform (kg, kg·m, kg·m²); a model with a DynPar 2 values file: the file's numbers."""
    if model.values_file is not None:
        if model.values_file.parameter_form == 3:
            raise ArtifactError(f"{model.name}: the dynamics come from a DynPar 3 values file: only the base "
                                "parameters are known (model.base_parameters, regressor(..., base=True))")
        index = {n: i for i, n in enumerate(model.info["parameters"])}
        return np.array([model._params[index[n]] for n in model.info["regressor_parameters"]])
    vals = parameter_values(model.definition, model.values)
    return np.array([vals[n] for n in model.info["regressor_parameters"]])


def regressor_batch(model, position, quaternion_xyzw, linear_velocity, angular_velocity, linear_acceleration,
                    angular_acceleration, base=False, data=None):
    """(Y (N, n, n_p), parameter names, the batch InverseDynamicsResult) of N states at once.

    Arguments as the batch inverse dynamics ((N, 3) and (N, 4) arrays). The batch inverse dynamics
    solves the leg IK of every state with its checks (assembly mode, limits, singularities) and
    gives J_s^qa per state (``result.inverse_jacobian``, for the actuator-space regressor
    J_s^qa⁻ᵀ Y); the generated regressor then runs once on the arrays. Full-frame legs need the
    per-state leg Jacobians, so there it evaluates :func:`regressor` state by state.
    """
    result = model.inverse_dynamics(position, quaternion_xyzw, linear_velocity, angular_velocity,
                                    linear_acceleration, angular_acceleration, data=data)
    if base and model.base_parameters is None:
        raise ArtifactError(f"{model.name}: the base regressor needs a model generated with --parameters 3")
    names = list(model.base_parameters) if base else list(model.info["regressor_parameters"])
    n_states = len(result.actuator_efforts)
    if model.definition.full_frame:
        rows = [regressor(model, *(np.asarray(x)[k] for x in (position, quaternion_xyzw, linear_velocity,
                                                              angular_velocity, linear_acceleration,
                                                              angular_acceleration)), base=base, data=data)[0]
                for k in range(n_states)]
        return np.array(rows).reshape(n_states, model.dof, len(names)), names, result
    rot = rotations(np.asarray(quaternion_xyzw, dtype=float))
    motion = [np.asarray(m, dtype=float) for m in (linear_velocity, angular_velocity, linear_acceleration,
                                                   angular_acceleration)]
    x = [rot[:, i, j] for i in range(3) for j in range(3)] + [m[:, i] for m in motion for i in range(3)]
    legs = np.asarray(result.leg_joint_positions, dtype=float)
    q_legs = [[legs[:, i, j] for j in range(legs.shape[2])] for i in range(legs.shape[1])]
    fn = model._module.base_regressor if base else model._module.regressor
    with np.errstate(all="ignore"):
        flat = fn(np.sin, np.cos, np.sqrt, x, q_legs, model._params)
    cols = np.array([np.broadcast_to(np.asarray(v, dtype=float), (n_states,)) for v in flat])
    if not np.all(np.isfinite(cols)):
        raise StateError("the regressor is not finite at a state of the batch")
    return cols.T.reshape(n_states, model.dof, len(names)), names, result
