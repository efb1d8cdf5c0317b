"""`pkm-dynamics export --lang matlab` of a 3T2R platform (5-RRRPR, outside config/robots): the
Octave functions (the legs' loop closure, the dependent rates, the reduction to the five free
coordinates; export/matlab_torsion.py) along warm-started states against the NumPy evaluator and,
independently, the Pinocchio reference's efforts and the reference's closed states."""

import warnings
from pathlib import Path

import numpy as np

from pkm_dynamics import load_model
from pkm_dynamics.core.rotations import matrix_to_quaternion
from pkm_dynamics.export import export
from pkm_reference.tool_axis_reference import TiltTrajectory, ToolAxisReference
from test_export_matlab import octave, run_octave  # noqa: F401  (the fixture: skip, or fail under CI=true)

ROBOT = Path(__file__).resolve().parent / "robots" / "t2r" / "5RRRPR.yaml"
TOL = 1e-12


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - b)) / max(1e-300, float(np.max(np.abs(b)))))


def test_octave_matches_the_numpy_evaluator_and_the_reference(octave, tmp_path):  # noqa: F811
    out = export(ROBOT, "matlab", tmp_path / "m")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # the NumPy fallback warning of backend='python'
        model = load_model(ROBOT, backend="python")
    ref = ToolAxisReference(model.definition, model.values)
    traj = TiltTrajectory(model.values.home_position, tilt=0.15, seed=4)
    states = [ref.state(traj, t) for t in np.linspace(0.0, 1.4, 5)]
    rows = [np.concatenate([s["position"], matrix_to_quaternion(s["rotation_in"]), s["v"], s["w_in"], s["a"],
                            s["dw_in"]]) for s in states]
    along = rows[1].copy()
    along[16:19] += 1e-3 * states[1]["rotation_in"][:, 2]          # dw along the tool axis: refused
    data = tmp_path / "states.txt"
    np.savetxt(data, np.array(rows + [along]), fmt="%.17g")
    p = f"pkm_{model.name}"
    lines = run_octave(out, f"""
v = {p}_default_values(); S = load('{data}'); q = v.q_home; R = v.closed_home_rotation;
for k = 1:rows(S)
  s = S(k, :);
  [tau_a, tau_s, q, qd, qdd, st, dep] = {p}_inverse_dynamics(v, s(1:3), s(4:7), s(8:10), s(11:13), s(14:16), ...
                                                             s(17:19), q, R);
  R = dep.rotation;
  [J, st2] = {p}_inverse_jacobian(v, s(1:3), s(4:7), q, R);
  [Y, st3] = {p}_regressor(v, s(1:3), s(4:7), s(8:10), s(11:13), s(14:16), s(17:19), q, R);
  printf('%d %d %d %s\\n', st, st2, st3, sprintf('%.17g ', [tau_a; tau_s; dep.torsion; dep.quaternion; ...
         dep.angular_velocity; dep.angular_acceleration; dep.full_wrench; J'(:); Y'(:)]));
end""")
    assert len(lines) == len(rows) + 1
    assert lines[-1].split()[0] == str(10)          # DOF_VIOLATION (v.status_names)
    n, p_vec, data_py = model.dof, model.dynamics_parameters(), model.create_data()
    for r, s, line in zip(rows, states, lines):
        x = np.array([float(t) for t in line.split()])
        assert list(x[:3]) == [0, 0, 0], line[:200]
        res = model.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19], data=data_py)
        dr = res.dependent_rotation
        tau_a, tau_s, psi, quat = x[3:8], x[8:13], x[13], x[14:18]
        w, dw, full, jac, y = x[18:21], x[21:24], x[24:30], x[30:55].reshape(n, n), x[55:].reshape(n, -1)
        # the same algorithm (pinv by SVD) as the NumPy evaluator: the efforts to 1e-12 kappa_1-scaled
        assert _rel(tau_a, res.actuator_efforts) <= 2e-15 * np.linalg.cond(res.inverse_jacobian, 1)
        for ours, theirs in ((tau_s, res.platform_wrench), (w, dr.angular_velocity), (dw, dr.angular_acceleration),
                             (full, dr.full_wrench), (jac, res.inverse_jacobian)):
            assert _rel(ours, theirs) <= TOL
        assert abs(psi - s["torsion"]) < 1e-12 and abs(psi - float(dr.torsion)) < 1e-12
        closed = np.array(matrix_to_quaternion(s["rotation"]))
        assert np.max(np.abs(quat - closed)) < 1e-12
        assert _rel(y @ p_vec, res.platform_wrench) <= 1e-10         # tau_s = Y p
        want = ref.inverse_dynamics_closed(s)["actuator_efforts"]
        assert _rel(tau_a, want) <= 1e-9
