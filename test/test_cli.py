"""The command line ``python -m pkm_dynamics generate|info|eval|trajectory`` in subprocesses.

Output fields and values against the Python API; bad input always exits with code 2 and exactly
one line on stderr, never a traceback.
"""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.kinematics.trajectory import smooth_trajectory

REPO = Path(__file__).resolve().parent.parent
PYTHON = str(REPO / ".venv" / "bin" / "python") if (REPO / ".venv" / "bin" / "python").is_file() else sys.executable


def run(*args, cwd=None, timeout=120):
    env = dict(os.environ)
    env.setdefault("PKM_DYNAMICS_CACHE", str(REPO / ".cache" / "models"))
    return subprocess.run([PYTHON, "-m", "pkm_dynamics", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd or REPO, env=env)


def run_many(jobs, workers=4):
    """{key: CompletedProcess} of several CLI runs at once ({key: (args, cwd)}); the runs are independent."""
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(max_workers=workers) as pool:
        futures = {k: pool.submit(run, *args, cwd=cwd) for k, (args, cwd) in jobs.items()}
        return {k: f.result() for k, f in futures.items()}


def assert_bad_input(out):
    assert out.returncode == 2, (out.returncode, out.stdout, out.stderr)
    assert "Traceback" not in out.stderr, out.stderr
    lines = out.stderr.splitlines()
    assert len(lines) == 1 and lines[0].strip(), out.stderr
    assert lines[0].startswith("pkm-dynamics"), lines[0]
    return lines[0]


def rel(a, b, floor=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), floor))


def floats(x):
    return [f"{float(v)!r}" for v in x]


# --------------------------------------------------------------------------------------- generate
def test_generate_json(tmp_path, models):
    out = run("generate", "3RRR", "--json", "--model-dir", tmp_path)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout)
    for k in ("model_path", "definition_sha256", "generation_seconds", "weighted_operations"):
        assert k in summary, k
    path = Path(summary["model_path"])
    assert path.parent == tmp_path and (path / "model.json").is_file()
    d = models["3RRR"].definition
    assert summary["definition_sha256"] == d.structure_sha256()
    assert 0 < summary["generation_seconds"] < 600
    assert type(summary["weighted_operations"]) is int and summary["weighted_operations"] > 0
    info = json.loads((path / "model.json").read_text())
    assert summary["weighted_operations"] >= info["operation_counts"]["platform_wrench"]
    # no temporary folders left, and the artifact loads without regeneration
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]
    from pkm_dynamics import load_model
    m = load_model("3RRR", model_dir=tmp_path, generate=False)
    assert m.model_path == path


# --------------------------------------------------------------------------------------- info
@pytest.mark.parametrize("robot", ["3RRR", "6UPS", "3RPR"])
def test_info(models, robot):
    model = models[robot]
    out = run("info", robot)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    info = json.loads((model.model_path / "model.json").read_text())
    dof_line = next(line for line in text.splitlines() if line.startswith("DOF"))
    assert str(model.dof) in dof_line.split() and all(c in dof_line for c in model.platform_dof)
    for name in model.actuator_names:
        assert name in text
    for f in ("platform_wrench", "inverse_jacobian", "dynamics_terms", "leg_ik"):
        assert str(info["operation_counts"][f]) in text, f
    assert info["structure_sha256"] in text and info["sympy_version"] in text
    js = run("info", robot, "--json")
    assert js.returncode == 0, js.stderr
    parsed = json.loads(js.stdout)
    assert parsed["structure_sha256"] == model.definition.structure_sha256()
    assert parsed["actuator_names"] == list(model.actuator_names) and parsed["dof"] == model.dof


# --------------------------------------------------------------------------------------- eval
def _eval_json(robot, pos, quat, twist, accel, *extra):
    out = run("eval", robot, "--pose", *floats(list(pos) + list(quat)), "--twist", *floats(twist),
              "--accel", *floats(accel), "--json", *extra)
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""
    return json.loads(out.stdout)


STATES = {
    "3RRR": ([0.01, -0.015, 0.0], [0.0, 0.0, np.sin(0.04), np.cos(0.04)], [0.2, -0.1, 0, 0, 0, 0.5],
             [1.0, 0.5, 0, 0, 0, -2.0]),
    "6UPS": (None, [np.sin(0.02) * 0.6, np.sin(0.02) * 0.8, 0.0, np.cos(0.02)], [0.1, 0.0, -0.1, 0.2, 0.1, -0.3],
             [1.0, -1.0, 0.5, 2.0, -1.0, 1.0]),
}


@pytest.mark.parametrize("robot", sorted(STATES))
def test_eval_json_equals_python_api(models, robot):
    model = models[robot]
    pos, quat, twist, accel = STATES[robot]
    if pos is None:
        pos = (model.home_position + [0.01, -0.01, 0.015]).tolist()
    res = _eval_json(robot, pos, quat, twist, accel)
    for k in ("effort", "platform_wrench", "leg_joints", "actuator_names"):
        assert k in res, k
    r = model.inverse_dynamics(pos, quat, twist[:3], twist[3:], accel[:3], accel[3:])
    assert res["actuator_names"] == list(model.actuator_names)
    assert np.linalg.norm(r.actuator_efforts) > 1e-3
    assert rel(res["effort"], r.actuator_efforts, 1e-12) <= 1e-10
    assert rel(res["platform_wrench"], r.platform_wrench, 1e-12) <= 1e-10
    assert np.shape(res["leg_joints"]) == r.leg_joint_positions.shape
    assert np.allclose(res["leg_joints"], r.leg_joint_positions, rtol=0, atol=1e-10)


def test_eval_defaults_to_home_at_rest(models):
    model = models["delta"]      # gravity acts on every leg: the static efforts at home are not zero
    out = run("eval", "delta", "--json")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    r = model.inverse_dynamics(model.home_position, model.home_quaternion)
    assert np.linalg.norm(r.actuator_efforts) > 1e-3
    assert rel(res["effort"], r.actuator_efforts, 1e-12) <= 1e-10


def _quat_mul(a, b):
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return [aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz]


def test_eval_pose_euler_uses_the_robots_convention(models):
    """6UPS euler xyz: R = Rx(a) Ry(b) Rz(c) (moving axes), i.e. q = qx(a) ⊗ qy(b) ⊗ qz(c)."""
    model = models["6UPS"]
    assert model.definition.euler == "xyz"
    a, b, c = 0.03, -0.02, 0.05
    q = _quat_mul(_quat_mul([np.sin(a / 2), 0, 0, np.cos(a / 2)], [0, np.sin(b / 2), 0, np.cos(b / 2)]),
                  [0, 0, np.sin(c / 2), np.cos(c / 2)])
    pos = (model.home_position + [0.01, 0.0, 0.01]).tolist()
    twist, accel = [0.1, 0, 0, 0, 0.2, 0], [0, 0, 1.0, 1.0, 0, 0]
    out = run("eval", "6UPS", "--pose-euler", *floats(pos + [a, b, c]), "--twist", *floats(twist),
              "--accel", *floats(accel), "--json")
    assert out.returncode == 0, out.stderr
    want = model.inverse_dynamics(pos, q, twist[:3], twist[3:], accel[:3], accel[3:]).actuator_efforts
    assert rel(json.loads(out.stdout)["effort"], want, 1e-12) <= 1e-10
    # the other order would be a different pose
    q_zyx = _quat_mul(_quat_mul([0, 0, np.sin(c / 2), np.cos(c / 2)], [0, np.sin(b / 2), 0, np.cos(b / 2)]),
                      [np.sin(a / 2), 0, 0, np.cos(a / 2)])
    other = model.inverse_dynamics(pos, q_zyx, twist[:3], twist[3:], accel[:3], accel[3:]).actuator_efforts
    assert rel(other, want) > 1e-6


def test_eval_text_output(models):
    out = run("eval", "3RPR", "--twist", "0.1", "0", "0", "0", "0", "0.2")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    model = models["3RPR"]
    assert len(lines) == model.dof
    for line, name, kind in zip(lines, model.actuator_names, model.actuator_types):
        assert name in line
        assert (" N " in line + " ") if kind == "P" else ("N·m" in line)


# --------------------------------------------------------------------------------------- bad input
BAD = {
    "non-unit quaternion": ["eval", "3RRR", "--pose", "0", "0", "0", "0", "0", "0", "1.001"],
    "zero quaternion": ["eval", "3RRR", "--pose", "0", "0", "0", "0", "0", "0", "0"],
    "z violation": ["eval", "3RRR", "--pose", "0", "0", "0.01", "0", "0", "0", "1"],
    "wx violation": ["eval", "3RRR", "--twist", "0", "0", "0", "0.1", "0", "0"],
    "nan twist": ["eval", "3RRR", "--twist", "nan", "0", "0", "0", "0", "0"],
    "inf accel": ["eval", "3RRR", "--accel", "0", "inf", "0", "0", "0", "0"],
    "outside workspace": ["eval", "3RRR", "--pose", "-1", "0", "0", "0", "0", "0", "1"],
    "unknown robot": ["eval", "no_such_robot"],
    "missing file": ["eval", "config/robots/missing.yaml"],
    "missing robot": ["eval"],
    "missing command": [],
    "unknown command": ["frobnicate", "3RRR"],
    "short pose": ["eval", "3RRR", "--pose", "0", "0", "0"],
    "not a number": ["eval", "3RRR", "--accel", "a", "0", "0", "0", "0", "0"],
    "pose and pose-euler": ["eval", "3RRR", "--pose", "0", "0", "0", "0", "0", "0", "1", "--pose-euler", "0", "0",
                            "0", "0", "0", "0"],
    "info unknown robot": ["info", "no_such_robot"],
    "generate unknown robot": ["generate", "no_such_robot"],
    "trajectory zero duration": ["trajectory", "3RRR", "--duration", "0"],
    "trajectory negative rate": ["trajectory", "3RRR", "--rate", "-5"],
    "trajectory nan duration": ["trajectory", "3RRR", "--duration", "nan"],
}


@pytest.fixture(scope="module")
def bad_runs(models):
    return run_many({k: (args, None) for k, args in BAD.items()})


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_exit_2_one_line(bad_runs, case):
    out = bad_runs[case]
    assert_bad_input(out)
    assert out.stdout == ""


def test_bad_input_names_the_problem(bad_runs):
    assert "quaternion" in assert_bad_input(bad_runs["non-unit quaternion"])
    assert "position.z" in assert_bad_input(bad_runs["z violation"])
    assert "leg 1" in assert_bad_input(bad_runs["outside workspace"])
    assert "no_such_robot" in assert_bad_input(bad_runs["unknown robot"])


INJECTIONS = {
    "constant": ("l1: 0.40", "l1: \"__import__('os').system('touch PWNED')\""),
    "chain": ("- {type: R, d: l1}", "- {type: R, d: \"__import__('os').system('touch PWNED')\"}"),
    "coupling": ("coupling: [rp, 0, 0]", "coupling: [\"().__class__.__bases__[0].__subclasses__()\", 0, 0]"),
    "yaml tag": ("l1: 0.40", "l1: !!python/object/apply:os.system ['touch PWNED']"),
    "lambda": ("rb: 0.60", "rb: \"(lambda: 0.6)()\""),
}


INJECTION_CASES = [("eval", w) for w in INJECTIONS] + [("generate", "constant")]


@pytest.fixture(scope="module")
def injection_runs(tmp_path_factory):
    """Every injection case run at once, each in its own folder (a created PWNED file would show)."""
    jobs, folders = {}, {}
    text = (REPO / "config" / "robots" / "3RRR.yaml").read_text()
    for command, where in INJECTION_CASES:
        old, new = INJECTIONS[where]
        assert old in text
        folder = tmp_path_factory.mktemp(f"inj_{command}_{where.replace(' ', '_')}")
        path = folder / "3RRR.yaml"
        path.write_text(text.replace(old, new, 1))
        jobs[(command, where)] = ([command, path, "--model-dir", folder / "models"], folder)
        folders[(command, where)] = folder
    return run_many(jobs), folders


@pytest.mark.parametrize("command,where", INJECTION_CASES)
def test_injection_in_definition_is_bad_input(injection_runs, command, where):
    runs, folders = injection_runs
    out, folder = runs[(command, where)], folders[(command, where)]
    line = assert_bad_input(out)
    assert "definition" in line
    assert not (folder / "PWNED").exists() and not (REPO / "PWNED").exists()
    assert not (folder / "models").exists() or not any((folder / "models").iterdir())


def test_definition_with_several_problems_is_one_line(robot_copy):
    path = robot_copy("3RRR", {"mass: 2.5": "mass: -2.5", "coupling_joint: 3": "coupling_joint: 7",
                               "l2: 0.35": "l2: foo"})
    line = assert_bad_input(run("eval", path))
    assert line.count(";") >= 2, line


# --------------------------------------------------------------------------------------- trajectory
@pytest.mark.parametrize("robot,duration,rate,rows", [("3RRR", 0.5, 100, 51), ("delta", 0.105, 100, 11),
                                                      ("6UPS", 0.2, 50, 11)])
def test_trajectory_csv(models, tmp_path, robot, duration, rate, rows):
    model = models[robot]
    csv_path = tmp_path / "efforts.csv"
    out = run("trajectory", robot, "--duration", duration, "--rate", rate, "--out", csv_path)
    assert out.returncode == 0, out.stderr
    with csv_path.open() as f:
        table = list(csv.reader(f))
    header, body = table[0], np.array(table[1:], dtype=float)
    names = model.actuator_names
    assert header == ["t"] + [f"{n}_effort" for n in names] + [f"{n}_position" for n in names]
    assert body.shape == (rows, 1 + 2 * model.dof)
    assert np.allclose(body[:, 0], np.arange(rows) / rate, rtol=0, atol=1e-9)
    # the efforts are the Python API's along the library's trajectory
    tr = smooth_trajectory(model.definition, model.values, duration=duration, rate=rate)
    r = model.inverse_dynamics(tr.position, tr.quaternion, tr.linear_velocity, tr.angular_velocity,
                               tr.linear_acceleration, tr.angular_acceleration)
    assert np.allclose(body[:, 1:1 + model.dof], r.actuator_efforts, rtol=1e-8, atol=1e-8)
    assert np.allclose(body[:, 1 + model.dof:], r.actuator_positions, rtol=1e-8, atol=1e-8)
    # it starts at rest at home: the first row is the static efforts at home (cf. eval)
    home = model.inverse_dynamics(model.home_position, model.home_quaternion)
    assert np.allclose(body[0, 1:1 + model.dof], home.actuator_efforts, rtol=1e-8, atol=1e-8)
    assert np.allclose(body[0, 1 + model.dof:], home.actuator_positions, rtol=1e-8, atol=1e-8)
    # and it moves
    assert np.ptp(body[:, 1 + model.dof:], axis=0).max() > 1e-4


def test_trajectory_table(models):
    out = run("trajectory", "3RRR", "--duration", "0.2", "--rate", "100")
    assert out.returncode == 0, out.stderr
    assert all(n in out.stdout for n in models["3RRR"].actuator_names)
    assert "21 states" in out.stdout


@pytest.mark.parametrize("args", [["--duration", "100000", "--rate", "1000"], ["--rate", "inf"]],
                         ids=["too-many-samples", "inf-rate"])
def test_trajectory_unusable_sampling_is_bad_input(args):
    assert_bad_input(run("trajectory", "3RRR", *args, timeout=60))


@pytest.mark.parametrize("args", [["trajectory", "3RRR", "--duration", "0.01", "--out", "{tmp}/no/such/dir/x.csv"],
                                  ["generate", "3RRR", "--model-dir", "{tmp}/file/models"]],
                         ids=["out", "generate-model-dir"])
def test_unwritable_paths_are_bad_input(tmp_path, args):
    (tmp_path / "file").write_text("a file, not a folder")
    assert_bad_input(run(*[a.format(tmp=tmp_path) for a in args]))


@pytest.mark.parametrize("args", [["eval", "3RRR", "--json"], ["trajectory", "3RRR", "--duration", "0.2"]],
                         ids=["eval", "trajectory"])
def test_closed_stdout_pipe_is_quiet(args):
    """The reader of the output went away (``| head``): not bad input, no error line, exit 0."""
    env = dict(os.environ)
    env.setdefault("PKM_DYNAMICS_CACHE", str(REPO / ".cache" / "models"))
    p = subprocess.Popen([PYTHON, "-m", "pkm_dynamics", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         cwd=REPO, env=env)
    p.stdout.close()           # before the process can write anything (it starts in ~0.5 s)
    try:
        err = p.stderr.read().decode()
        rc = p.wait(timeout=60)
    finally:
        p.stderr.close()
    assert "Traceback" not in err, err
    assert rc == 0 and "error" not in err, (rc, err)
