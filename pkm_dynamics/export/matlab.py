"""``pkm-dynamics export ROBOT --lang matlab``: MATLAB/Octave functions with the C API's inputs.

    v = pkm_<name>_default_values();                        % values, options, home IK solution
    [q, status] = pkm_<name>_ik(v, position, quaternion, q0)
    [tau_a, tau_s, q, qd, qdd, status] = pkm_<name>_inverse_dynamics(v, position, quaternion, ...
        linear_velocity, angular_velocity, linear_acceleration, angular_acceleration, q0)
    [J, status] = pkm_<name>_inverse_jacobian(v, position, quaternion, q0)
    [Y, status] = pkm_<name>_regressor(v, position, quaternion, lin_vel, ang_vel, lin_acc, ang_acc, q0)

Status codes are the C library's (v.status_names). Full-frame legs (``coupling_euler``): q and q0
hold every chain joint per leg (v.n_ik_joints), the IK is Gauss-Newton on the last frame; a 3T2R
platform's functions close the legs' loop for the rotation about the tool axis (matlab_torsion.py).
The generated straight-line functions (``pkm_<name>_gen_*.m``) are translated from the artifact's
module (matlab_code.py).
"""

from pathlib import Path

from pkm_dynamics.core.checks import dependent_torsion
from pkm_dynamics.export import matlab_asymmetric, matlab_redundant, matlab_torsion
from pkm_dynamics.export.c_expr import c_number
from pkm_dynamics.export.c_project import DEFAULT_OPTIONS, prefix
from pkm_dynamics.export.c_text import status_names
from pkm_dynamics.export.matlab_code import translate_module
from pkm_dynamics.export.output import write_files


def _row(xs):
    return "[" + ", ".join(c_number(x) for x in xs) + "]"


def _cell(xs):
    return "{" + ", ".join(f"'{x}'" for x in xs) + "}"


def default_values(src):
    d, v = src.definition, src.values
    p = prefix(d)
    free = set(d.platform_dof)
    geometry = ";\n    ".join(_row([*lg.base_rotation.ravel(), *lg.base_position, *lg.coupling]) for lg in v.legs)
    q_home = ";\n    ".join(_row(q) for q in src.model.create_data().q)
    return "\n".join([
        f"function v = {p}_default_values()",
        f"% Values of robot {d.name} (structure {src.info['structure_sha256'][:16]}): the parameter vector of the",
        "% Python runtime (names in v.parameter_names), leg geometry [R_A row-major, a, p] per row, the home",
        "% pose and its IK solution (the assembly mode), numerical options. Generated; do not edit.",
        f"v.parameters = {_row(src.parameters)}';",
        f"v.parameter_names = {_cell(src.info['parameters'])};",
        f"v.regressor_names = {_cell(src.info['regressor_parameters'])};",
        f"v.geometry = [{geometry}];",
        f"v.home_position = {_row(v.home_position)};",
        f"v.home_rotation = [{'; '.join(_row(r) for r in v.home_rotation)}];",
        f"v.q_home = [{q_home}];",
        f"v.dof = {d.dof};", f"v.n_legs = {len(d.legs)};", f"v.n_leg_joints = {d.n_leg_joints};",
        f"v.lin_free = {_row([1.0 if a in free else 0.0 for a in 'xyz'])};",
        f"v.ang_free = {_row([1.0 if a in free else 0.0 for a in ('rx', 'ry', 'rz')])};",
        f"v.rows = {_row([i + 1 for i, a in enumerate('xyz') if a in free])};",
        f"v.other = {_row([i + 1 for i, a in enumerate('xyz') if a not in free]) if d.n_translational < 3 else '[]'};",
        f"v.twist_index = {_row([('x', 'y', 'z', 'rx', 'ry', 'rz').index(a) + 1 for a in d.platform_dof])};",
        f"v.active = {_row([lg.active_joint for lg in d.legs])};",
        f"v.actuator_names = {_cell(d.actuator_names)};",
        f"v.status_names = {_cell(status_names())};",
    ] + [f"v.options.{n} = {c_number(x)};" for n, x in DEFAULT_OPTIONS] + _frame_values(src)
        + matlab_redundant.values(src)
        + (matlab_torsion.values(src, _row) if dependent_torsion(d.platform_dof) else []) + ["end", ""])


def _frame_values(src):
    """The values the IK of full-frame legs needs: every chain row (MDH gamma b alpha d theta r at the
    default values), joint types (0 R, 1 P), each leg's coupling rotation R_C (row-major)."""
    d, v = src.definition, src.values
    if not d.full_frame:
        return []
    rows = ";\n    ".join(_row([r[k] for k in ("gamma", "b", "alpha", "d", "theta", "r")]) for r in v.chain)
    rc = ";\n    ".join(_row(lg.coupling_rotation.ravel()) for lg in v.legs)
    return [f"v.n_ik_joints = {d.n_chain_joints};", f"v.chain = [{rows}];",
            f"v.jtype = {_row([1.0 if j.type == 'P' else 0.0 for j in d.chain])};", f"v.coupling_rotation = [{rc}];"]


STATE = (r"""function [X, pos, status] = pkm_X_state(v, position, quaternion, lin_vel, ang_vel, lin_acc, ang_acc)
% Checks of a platform state (robot-definition.md) and X = [R row-major, v, w, a, dw] (1 x 21).
X = zeros(1, 21); pos = reshape(position, 1, 3); status = 0;
motion = [reshape(lin_vel, 1, 3); reshape(ang_vel, 1, 3); reshape(lin_acc, 1, 3); reshape(ang_acc, 1, 3)];
if any(~isfinite([pos, reshape(quaternion, 1, 4), motion(:)']))
  status = 8; return;
end
n = sqrt(sum(quaternion .^ 2));
if ~(abs(n - 1) <= v.options.quaternion_tolerance)
  status = 9; return;
end
x = quaternion(1) / n; y = quaternion(2) / n; z = quaternion(3) / n; w = quaternion(4) / n;
R = [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w);
     2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w);
     2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)];
tol = v.options.dof_tolerance;
if any(~v.lin_free & abs(pos - v.home_position) > tol) || """
         r"""any(any(~[v.lin_free; v.ang_free; v.lin_free; v.ang_free] & abs(motion) > tol))
  status = 10; return;
end
if ~all(v.ang_free)
  if any(v.ang_free), dev = max(abs(R(3, :) - [0, 0, 1])); else dev = max(abs(R(:) - [1; 0; 0; 0; 1; 0; 0; 0; 1])); end
  if dev > tol, status = 10; return; end
end
X = [R(1, :), R(2, :), R(3, :), motion(1, :), motion(2, :), motion(3, :), motion(4, :)];
end
""")

SOLVE_LEGS = (r"""function [q, status, info, bi] = pkm_X_solve_legs(v, X, pos, q0)
% Leg IK by Newton from q0 (n_legs x n_leg_joints) with the generated coupling-point Jacobian, then the
% checks: status 1 no convergence, 2 off the leg's motion space, 3 leg Jacobian singular. info = [leg, value].
% bi (n_legs x n_leg_joints^2): per leg the inverse of the free-row leg Jacobian B, row-major, the
% argument B of the generated platform_wrench and inverse_jacobian. On failure q is q0 (the warm start
% stays where it was).
o = v.options; nt = v.n_leg_joints; q = q0; qs = q0; status = 0; info = [0, 0];
bi = NaN(v.n_legs, nt * nt); bs = bi;
R = [X(1:3); X(4:6); X(7:9)];
for i = 1:v.n_legs
  g = v.geometry(i, :); ra = [g(1:3); g(4:6); g(7:9)]; a = g(10:12)'; p = g(13:15)';
  target = pos(:) + R * p; qi = q0(i, :); ok = false; res = Inf;
  for it = 1:o.max_iterations
    fk = pkm_X_gen_leg_ik(qi, v.parameters);
    J = reshape(fk(4:end), nt, 3)';
    e0 = target - a - ra * fk(1:3)';
    B = ra(v.rows, :) * J; err = e0(v.rows);
    res = norm(err);
    if res < o.ik_tolerance, ok = true; break; end
    if ~(rcond(B) > 0), break; end
    dq = B \ err; step = norm(dq);
    if ~isfinite(step), break; end
    qi = qi + min(1, o.max_step / step) * dq';
  end
  info = [i, res];
  if ~ok, status = 1; return; end
  if ~isempty(v.other) && any(abs(e0(v.other)) > o.plane_tolerance), """
              r"""info = [i, max(abs(e0(v.other)))]; status = 2; return; end
  Bi = inv(B); kappa = norm(B, 1) * norm(Bi, 1);
  if ~(kappa <= o.max_condition), info = [i, kappa]; status = 3; return; end
  qs(i, :) = qi; bs(i, :) = reshape(Bi', 1, []);
end
q = qs; bi = bs; info = [0, 0];
end
""")

IK = r"""function [q, status, info, bi] = pkm_X_ik(v, position, quaternion, q0)
% Leg joint positions (n_legs x n_leg_joints) of a platform pose, Newton from q0 (default: the home
% solution, i.e. the assembly mode of the definition). status 0 = ok (codes in v.status_names).
% bi: the legs' inverse free-row Jacobians (pkm_X_solve_legs).
if nargin < 4 || isempty(q0), q0 = v.q_home; end
[X, pos, status] = pkm_X_state(v, position, quaternion, [0 0 0], [0 0 0], [0 0 0], [0 0 0]);
q = q0; info = [0, 0]; bi = NaN(v.n_legs, v.n_leg_joints ^ 2);
if status ~= 0, return; end
[q, status, info, bi] = pkm_X_solve_legs(v, X, pos, q0);
end
"""

INVERSE_DYNAMICS = (r"""function [tau_a, tau_s, q, qd, qdd, status] = pkm_X_inverse_dynamics(v, position, """
                    r"""quaternion, lin_vel, ang_vel, lin_acc, ang_acc, q0)
% Inverse dynamics in platform coordinates (as pkm_X_inverse_dynamics of the C library): actuator efforts
% tau_a, platform wrench tau_s (free rows of [F; M about P], frame 0), leg joints q, qd, qdd from the IK
% (pkm_X_ik, Newton from q0; default the home solution). status 0 = ok (codes in v.status_names).
if nargin < 8 || isempty(q0), q0 = v.q_home; end
n = v.dof; nl = v.n_legs; nt = v.n_leg_joints;
tau_a = NaN(n, 1); tau_s = NaN(n, 1); qd = NaN(nl, nt); qdd = NaN(nl, nt);
[X, pos, status] = pkm_X_state(v, position, quaternion, lin_vel, ang_vel, lin_acc, ang_acc);
q = q0;
if status ~= 0, return; end
[q, status, ~, bi] = pkm_X_solve_legs(v, X, pos, q0);
if status ~= 0, return; end
out = pkm_X_gen_platform_wrench(X, q, bi, v.parameters);
J = reshape(pkm_X_gen_inverse_jacobian(X, q, bi, v.parameters), n, n)';
if ~(norm(J, 1) * norm(inv(J), 1) <= v.options.max_condition), status = 4; return; end
tau_s = out(1:n)';
qd = reshape(out(n + 1:n + nl * nt), nt, nl)';
qdd = reshape(out(n + nl * nt + 1:n + 2 * nl * nt), nt, nl)';
tau_a = J' \ tau_s;
if any(~isfinite([tau_a; tau_s])), status = 5; end
end
""")

INVERSE_JACOBIAN = r"""function [J, status, q] = pkm_X_inverse_jacobian(v, position, quaternion, q0)
% J_s^qa (dof x dof): qd_a = J [v; omega] (free rows), at the IK solution of the pose (Newton from q0).
if nargin < 4 || isempty(q0), q0 = v.q_home; end
J = NaN(v.dof);
[q, status, ~, bi] = pkm_X_ik(v, position, quaternion, q0);
if status ~= 0, return; end
X = pkm_X_state(v, position, quaternion, [0 0 0], [0 0 0], [0 0 0], [0 0 0]);
J = reshape(pkm_X_gen_inverse_jacobian(X, q, bi, v.parameters), v.dof, v.dof)';
end
"""

REGRESSOR = (r"""function [Y, status, q] = pkm_X_regressor(v, position, quaternion, lin_vel, ang_vel, lin_acc, """
             r"""ang_acc, q0)
% Regressor Y (dof x numel(v.regressor_names)): tau_s = Y p with p the DynPar 2 values of v.regressor_names.
if nargin < 8 || isempty(q0), q0 = v.q_home; end
Y = NaN(v.dof, numel(v.regressor_names));
[X, pos, status] = pkm_X_state(v, position, quaternion, lin_vel, ang_vel, lin_acc, ang_acc);
q = q0;
if status ~= 0, return; end
[q, status] = pkm_X_solve_legs(v, X, pos, q0);
if status ~= 0, return; end
Y = reshape(pkm_X_gen_regressor(X, q, v.parameters), numel(v.regressor_names), v.dof)';
end
""")


FRAME_SOLVE_LEGS = r"""function [q, status, info, bi] = pkm_X_solve_legs(v, X, pos, q0)
% Leg IK of full-frame legs (coupling_euler): Gauss-Newton on the 6 rows [x_B(q) - x_B*; log(R* R(q)')]
% (frame 0) from q0 (n_legs x n_ik_joints: every chain joint) with least-squares steps, then the checks:
% status 1 no convergence, 3 leg frame Jacobian rank-deficient or ill-conditioned, 5 a first residual
% that is not finite. info = [leg, value]. bi (n_legs x 6 n_ik_joints): per leg J_B^+ row-major, the
% argument B of the generated functions. On failure q is q0 (the warm start stays where it was).
o = v.options; n = v.n_ik_joints; q = q0; qs = q0; status = 0; info = [0, 0];
bi = NaN(v.n_legs, 6 * n); bs = bi;
R = [X(1:3); X(4:6); X(7:9)];
for i = 1:v.n_legs
  g = v.geometry(i, :); ra = [g(1:3); g(4:6); g(7:9)]; a = g(10:12)'; p = g(13:15)';
  tp = pos(:) + R * p; tr = R * reshape(v.coupling_rotation(i, :), 3, 3)'; qi = q0(i, :); ok = false; res = Inf;
  for it = 1:o.max_iterations
    [err, J] = pkm_X_frame_residual(v, ra, a, tp, tr, qi);
    res = norm(err);
    if it == 1 && ~isfinite(res), info = [i, res]; status = 5; return; end
    if res < o.ik_tolerance, ok = true; break; end
    dq = pinv(J) * err; step = norm(dq);
    if ~isfinite(step), break; end
    qi = qi + min(1, o.max_step / step) * dq';
  end
  info = [i, res];
  if ~ok, status = 1; return; end
  K = pinv(J); kappa = norm(J, 1) * norm(K, 1);
  if rank(J) < n || ~(kappa <= o.max_condition), info = [i, kappa]; status = 3; return; end
  qs(i, :) = qi; bs(i, :) = reshape(K', 1, []);
end
q = qs; bi = bs; info = [0, 0];
end
"""

FRAME_RESIDUAL = r"""function [err, J] = pkm_X_frame_residual(v, ra, a, tp, tr, q)
% The 6 residual rows of a full-frame leg at q (frame 0: B_i, then the orientation error log(R* R(q)')
% as an axis-angle vector) and their Jacobian (6 x n_ik_joints), from the MDH chain (kinematics/chain.py:
% T = Rz(gamma) Tz(b) Rx(alpha) Tx(d) Rz(theta) Tz(r)), B_i the origin of frame n_leg_joints.
n = v.n_ik_joints; rot = eye(3); org = [0; 0; 0]; z = zeros(3, n); o = zeros(3, n);
for j = 1:n
  c = v.chain(j, :);
  org = org + rot(:, 3) * c(2);
  rot = rot * [cos(c(1)), -sin(c(1)), 0; sin(c(1)), cos(c(1)), 0; 0, 0, 1] ...
            * [1, 0, 0; 0, cos(c(3)), -sin(c(3)); 0, sin(c(3)), cos(c(3))];
  org = org + rot(:, 1) * c(4);
  theta = c(5); r = c(6);
  if v.jtype(j) == 0, theta = theta + q(j); else r = r + q(j); end
  org = org + rot(:, 3) * r;
  rot = rot * [cos(theta), -sin(theta), 0; sin(theta), cos(theta), 0; 0, 0, 1];
  z(:, j) = rot(:, 3); o(:, j) = org;
end
b = o(:, v.n_leg_joints); J = zeros(6, n);
for j = 1:n
  if v.jtype(j) == 0, J(:, j) = [cross(z(:, j), b - o(:, j)); z(:, j)]; else J(:, j) = [z(:, j); 0; 0; 0]; end
end
J = [ra * J(1:3, :); ra * J(4:6, :)];
m = tr * (ra * rot)';
w = [m(3, 2) - m(2, 3); m(1, 3) - m(3, 1); m(2, 1) - m(1, 2)] / 2; s = norm(w);
if s < 1e-300, e_rot = [0; 0; 0]; else e_rot = w / s * atan2(s, min(1, max(-1, (trace(m) - 1) / 2))); end
err = [tp - a - ra * b; e_rot];
end
"""


def _texts(definition):
    """(name, MATLAB text) of the fixed functions; full-frame legs get their own IK, and their
    regressor takes the legs' J_B^+ too."""
    if not definition.full_frame:
        return (("state", STATE), ("solve_legs", SOLVE_LEGS), ("ik", IK), ("inverse_dynamics", INVERSE_DYNAMICS),
                ("inverse_jacobian", INVERSE_JACOBIAN), ("regressor", REGRESSOR))
    regressor = REGRESSOR.replace("[q, status] = pkm_X_solve_legs(", "[q, status, ~, bi] = pkm_X_solve_legs(") \
        .replace("pkm_X_gen_regressor(X, q, v.parameters)", "pkm_X_gen_regressor(X, q, bi, v.parameters)")
    frame = (("state", STATE), ("solve_legs", FRAME_SOLVE_LEGS), ("frame_residual", FRAME_RESIDUAL), ("ik", IK),
             ("inverse_dynamics", INVERSE_DYNAMICS), ("inverse_jacobian", INVERSE_JACOBIAN), ("regressor", regressor))
    return matlab_torsion.texts(frame) if dependent_torsion(definition.platform_dof) else frame


def write_functions(src, out_dir):
    """Write the .m files of ``src`` (a ModelSource) into ``out_dir``; returns the Path."""
    out = Path(out_dir)
    p = prefix(src.definition)
    files = translate_module(src.python_source, p)
    files[f"{p}_default_values.m"] = default_values(src)
    texts = _texts(src.definition)
    if src.definition.redundant:
        texts = matlab_redundant.functions(texts)
    if src.definition.asymmetric:
        texts = matlab_asymmetric.functions(texts, src.definition)
    for name, text in texts:
        files[f"{p}_{name}.m"] = text.replace("pkm_X", p)
    write_files(out, dict(sorted(files.items())))
    return out
