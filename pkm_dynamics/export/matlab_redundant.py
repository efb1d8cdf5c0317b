"""The MATLAB/Octave functions of a robot with actuation redundancy (n_a actuators > n DOF).

matlab.py's functions with the pieces that hold one actuator per DOF adapted, here in one place
(every other robot's functions stay matlab.py's text):

    [tau_a, tau_s, q, qd, qdd, status] = pkm_<name>_inverse_dynamics(v, position, quaternion, ...
        linear_velocity, angular_velocity, linear_acceleration, angular_acceleration, q0, preload)
    [J, status] = pkm_<name>_inverse_jacobian(v, position, quaternion, q0)     % n_actuators x dof

tau_a (v.n_actuators x 1) is the solution of J' tau_a = tau_s nearest the preload p (default zeros)
in the norm of the weights W = v.actuator_weights (the definition's; change the field to change
them): tau_a = p + W^-1 J (J' W^-1 J)^-1 (tau_s - J' p), as the Python runtime's solve_efforts, and
the condition check is the C evaluator's, kappa_1 of J and (J' J)^-1 J'. A preload of another length
is status 11 (INVALID_ARGUMENT), a non-finite one status 8 (NONFINITE_INPUT).
"""

from pkm_dynamics.export.c_expr import c_number

# (function, matlab.py text, redundant text)
_ADAPTATIONS = (
    ("inverse_dynamics", "ang_acc, q0)\n", "ang_acc, q0, preload)\n"),
    ("inverse_dynamics", "status 0 = ok (codes in v.status_names).\n",
     "status 0 = ok (codes in v.status_names).\n"
     "% Actuation redundancy: tau_a (v.n_actuators) solves J' tau_a = tau_s nearest the preload p (default 0)\n"
     "% in the norm of W = v.actuator_weights: tau_a = p + W^-1 J (J' W^-1 J)^-1 (tau_s - J' p).\n"),
    ("inverse_dynamics", "if nargin < 8 || isempty(q0), q0 = v.q_home; end\n",
     "if nargin < 8 || isempty(q0), q0 = v.q_home; end\n"
     "if nargin < 9 || isempty(preload), preload = zeros(v.n_actuators, 1); end\n"),
    ("inverse_dynamics", "tau_a = NaN(n, 1);", "tau_a = NaN(v.n_actuators, 1);"),
    ("inverse_dynamics", "q = q0;\nif status ~= 0, return; end\n",
     "q = q0;\nif status == 0 && numel(preload) ~= v.n_actuators, status = 11;\n"
     "elseif status == 0 && any(~isfinite(preload(:))), status = 8; end\nif status ~= 0, return; end\n"),
    ("inverse_dynamics", "v.parameters), n, n)';", "v.parameters), n, v.n_actuators)';"),
    ("inverse_dynamics", "norm(inv(J), 1)", "norm((J' * J) \\ J', 1)"),
    ("inverse_dynamics", "tau_a = J' \\ tau_s;\n",
     "p = reshape(preload, [], 1); WJ = diag(1 ./ v.actuator_weights) * J;\n"
     "tau_a = p + WJ * ((J' * WJ) \\ (tau_s - J' * p));\n"),
    ("inverse_jacobian", "% J_s^qa (dof x dof):", "% J_s^qa (n_actuators x dof):"),
    ("inverse_jacobian", "J = NaN(v.dof);", "J = NaN(v.n_actuators, v.dof);"),
    ("inverse_jacobian", "v.parameters), v.dof, v.dof)';", "v.parameters), v.dof, v.n_actuators)';"),
)


def values(src):
    """The lines of default_values a redundant robot adds (none for the others)."""
    if not src.definition.redundant:
        return []
    weights = "; ".join(c_number(w) for w in src.model.actuator_weights)
    return [f"v.n_actuators = {src.definition.n_actuators};", f"v.actuator_weights = [{weights}];"]


def functions(texts):
    """(name, text) of matlab.py's fixed functions adapted to actuation redundancy."""
    adapted = dict(texts)
    for name, old, new in _ADAPTATIONS:
        count = adapted[name].count(old)
        if count != 1:
            raise RuntimeError(f"export/matlab.py {name}: the actuation-redundancy adaptation expects {old[:50]!r} "
                               f"once, found it {count} times (matlab_redundant.py)")
        adapted[name] = adapted[name].replace(old, new)
    return tuple(adapted.items())
