"""The parameter-linear form of the inverse dynamics at one state (runtime; no SymPy, no rclpy).

    τ_s = Y(x, ṡ, ṡ') p

with τ_s the platform wrench of the inverse dynamics (free rows of [F; M about P] in frame 0) and
p the dynamics parameters: DynPar 2 (per link shared by all legs, then the platform: m, m·r_com,
the inertia about the body frame origin) or, for models generated with ``--parameters 3``, the
base parameters p_base of the regrouping (Y_b p_base = Y p).
"""

import numpy as np

from pkm_dynamics.core.errors import ArtifactError
from pkm_dynamics.definition.parameters import parameter_values
from pkm_dynamics.runtime.data import default_data
from pkm_dynamics.runtime.dynamics_terms import call_generated, solve_legs
from pkm_dynamics.runtime.state import INPUT_NAMES, WIDTHS, check_dof, floats, rotation_rows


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
