"""`pkm-dynamics export ROBOT --lang matlab`: the .m functions against the Python model (GNU Octave).

The numeric check needs ``octave-cli`` (Debian package ``octave``, which .ci/run installs). Where it
is missing the check is skipped, except under CI=true, where a skip would hide that it never ran:
there it fails. The structure test below runs everywhere.
"""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.export import export
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_reference.states import Trajectory

REPO = Path(__file__).resolve().parent.parent
OCTAVE = shutil.which("octave-cli")
TOL = 1e-12


def rows_of(model, n=15):
    tr = Trajectory(model.values, model.platform_dof, seed=7)
    return [np.concatenate([s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"]])
            for s in (tr(t) for t in np.linspace(0.0, 2.0, n))]


def test_matlab_export_has_the_c_api_functions(tmp_path):
    out = export(REPO / "config" / "robots" / "3RRR.yaml", "matlab", tmp_path)
    names = {p.name for p in out.glob("*.m")}
    for f in ("default_values", "ik", "inverse_dynamics", "inverse_jacobian", "regressor"):
        assert f"pkm_3RRR_{f}.m" in names
    text = (out / "pkm_3RRR_inverse_dynamics.m").read_text()
    assert text.startswith("function [tau_a, tau_s, q, qd, qdd, status] = pkm_3RRR_inverse_dynamics(v, position, "
                           "quaternion, lin_vel, ang_vel, lin_acc, ang_acc, q0)")
    for f in out.glob("pkm_3RRR_gen_*.m"):      # every file is one function named after the file
        assert f.read_text().startswith(f"function out = {f.stem}(") and f.read_text().rstrip().endswith("end")
    # the straight-line code is the artifact's, statement for statement (one MATLAB line each)
    model = load_model(REPO / "config" / "robots" / "3RRR.yaml")
    py = (Path(model.model_path) / "model_functions.py").read_text()
    py_lines = [ln for ln in py.split("def platform_wrench(")[1].split("\ndef ")[0].splitlines()[1:] if ln.strip()]
    m_lines = (out / "pkm_3RRR_gen_platform_wrench.m").read_text().splitlines()
    assignments = sum(1 for ln in py_lines if " = " in ln and not ln.lstrip().startswith("("))
    assert sum(1 for ln in m_lines if " = " in ln and not ln.startswith(("call_out", "function"))) >= assignments


@pytest.fixture()
def octave():
    """The octave-cli path; a skip without it, a failure without it under CI=true."""
    if OCTAVE is None:
        message = "octave-cli is not installed: the MATLAB export is not run (apt-get install octave)"
        if os.environ.get("CI", "").lower() == "true":
            pytest.fail(f"CI=true but {message}; .ci/run installs it")
        pytest.skip(message)
    return OCTAVE


def run_octave(out, script):
    proc = subprocess.run([OCTAVE, "--no-gui", "--quiet", "--eval", f"addpath('{out}'); {script}"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc.stdout.splitlines()


def check_robot(robot, tmp_path, path=None, n_states=15):
    """The Octave results along a trajectory against the Python model; returns (model, rows, lines)."""
    path = path or REPO / "config" / "robots" / f"{robot}.yaml"
    out = export(path, "matlab", tmp_path)
    model = load_model(path)
    rows = rows_of(model, n_states)
    data = tmp_path / "states.txt"
    np.savetxt(data, np.array(rows), fmt="%.17g")
    p = f"pkm_{model.name}"
    lines = run_octave(out, f"""
v = {p}_default_values(); S = load('{data}'); q = v.q_home;
for k = 1:rows(S)
  s = S(k, :);
  [tau_a, tau_s, q, qd, qdd, st] = {p}_inverse_dynamics(v, s(1:3), s(4:7), s(8:10), s(11:13), s(14:16), s(17:19), q);
  J = {p}_inverse_jacobian(v, s(1:3), s(4:7), q);
  Y = {p}_regressor(v, s(1:3), s(4:7), s(8:10), s(11:13), s(14:16), s(17:19), q);
  printf('%d %s\\n', st, sprintf('%.17g ', [tau_a; tau_s; J'(:); Y'(:)]));
end""")
    n = model.dof
    assert len(lines) == len(rows), f"octave printed {len(lines)} lines for {len(rows)} states"
    p_vec = model.dynamics_parameters()
    for r, line in zip(rows, lines):
        vals = [float(x) for x in line.split()]
        assert vals[0] == 0, line[:200]
        res = model.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19])
        tau_a, tau_s = np.array(vals[1:1 + n]), np.array(vals[1 + n:1 + 2 * n])
        jac, y = np.array(vals[1 + 2 * n:1 + 2 * n + n * n]), np.array(vals[1 + 2 * n + n * n:])
        scale = max(1.0, np.max(np.abs(res.actuator_efforts)))
        assert np.max(np.abs(tau_a - res.actuator_efforts)) <= TOL * scale
        assert np.max(np.abs(tau_s - res.platform_wrench)) <= TOL * scale
        assert np.allclose(jac.reshape(n, n), res.inverse_jacobian, rtol=0, atol=1e-12)
        assert np.allclose(y.reshape(n, -1) @ p_vec, res.platform_wrench, atol=1e-10)   # τ_s = Y p
    return model, rows, lines


def test_octave_matches_python_model_full_frame_legs(octave, tmp_path):
    """4-RUU (coupling_euler): the Octave Gauss-Newton on the last frame against the Python model
    and, at every state, against the independent Pinocchio reference."""
    model, rows, lines = check_robot("4RUU", tmp_path, REPO / "test" / "robots" / "full_frame" / "4RUU.yaml",
                                    n_states=6)
    check_reference(model, rows, lines)


def check_reference(model, rows, lines):
    """The Octave efforts of check_robot against the independent Pinocchio reference at every state."""
    ref = ReferenceModel(model.definition, model.values)
    n = model.dof
    for r, line in zip(rows, lines):
        tau_a = np.array([float(x) for x in line.split()[1:1 + n]])
        want = ref.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19])["actuator_efforts"]
        assert np.max(np.abs(tau_a - want)) <= 1e-9 * max(1.0, np.max(np.abs(want)))


def test_octave_matches_python_model_3rrr(octave, tmp_path):
    check_robot("3RRR", tmp_path)


def _check_asymmetric(name, tmp_path, n_states):
    """An asymmetric PKM (each leg's own leg_ik through pkm_<name>_leg_ik) against the NumPy model and,
    at every state, against the independent Pinocchio reference."""
    path = REPO / "test" / "robots" / "asymmetric" / f"{name}.yaml"
    model, rows, lines = check_robot(name, tmp_path, path, n_states=n_states)
    assert model.definition.asymmetric and len(set(model.definition.leg_structure_groups())) > 1
    leg_ik = (tmp_path / f"pkm_{model.name}_leg_ik.m").read_text()
    assert all(f"case {i + 1}, " in leg_ik for i in range(len(model.definition.legs)))
    check_reference(model, rows, lines)


@pytest.mark.filterwarnings("ignore::pkm_dynamics.runtime.native.FallbackWarning")
def test_octave_matches_python_model_asymmetric_planar(octave, tmp_path):
    """An RRR, a PRR and an RPR leg (three leg structures, one with its own chain expressions)."""
    _check_asymmetric("3RRR_PRR_RPR", tmp_path, n_states=6)


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::pkm_dynamics.runtime.native.FallbackWarning")
def test_octave_matches_python_model_asymmetric_hexapod(octave, tmp_path):
    _check_asymmetric("3UPS_3RUS", tmp_path, n_states=6)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["3RPR", "4PRRR", "6UPS", "delta"])
def test_octave_matches_python_model(robot, octave, tmp_path):
    check_robot(robot, tmp_path)


@pytest.mark.parametrize("ci, outcome", [("true", "1 error"), ("", "1 skipped")])
def test_missing_octave_fails_under_ci(tmp_path, ci, outcome):
    """The check as CI runs it on a machine without Octave (PATH without octave-cli)."""
    env = {k: v for k, v in os.environ.items() if k != "CI"}
    env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                  if p and not os.path.exists(os.path.join(p, "octave-cli")))
    if ci:
        env["CI"] = ci
    import sys
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:randomly", "-p", "no:cacheprovider",
                           f"{__file__}::test_octave_matches_python_model_3rrr"],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=600)
    assert outcome in proc.stdout and (proc.returncode != 0) == bool(ci), proc.stdout[-2000:]


def test_ci_installs_octave():
    text = (REPO / ".ci" / "run").read_text()
    assert "apt-get install -y --no-install-recommends octave" in text and "command -v octave-cli" in text


def test_octave_matches_numpy_redundant_4rrr(octave, tmp_path):
    """Actuation redundancy (4 actuators, 3 DOF)."""
    check_redundant("4RRR", tmp_path, 8)


@pytest.mark.slow
def test_octave_matches_numpy_redundant_7ups(octave, tmp_path):
    """Eight actuators for 6 DOF, two in leg 7."""
    check_redundant("7UPS", tmp_path, 4)


def check_redundant(robot, tmp_path, n_states):
    """Every actuator, the weights v.actuator_weights and a null-space preload per state, against the
    NumPy evaluator; J' tau_a against the Pinocchio reference's tau_s; a preload of another length /
    with NaN is refused with its status."""
    path = REPO / "test" / "robots" / "redundant" / f"{robot}.yaml"
    out = export(path, "matlab", tmp_path)
    model = load_model(path, backend="python")
    rows, n_a, n = rows_of(model, n_states), model.n_actuators, model.dof
    rng = np.random.default_rng(13)
    loads = [np.concatenate([rng.uniform(-20.0, 20.0, n_a), rng.uniform(0.5, 3.0, n_a)]) for _ in rows]
    data = tmp_path / "states.txt"
    np.savetxt(data, np.hstack([np.array(rows), np.array(loads)]), fmt="%.17g")
    p = f"pkm_{model.name}"
    lines = run_octave(out, f"""
v0 = {p}_default_values(); S = load('{data}'); q = v0.q_home; na = v0.n_actuators;
for k = 1:rows(S)
  s = S(k, :); v = v0; v.actuator_weights = s(20 + na:19 + 2 * na)';
  [tau_a, tau_s, q, qd, qdd, st] = {p}_inverse_dynamics(v, s(1:3), s(4:7), s(8:10), s(11:13), s(14:16), ...
                                                         s(17:19), q, s(20:19 + na));
  [J, st2] = {p}_inverse_jacobian(v, s(1:3), s(4:7), q);
  printf('%d %d %s\\n', st, st2, sprintf('%.17g ', [tau_a; tau_s; J'(:)]));
end
a = {{s(1:3), s(4:7), s(8:10), s(11:13), s(14:16), s(17:19), q}};
[~, ~, ~, ~, ~, st] = {p}_inverse_dynamics(v0, a{{:}}, [1 2]);
[~, ~, ~, ~, ~, st2] = {p}_inverse_dynamics(v0, a{{:}}, [1:na - 1, NaN]);
printf('%d %d\\n', st, st2);""")
    assert len(lines) == len(rows) + 1 and lines[-1] == "11 8", lines[-1:]
    ref, work = ReferenceModel(model.definition, model.values), model.create_data()
    for r, load, line in zip(rows, loads, lines):
        vals = np.array([float(x) for x in line.split()])
        assert vals[0] == 0 and vals[1] == 0, line[:200]
        res = model.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19], data=work,
                                     weights=load[n_a:], preload=load[:n_a])
        tau_a, tau_s, jac = vals[2:2 + n_a], vals[2 + n_a:2 + n_a + n], vals[2 + n_a + n:].reshape(n_a, n)
        scale = max(1.0, np.max(np.abs(res.actuator_efforts)))
        assert np.max(np.abs(tau_a - res.actuator_efforts)) <= TOL * scale
        assert np.max(np.abs(tau_s - res.platform_wrench)) <= TOL * scale
        assert np.allclose(jac, res.inverse_jacobian, rtol=0, atol=1e-12)
    want = ref.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19])["platform_wrench"]
    assert np.max(np.abs(jac.T @ tau_a - want)) <= 1e-9 * np.max(np.abs(want))
