"""The MATLAB/Octave functions of a 3T2R platform (robot-definition.md, "3T2R platforms"): the
MATLAB form of kinematics/tool_axis.py and runtime/dependent_torsion.py on full-frame legs.

    [tau_a, tau_s, q, qd, qdd, status, dep] = pkm_<name>_inverse_dynamics(v, position, quaternion, ...
        lin_vel, ang_vel, lin_acc, ang_acc, q0, R0)
    [J, status, q, R] = pkm_<name>_inverse_jacobian(v, position, quaternion, q0, R0)
    [Y, status, q, R] = pkm_<name>_regressor(v, position, quaternion, lin_vel, ang_vel, lin_acc, ang_acc, q0, R0)

R0 is the last closed orientation (the warm start of the rotation about the tool axis; default
v.closed_home_rotation), dep.rotation the new one; dep also holds the torsion psi, the quaternion,
the angular velocity and acceleration with their dependent parts and the full wrench tau_s6.
"""

from pkm_dynamics.export.c_expr import c_number
from pkm_dynamics.kinematics.tool_axis import TORSION_SENSITIVITY

CLOSE = r"""function [psi, Rc, q, status, info] = pkm_X_torsion_close(v, Rin, pos, psi, q0)
% The legs' loop closure for psi in Rc = Rin Rz(psi) (kinematics/tool_axis.py close_loop): Gauss-Newton
% on psi and every leg's chain joints from (psi, q0). status 16 no convergence (info(2) the worst leg
% residual), 17 the legs do not fix the rotation about the tool axis (info(2) the sensitivity).
o = v.options; n = v.n_ik_joints; q = q0; status = 0; info = [0, 0]; z = Rin(:, 3); worst = Inf;
for it = 1:o.max_iterations
  Rc = Rin * [cos(psi), -sin(psi), 0; sin(psi), cos(psi), 0; 0, 0, 1];
  num = 0; den = 0; worst = 0; de = zeros(v.n_legs, n); dd = de;
  for i = 1:v.n_legs
    g = v.geometry(i, :); ra = [g(1:3); g(4:6); g(7:9)]; a = g(10:12)'; p = g(13:15)';
    [err, J] = pkm_X_frame_residual(v, ra, a, pos(:) + Rc * p, Rc * reshape(v.coupling_rotation(i, :), 3, 3)', q(i, :));
    if ~(norm(err) <= worst), worst = norm(err); end
    K = pinv(J); r = Rc * p; d = [cross(z, r); z]; pd = d - J * (K * d);
    num = num + pd' * err; den = den + pd' * pd;
    de(i, :) = (K * err)'; dd(i, :) = (K * d)';
  end
  if worst < o.ik_tolerance, return; end
  if ~(den > v.torsion_sensitivity), status = 17; info = [0, den]; return; end
  dpsi = -num / den; scale = min(1, o.max_step / abs(dpsi));
  psi = psi + scale * dpsi;
  for i = 1:v.n_legs
    dq = de(i, :) + dd(i, :) * (scale * dpsi);
    q(i, :) = q(i, :) + dq * min(1, o.max_step / norm(dq));
  end
end
status = 16; info = [0, worst];
end
"""

JDOT = r"""function out = pkm_X_torsion_jdot(v, z, o, qd, ra)
% J_dot q_dot (6 x 1, frame 0) of a full-frame leg's frame Jacobian at B from its frames (z axes and
% origins in the leg base frame) and chain joint rates qd (kinematics/tool_axis.py frame_jdot_qd).
n = v.n_ik_joints; b = o(:, v.n_leg_joints); vb = zeros(3, 1); out = zeros(6, 1); om = zeros(3, 1);
for j = 1:n
  if v.jtype(j) == 0, vb = vb + cross(z(:, j), b - o(:, j)) * qd(j); else vb = vb + z(:, j) * qd(j); end
end
for k = 1:n
  zd = cross(om, z(:, k));
  if v.jtype(k) ~= 0, out(1:3) = out(1:3) + zd * qd(k); continue; end
  od = zeros(3, 1);
  for j = 1:k - 1
    if v.jtype(j) == 0, od = od + cross(z(:, j), o(:, k) - o(:, j)) * qd(j); else od = od + z(:, j) * qd(j); end
  end
  out(1:3) = out(1:3) + (cross(zd, b - o(:, k)) + cross(z(:, k), vb - od)) * qd(k);
  out(4:6) = out(4:6) + zd * qd(k);
  om = om + z(:, k) * qd(k);
end
out = [ra * out(1:3); ra * out(4:6)];
end
"""

RATES = r"""function [w, dw, T, status, den] = pkm_X_torsion_rates(v, Rc, q, bi, vel, w_in, acc, dw_in)
% The dependent rates at the closed orientation Rc and legs q (kinematics/tool_axis.py DependentRates):
% w = w_in + lambda z, dw = dw_in + lambda z' + mu z, and T (6 x 5): [v; w] = T [v; w.x_P; w.y_P].
z = Rc(:, 3); n = v.n_ik_joints; ell = zeros(6, 1); den = 0; status = 0; w = NaN(3, 1); dw = w; T = NaN(6, 5);
pd = zeros(6, v.n_legs); r = pd(1:3, :); zs = cell(1, v.n_legs); os = zs; ks = zs; ras = zs;
for i = 1:v.n_legs
  g = v.geometry(i, :); ras{i} = [g(1:3); g(4:6); g(7:9)]; p = g(13:15)';
  tr = Rc * reshape(v.coupling_rotation(i, :), 3, 3)';
  [~, J, zs{i}, os{i}] = pkm_X_frame_residual(v, ras{i}, g(10:12)', Rc * p, tr, q(i, :));
  ks{i} = reshape(bi(i, :), 6, n)'; r(:, i) = Rc * p; d = [cross(z, r(:, i)); z];
  pd(:, i) = d - J * (ks{i} * d);
  ell = ell - [pd(1:3, i); cross(r(:, i), pd(1:3, i)) + pd(4:6, i)];
  den = den + pd(:, i)' * pd(:, i);
end
if ~(den > v.torsion_sensitivity), status = 17; return; end
ell = ell / den;
w = w_in(:) + z * (ell' * [vel(:); w_in(:)]);
T = [eye(3), zeros(3, 2); z * ell(1:3)', Rc(:, 1:2) + z * (ell(4:6)' * Rc(:, 1:2))];
w0 = dw_in(:) + (w' * z) * cross(w, z); num = 0;
for i = 1:v.n_legs
  qd = ks{i} * [vel(:) + cross(w, r(:, i)); w];
  ab = [acc(:) + cross(w0, r(:, i)) + cross(w, cross(w, r(:, i))); w0];
  num = num + pd(:, i)' * (ab - pkm_X_torsion_jdot(v, zs{i}, os{i}, qd, ras{i}));
end
dw = w0 - z * (num / den);
end
"""

STATE = r"""function [Xc, q, bi, T, psi, status] = pkm_X_torsion_state(v, X, pos, q0, R0)
% The closed state of a checked state X (pkm_X_state) from the warm start (q0, R0): the closure, the
% legs at the closed pose (pkm_X_solve_legs), the dependent rates; Xc = [Rc row-major, v, w, a, dw].
Rin = [X(1:3); X(4:6); X(7:9)]; m = Rin' * R0; Xc = X; q = q0; bi = []; T = NaN(6, 5);
[psi, Rc, qc, status] = pkm_X_torsion_close(v, Rin, pos, atan2(m(2, 1) - m(1, 2), m(1, 1) + m(2, 2)), q0);
if status ~= 0, return; end
Xc(1:9) = [Rc(1, :), Rc(2, :), Rc(3, :)];
[q, status, ~, bi] = pkm_X_solve_legs(v, Xc, pos, qc);
if status ~= 0, return; end
[w, dw, T, status] = pkm_X_torsion_rates(v, Rc, q, bi, X(10:12), X(13:15), X(16:18), X(19:21));
Xc(13:15) = w'; Xc(19:21) = dw';
psi = psi - 2 * pi * round(psi / (2 * pi));
end
"""

INVERSE_DYNAMICS = ("function [tau_a, tau_s, q, qd, qdd, status, dep] = pkm_X_inverse_dynamics(v, position, "
                    "quaternion, ...\n" r"""    lin_vel, ang_vel, lin_acc, ang_acc, q0, R0)
% Inverse dynamics of a 3T2R platform (as the C library's): the state's orientation gives the tool axis,
% its angular velocity and acceleration have no component along it; the legs' loop closure (warm start:
% the legs q0, default the home solution, and the closed orientation R0, default v.closed_home_rotation)
% fixes the rotation about it. tau_s, J = J_a6 T and tau_a of the five free coordinates; dep: torsion,
% rotation (the closed R, the next call's R0), quaternion, angular_velocity, angular_acceleration,
% full_wrench (tau_s6).
if nargin < 8 || isempty(q0), q0 = v.q_home; end
if nargin < 9 || isempty(R0), R0 = v.closed_home_rotation; end
n = v.dof; nl = v.n_legs; nt = v.n_leg_joints;
tau_a = NaN(n, 1); tau_s = NaN(n, 1); qd = NaN(nl, nt); qdd = NaN(nl, nt); q = q0;
dep = struct('torsion', NaN, 'rotation', R0, 'quaternion', NaN(4, 1), 'angular_velocity', NaN(3, 1), ...
             'angular_acceleration', NaN(3, 1), 'full_wrench', NaN(6, 1));
[X, pos, status] = pkm_X_state(v, position, quaternion, lin_vel, ang_vel, lin_acc, ang_acc);
if status ~= 0, return; end
[Xc, qc, bi, T, psi, status] = pkm_X_torsion_state(v, X, pos, q0, R0);
if status ~= 0, return; end
out = pkm_X_gen_platform_wrench(Xc, qc, bi, v.parameters);
J = reshape(pkm_X_gen_inverse_jacobian(Xc, qc, bi, v.parameters), 6, n)' * T;
if ~(norm(J, 1) * norm(inv(J), 1) <= v.options.max_condition), status = 4; return; end
q = qc; tau_s = T' * out(1:6)';
qd = reshape(out(7:6 + nl * nt), nt, nl)';
qdd = reshape(out(7 + nl * nt:6 + 2 * nl * nt), nt, nl)';
tau_a = J' \ tau_s;
Rc = [Xc(1:3); Xc(4:6); Xc(7:9)];
dep = struct('torsion', psi, 'rotation', Rc, 'quaternion', pkm_X_quaternion(Rc), 'angular_velocity', Xc(13:15)', ...
             'angular_acceleration', Xc(19:21)', 'full_wrench', out(1:6)');
if any(~isfinite([tau_a; tau_s])), status = 5; end
end
""")

QUATERNION = r"""function q = pkm_X_quaternion(r)
% The unit quaternion [x; y; z; w], w >= 0, of the rotation matrix r (core/rotations.py matrix_to_quaternion).
t = trace(r);
if t > 0
  s = 2 * sqrt(1 + t); q = [(r(3, 2) - r(2, 3)) / s; (r(1, 3) - r(3, 1)) / s; (r(2, 1) - r(1, 2)) / s; 0.25 * s];
else
  [~, i] = max(diag(r)); j = mod(i, 3) + 1; k = mod(i + 1, 3) + 1;
  s = 2 * sqrt(1 + r(i, i) - r(j, j) - r(k, k)); q = zeros(4, 1);
  q(4) = (r(k, j) - r(j, k)) / s; q(i) = 0.25 * s; q(j) = (r(j, i) + r(i, j)) / s; q(k) = (r(k, i) + r(i, k)) / s;
end
if q(4) < 0, q = -q; end
end
"""

INVERSE_JACOBIAN = r"""function [J, status, q, R] = pkm_X_inverse_jacobian(v, position, quaternion, q0, R0)
% J_s^qa (5 x 5) of the free coordinates at the closed pose (warm start q0, R0 as pkm_X_inverse_dynamics).
if nargin < 4 || isempty(q0), q0 = v.q_home; end
if nargin < 5 || isempty(R0), R0 = v.closed_home_rotation; end
J = NaN(v.dof); q = q0; R = R0;
[X, pos, status] = pkm_X_state(v, position, quaternion, [0 0 0], [0 0 0], [0 0 0], [0 0 0]);
if status ~= 0, return; end
[Xc, q, bi, T, ~, status] = pkm_X_torsion_state(v, X, pos, q0, R0);
if status ~= 0, q = q0; return; end
J = reshape(pkm_X_gen_inverse_jacobian(Xc, q, bi, v.parameters), 6, v.dof)' * T;
R = [Xc(1:3); Xc(4:6); Xc(7:9)];
end
"""

REGRESSOR = ("function [Y, status, q, R] = pkm_X_regressor(v, position, quaternion, lin_vel, ang_vel, lin_acc, "
             "ang_acc, ...\n" r"""    q0, R0)
% Regressor Y (5 x numel(v.regressor_names)) = T' Y6 at the closed state: tau_s = Y p (p: DynPar 2 values of
% v.regressor_names); warm start q0, R0 as pkm_X_inverse_dynamics.
if nargin < 8 || isempty(q0), q0 = v.q_home; end
if nargin < 9 || isempty(R0), R0 = v.closed_home_rotation; end
Y = NaN(v.dof, numel(v.regressor_names)); q = q0; R = R0;
[X, pos, status] = pkm_X_state(v, position, quaternion, lin_vel, ang_vel, lin_acc, ang_acc);
if status ~= 0, return; end
[Xc, q, bi, T, ~, status] = pkm_X_torsion_state(v, X, pos, q0, R0);
if status ~= 0, q = q0; return; end
Y = T' * reshape(pkm_X_gen_regressor(Xc, q, bi, v.parameters), numel(v.regressor_names), 6)';
R = [Xc(1:3); Xc(4:6); Xc(7:9)];
end
""")

# the tool axis' rule instead of the frame-0 axes' (v.ang_free is [1 1 1] for a 3T2R platform)
_TOOL_AXIS_CHECK = """if any(~(abs([motion(2, :); motion(4, :)] * R(:, 3)) <= tol))   % 3T2R: no w, dw along R e_z
  status = 10; return;
end
X = [R(1, :)"""


def values(src, row):
    """The default values' extra lines (``row``: the MATLAB row of numbers)."""
    rot = src.model.closed_home_rotation
    return ["v.ang_free = [1, 1, 1];", f"v.torsion_sensitivity = {c_number(TORSION_SENSITIVITY)};",
            f"v.closed_home_rotation = [{'; '.join(row(r) for r in rot)}];"]


IK = r"""function [q, status, R, bi] = pkm_X_ik(v, position, quaternion, q0, R0)
% Leg joints (n_legs x n_ik_joints) and the closed orientation R of a pose whose orientation gives the
% tool axis (the legs' loop closure; warm start q0, R0 as pkm_X_inverse_dynamics).
if nargin < 4 || isempty(q0), q0 = v.q_home; end
if nargin < 5 || isempty(R0), R0 = v.closed_home_rotation; end
q = q0; R = R0; bi = [];
[X, pos, status] = pkm_X_state(v, position, quaternion, [0 0 0], [0 0 0], [0 0 0], [0 0 0]);
if status ~= 0, return; end
[Xc, q, bi, ~, ~, status] = pkm_X_torsion_state(v, X, pos, q0, R0);
if status ~= 0, q = q0; return; end
R = [Xc(1:3); Xc(4:6); Xc(7:9)];
end
"""


def texts(frame_texts):
    """(name, text) of the functions of a 3T2R platform from those of full-frame legs: the state
    check with the rule about the tool axis, the frame residual returning the frames, the closure
    and the API on it."""
    out = dict(frame_texts)
    out["state"] = out["state"].replace("X = [R(1, :)", _TOOL_AXIS_CHECK, 1)
    out["frame_residual"] = out["frame_residual"].replace("function [err, J] = pkm_X_frame_residual(",
                                                          "function [err, J, z, o] = pkm_X_frame_residual(", 1)
    out.update({"torsion_close": CLOSE, "torsion_jdot": JDOT, "torsion_rates": RATES, "torsion_state": STATE,
                "quaternion": QUATERNION, "ik": IK, "inverse_dynamics": INVERSE_DYNAMICS,
                "inverse_jacobian": INVERSE_JACOBIAN, "regressor": REGRESSOR})
    return tuple(out.items())
