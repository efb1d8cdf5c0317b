"""`pkm-dynamics export ROBOT --lang c`: the exported C99 library against the Python model.

The library's efforts are compared with ``load_model(...).inverse_dynamics`` (1e-12) along a
stream (trajectory, random states, bad lines) and with the independent Pinocchio reference
(1e-8), for the five robots and a robot outside config/robots. Builds: strict C99, the header in
C++17, CMake into a consumer project (find_package), AddressSanitizer/UBSan over random and bad
input, two pthreads with separate workspaces.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import IKError, OutsideLimitsError, SingularityError, StateError, load_model
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_reference.states import Trajectory, random_state

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
ALL_ROBOTS = ["3RPR", "3RRR", "4PRRR", "6UPS", "delta"]
FAST = ["3RRR"]
TOL = 1e-12
# a structure outside config/robots: 3-RRR actuated at the middle joint, a literal theta offset on
# joint 2, tilted gravity, off-axis CoMs (edits of 3RRR.yaml)
OUTSIDE_EDITS = (("name: 3RRR", "name: RRR_mid"), ("active_joint: 1", "active_joint: 2"),
                 ("{type: R, d: l1}", "{type: R, d: l1, theta: 0.25}"), ("gravity: [0, 0, -9.81]",
                                                                           "gravity: [0.3, -0.2, -9.81]"),
                 ("com: [0.20, 0, 0]", "com: [0.20, 0.01, 0]"), ("com: [0.175, 0, 0]", "com: [0.175, 0, 0.02]"))
# Python exception -> the C statuses it corresponds to (an IKError saying "another assembly mode" is
# OTHER_ASSEMBLY_MODE, see verdict())
STATUS_OF = {IKError: {"IK_NOT_CONVERGED", "OFF_MOTION_SPACE"}, OutsideLimitsError: {"OUTSIDE_JOINT_LIMITS"},
             SingularityError: {"LEG_SINGULAR", "PARALLEL_SINGULAR"},
             StateError: {"NONFINITE_INPUT", "BAD_QUATERNION", "DOF_VIOLATION"}}

pytestmark = pytest.mark.skipif(not shutil.which("gcc"), reason="no C compiler (gcc) on PATH")


def robot_path(robot, tmp_dir):
    if robot == "RRR_mid":
        text = (REPO / "config" / "robots" / "3RRR.yaml").read_text()
        for old, new in OUTSIDE_EDITS:
            assert old in text, old
            text = text.replace(old, new)
        path = Path(tmp_dir) / "RRR_mid.yaml"
        path.write_text(text)
        return path
    if robot == "RPR_plain":    # no named constants at all (empty constants struct in C)
        text = (REPO / "config" / "robots" / "3RPR.yaml").read_text().replace("name: 3RPR", "name: RPR_plain")
        text = re.sub(r"constants:\n(  \w+: [0-9.]+\n)+", "", text)
        text = text.replace("rb*", "0.6*").replace("rp*", "0.15*").replace("[rb, 0, 0]", "[0.6, 0, 0]")
        path = Path(tmp_dir) / "RPR_plain.yaml"
        path.write_text(text)
        return path
    if robot == "4RUU":         # full-frame legs (coupling_euler): artifact/c/pkm_frame.c
        return HERE / "robots" / "full_frame" / "4RUU.yaml"
    if robot.startswith("3RRR_PRR_RPR"):     # asymmetric (a leg's own chain and links): artifact/c/pkm_asym.c
        path = HERE / "robots" / "asymmetric" / "3RRR_PRR_RPR.yaml"
        if robot == "3RRR_PRR_RPR":
            return path
        # _limited: joint 1 of the shared chain (leg 1) and of leg 2's own chain (its carriage) limited
        text = path.read_text().replace("name: asym_3RRR_PRR_RPR", "name: asym_limited")
        for old, new in (("  - {type: R}                         # q1, active", "  - {type: R, limits: [2.2, 2.44]}"),
                         ("      - {type: P, alpha: -pi/2}", "      - {type: P, alpha: -pi/2, limits: [0.15, 0.37]}")):
            assert old in text, old
            text = text.replace(old, new)
        limited = Path(tmp_dir) / "asym_limited.yaml"
        limited.write_text(text)
        return limited
    if robot == "5RRRPR":       # 3T2R (dependent rotation about the tool axis): artifact/c/pkm_torsion.c
        return HERE / "robots" / "t2r" / "5RRRPR.yaml"
    return REPO / "config" / "robots" / f"{robot}.yaml"


class Built:
    """An exported project of one robot, compiled with the strict flags."""

    def __init__(self, robot, root, parameters=2):
        from pkm_dynamics.export import export

        self.root = Path(root)
        self.path = robot_path(robot, self.root)
        self.name = robot
        self.parameters = parameters
        self.dir = export(self.path, "c", self.root / "export", parameters=parameters)
        self.prefix = next((self.dir / "src").glob("pkm_*.c")).stem       # pkm_<the definition's name>
        inc = ["-I", str(self.dir / "include")]
        self.obj = self.root / "lib.o"
        cc(*STRICT, "-O2", *inc, "-c", self.dir / "src" / f"{self.prefix}.c", "-o", self.obj)
        self.eval = self.root / "eval"
        cc(*STRICT, "-O2", *inc, self.dir / "tools" / f"{self.prefix}_eval.c", self.obj, "-lm", "-o", self.eval)
        driver = self.root / "driver.c"
        driver.write_text((HERE / "export_c" / "driver.c").read_text().replace("pkm_X", self.prefix)
                          .replace("PKM_X", self.prefix.upper()))
        self.driver = self.root / "driver"
        cc(*STRICT, "-O2", *inc, driver, self.obj, "-lm", "-lpthread", "-o", self.driver)

    def run(self, exe, args=(), stdin=""):
        proc = subprocess.run([str(exe), *map(str, args)], input=stdin, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout[-500:] + proc.stderr[-500:]
        return proc.stdout.splitlines()


def cc(*args, compiler="gcc"):
    proc = subprocess.run([compiler, *map(str, args)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"{compiler} failed:\n{proc.stderr[-3000:]}"


_BUILT = {}


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    def get(robot, parameters=2):
        if (robot, parameters) not in _BUILT:
            _BUILT[robot, parameters] = Built(robot, tmp_path_factory.mktemp(f"export_{robot}_{parameters}"),
                                              parameters)
        return _BUILT[robot, parameters]
    return get


def stream(model, n_traj=60, n_random=30, seed=3):
    """States along a trajectory, random states, and bad ones (NaN, unreachable, not unit, DOF)."""
    tr = Trajectory(model.values, model.platform_dof, seed=seed)
    rng = np.random.default_rng(seed)
    states = [tr(t) for t in np.linspace(0.0, 2.0, n_traj)]
    states += [random_state(model.values, model.platform_dof, rng) for _ in range(n_random)]
    rows = [np.concatenate([s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"]]) for s in states]
    bad = rows[3].copy(); bad[8] = np.nan; rows.insert(5, bad)
    far = rows[4].copy(); far[:3] += [3.0, -2.0, 1.0]; rows.insert(9, far)
    norm = rows[6].copy(); norm[3:7] *= 1.1; rows.insert(12, norm)
    if model.dof < 6:
        dof = rows[7].copy(); dof[3:7] = [0.6, 0.0, 0.0, 0.8]; rows.insert(15, dof)
    return rows


def good_rows(model, n=20, seed=5):
    """Trajectory states only (all reachable)."""
    tr = Trajectory(model.values, model.platform_dof, seed=seed)
    return [np.concatenate([s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"]])
            for s in (tr(t) for t in np.linspace(0.0, 2.0, n))]


def verdict(exc):
    """The C statuses the Python model's exception ``exc`` corresponds to (a frozenset)."""
    if type(exc) is IKError and "another assembly mode" in str(exc):
        return frozenset({"OTHER_ASSEMBLY_MODE"})
    return frozenset(STATUS_OF[type(exc)])


def python_stream(model, rows, data=None):
    out = []
    for r in rows:
        try:
            res = model.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19], data=data)
            out.append(np.asarray(res.actuator_efforts, float))
        except (IKError, SingularityError, StateError) as exc:
            out.append(verdict(exc))
    return out


def lines_of(rows):
    return "".join(" ".join(f"{x:.17g}" for x in r) + "\n" for r in rows)


def compare(c_lines, expected, where):
    assert len(c_lines) == len(expected), where
    worst, n_ok = 0.0, 0
    for k, (line, exp) in enumerate(zip(c_lines, expected)):
        if isinstance(exp, frozenset):
            assert line.startswith("error ") and line.split()[1] in exp, f"{where} state {k}: {line} (Python: {exp})"
            continue
        got = np.array([float(x) for x in line.split()])
        worst = max(worst, float(np.max(np.abs(got - exp)) / max(1.0, float(np.max(np.abs(exp))))))
        n_ok += 1
    assert worst <= TOL, f"{where}: C and Python differ by {worst:.3g} (relative to max(1, |tau|))"
    return n_ok, worst


def check_eval(built, robot, tmp_path):
    b = built(robot)
    model = load_model(b.path)
    rows = stream(model)
    n_ok, worst = compare(b.run(b.eval, stdin=lines_of(rows)), python_stream(model, rows), f"{robot} eval")
    assert n_ok >= 60
    # independent reference (Pinocchio RNEA per leg, platform Newton-Euler) at a few of the states
    ref = ReferenceModel(model.definition, model.values)
    good = [r for r in rows[:40:8] if np.all(np.isfinite(r))]
    c_lines = b.run(b.eval, stdin=lines_of(good))
    for r, line in zip(good, c_lines):
        want = ref.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19])["actuator_efforts"]
        got = np.array([float(x) for x in line.split()])
        assert np.max(np.abs(got - want)) <= 1e-8 * max(1.0, np.max(np.abs(want))), (robot, line, want)
    print(f"{robot}: {n_ok} states, worst relative difference to the Python model {worst:.3g}")


@pytest.mark.parametrize("robot", FAST)
def test_eval_tool_agrees_with_python_model(built, robot, tmp_path):
    check_eval(built, robot, tmp_path)


@pytest.mark.slow
@pytest.mark.parametrize("robot", [r for r in ALL_ROBOTS if r not in FAST] + ["RRR_mid", "RPR_plain"])
def test_eval_tool_agrees_with_python_model_all(built, robot, tmp_path):
    check_eval(built, robot, tmp_path)


def test_header_compiles_as_cpp17_and_links(built, tmp_path):
    b = built("3RRR")
    src = tmp_path / "consumer.cpp"
    src.write_text(f"""#include "{b.prefix}.h"
#include <cstdio>
int main() {{
    {b.prefix}_values v; {b.prefix}_workspace ws; {b.prefix}_result r; {b.prefix}_state s = {{}};
    const char *names[] = {b.prefix.upper()}_ACTUATOR_NAMES;
    {b.prefix}_default_values(&v);
    if ({b.prefix}_workspace_init(&ws, &v) != {b.prefix.upper()}_OK) return 1;
    s.quaternion[3] = 1.0;
    {b.prefix}_status st = {b.prefix}_inverse_dynamics(&v, &ws, &s, &r);
    std::printf("%s %s %.17g\\n", names[0], {b.prefix}_status_name(st), r.actuator_efforts[0]);
    return st == {b.prefix.upper()}_OK ? 0 : 1;
}}
""")
    exe = tmp_path / "consumer"
    cc("-std=c++17", "-Wall", "-Wextra", "-Werror", "-pedantic", "-I", b.dir / "include", src, b.obj, "-lm",
       "-o", exe, compiler="g++")
    out = b.run(exe)
    model = load_model(b.path)
    want = model.inverse_dynamics(model.home_position, [0, 0, 0, 1]).actuator_efforts[0]
    name, status, value = out[0].split()
    assert (name, status) == (model.actuator_names[0], "OK") and abs(float(value) - want) <= TOL * max(1, abs(want))


@pytest.mark.parametrize("form", [2, 1])
def test_default_values_are_the_runtime_parameter_vector_and_setters_match(built, form):
    b = built("3RRR", form)
    model = load_model(b.path, parameters=form)
    params = model.info["parameters"]
    from pkm_dynamics.definition.parameters import parameter_values, parameter_vector
    want = np.array(parameter_vector(params, parameter_values(model.definition, model.values)))
    default, updated, status = b.run(b.driver, ["params"])
    assert np.array_equal(np.array([float(x) for x in default.split()]), want)       # bit for bit
    assert status == "0" and np.allclose([float(x) for x in updated.split()], want, rtol=1e-15, atol=1e-15)
    rows = good_rows(model, 30)
    # another dimensioning through the constants' expressions (chain d, base and coupling points)
    consts = {"l1": 0.42, "rb": 0.58, "rp": 0.16}
    names = list(model.definition.constants)
    args = [x for k, v in consts.items() for x in (names.index(k), repr(v))]
    compare(b.run(b.driver, ["constants", *args], lines_of(rows)),
            python_stream(model.with_values(constants=consts), rows), "set_constant")
    payload = (1.5, [0.01, -0.02, 0.05], [0.01, 0.012, 0.02, 0.001, 0.0, 0.002])
    compare(b.run(b.driver, ["payload", payload[0], *payload[1], *payload[2]], lines_of(rows)),
            python_stream(model.with_payload(*payload), rows), "set_payload")
    gravity = [1.2, -2.5, -9.1]     # not along the legs' base z axes: R_A^T g != R_A g
    compare(b.run(b.driver, ["gravity", *gravity], lines_of(rows)),
            python_stream(model.with_values(gravity=gravity), rows), "set_gravity")


@pytest.mark.parametrize("robot", ["3RRR", "4RUU"])
def test_dynamics_terms_regressor_jacobian_match(built, robot):
    b = built(robot)
    model = load_model(b.path)
    rows = good_rows(model, 12)
    out = b.run(b.driver, ["terms"], lines_of(rows))
    n = model.dof
    p = model.dynamics_parameters()
    for k, r in enumerate(rows):
        terms, y, jac = (np.array([float(x) for x in line.split()]) for line in out[3 * k:3 * k + 3])
        m, c, g = model.dynamics_terms(r[:3], r[3:7], r[7:10], r[10:13])
        assert np.allclose(terms, np.concatenate([m.ravel(), c, g]), rtol=0, atol=1e-12)
        yp, _ = model.regressor(*(r[i:j] for i, j in ((0, 3), (3, 7), (7, 10), (10, 13), (13, 16), (16, 19))))
        assert np.allclose(y, yp.ravel(), rtol=0, atol=1e-12)
        res = model.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19])
        assert np.allclose(jac.reshape(n, n), res.inverse_jacobian, rtol=0, atol=1e-12)
        # independent of the code under test: τ_s = Y p and τ_s = M s̈ + c + g
        assert np.allclose(y.reshape(n, -1) @ p, res.platform_wrench, atol=1e-10)
        sdd = np.concatenate([r[13:16], r[16:19]])[[("x", "y", "z", "rx", "ry", "rz").index(a)
                                                       for a in model.platform_dof]]
        assert np.allclose(terms[:n * n].reshape(n, n) @ sdd + terms[n * n:n * n + n] + terms[n * n + n:],
                           res.platform_wrench, atol=1e-10)


def test_full_frame_legs_agree_with_the_library_and_the_reference(built, tmp_path):
    """4-RUU (full-frame legs): the strict-C99 export's eval tool against the Python model (its C
    library) and the Pinocchio reference; then after values_update (the home IK in C from the
    exported full start), with other gravity and with another rod length (set_constant: home
    solved again)."""
    check_eval(built, "4RUU", tmp_path)
    check_value_setters(built("4RUU"), "l2", 0.305)


def check_value_setters(b, constant, value):
    """The exported library's efforts along a trajectory after values_update (the home IK in C), with
    other gravity and with another value of ``constant`` (home solved again): the Python model's."""
    model = load_model(b.path)
    rows = good_rows(model, 12)
    compare(b.run(b.driver, ["update"], lines_of(rows)), python_stream(model, rows), f"{b.name} after values_update")
    gravity = [1.2, -2.5, -9.1]
    compare(b.run(b.driver, ["gravity", *gravity], lines_of(rows)),
            python_stream(model.with_values(gravity=gravity), rows), f"{b.name} set_gravity")
    index = list(model.definition.constants).index(constant)
    compare(b.run(b.driver, ["constants", index, value], lines_of(rows)),
            python_stream(model.with_values(constants={constant: value}), rows), f"{b.name} set_constant {constant}")


def test_two_threads_with_separate_workspaces_are_bit_identical(built):
    b = built("3RRR")
    rows = [r for r in stream(load_model(b.path), 200, 50)]
    out = b.run(b.driver, ["threads", 20], lines_of(rows))
    assert out[0].startswith("identical ")


def sanitizer_run(built, robot, tmp_path):
    b = built(robot)
    flags = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g", "-O1"]
    exe = tmp_path / "driver_asan"
    cc(*STRICT, *flags, "-I", b.dir / "include", b.root / "driver.c", b.dir / "src" / f"{b.prefix}.c", "-lm",
       "-lpthread", "-o", exe)
    rows = stream(load_model(b.path), 30, 30)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0", UBSAN_OPTIONS="print_stacktrace=1")
    proc = subprocess.run([str(exe), "fuzz", "3000"], input=lines_of(rows), capture_output=True, text=True,
                          timeout=600, env=env)
    assert proc.returncode == 0 and "runtime error" not in proc.stderr, proc.stdout[-800:] + proc.stderr[-2000:]
    counts = dict(line.split() for line in proc.stdout.splitlines()[:14])
    # every failure class is reached, every call returned a status
    for status in ("OK", "NONFINITE_INPUT", "BAD_QUATERNION", "INVALID_ARGUMENT", "INVALID_VALUES", "NOT_INITIALISED"):
        assert int(counts[status]) > 0, (status, counts)
    # unreachable poses: no convergence, or (6UPS stroke limits) a leg joint outside its limits
    assert int(counts["IK_NOT_CONVERGED"]) + int(counts["OUTSIDE_JOINT_LIMITS"]) > 0, counts
    assert proc.stdout.splitlines()[14] == "unknown status"
    # the eval tool's line parser under the sanitizers: garbage, overlong, short, long, binary lines
    tool = tmp_path / "eval_asan"
    cc(*STRICT, *flags, "-I", b.dir / "include", b.dir / "tools" / f"{b.prefix}_eval.c", b.dir / "src" / f"{b.prefix}.c",
       "-lm", "-o", tool)
    good = lines_of(rows[:3])
    garbage = ["", "1 2 3", " ".join(["1"] * 25), "x" * 10000, "1e999 " * 19, "\x00\x01 abc",
               "0 0 0 0 0 0 1 " + "nan " * 12, "-" * 5000 + " 1"]
    text = good + "\n".join(garbage) + "\n" + good
    proc = subprocess.run([str(tool)], input=text, capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0 and "runtime error" not in proc.stderr, proc.stderr[-2000:]
    out = proc.stdout.splitlines()
    assert len(out) == 6 + len(garbage) and all(ln.startswith("error ") for ln in out[3:-3]), out
    assert not any(ln.startswith("error") for ln in out[:3] + out[-3:])     # the stream goes on after garbage


def test_sanitizers_clean_over_random_and_bad_input(built, tmp_path):
    sanitizer_run(built, "3RRR", tmp_path)


@pytest.mark.slow
def test_sanitizers_clean_6ups(built, tmp_path):
    sanitizer_run(built, "6UPS", tmp_path)


@pytest.mark.slow
def test_cmake_package_into_consumer_project(built, tmp_path):
    if not shutil.which("cmake"):
        pytest.skip("cmake not on PATH")
    b = built("3RRR")
    prefix_dir, build = tmp_path / "install", tmp_path / "build"
    run = [["cmake", "-S", b.dir, "-B", build, "-DCMAKE_BUILD_TYPE=Release", "-DCMAKE_C_FLAGS=" + " ".join(STRICT[1:])],
           ["cmake", "--build", build], ["cmake", "--install", build, "--prefix", prefix_dir]]
    consumer = tmp_path / "consumer"
    consumer.mkdir()
    (consumer / "CMakeLists.txt").write_text(f"""cmake_minimum_required(VERSION 3.16)
project(consumer LANGUAGES C)
find_package({b.prefix} REQUIRED)
add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE {b.prefix}::{b.prefix})
""")
    (consumer / "main.c").write_text(f"""#include "{b.prefix}.h"
#include <stdio.h>
int main(void) {{
    {b.prefix}_values v; {b.prefix}_workspace ws; {b.prefix}_result r; {b.prefix}_state s = {{{{0}}}};
    {b.prefix}_default_values(&v);
    s.quaternion[3] = 1.0;
    if ({b.prefix}_workspace_init(&ws, &v) || {b.prefix}_inverse_dynamics(&v, &ws, &s, &r)) return 1;
    printf("%.17g\\n", r.actuator_efforts[0]);
    return 0;
}}
""")
    run += [["cmake", "-S", consumer, "-B", consumer / "build", f"-DCMAKE_PREFIX_PATH={prefix_dir}"],
            ["cmake", "--build", consumer / "build"]]
    for cmd in run:
        proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, timeout=600)
        assert proc.returncode == 0, f"{cmd}: {proc.stdout[-1500:]}{proc.stderr[-1500:]}"
    got = float(b.run(consumer / "build" / "consumer")[0])
    model = load_model(b.path)
    assert abs(got - model.inverse_dynamics(model.home_position, [0, 0, 0, 1]).actuator_efforts[0]) <= 1e-12
    tool = b.run(prefix_dir / "bin" / f"{b.prefix}_eval", stdin="0 0 0 0 0 0 1 0 0 0 0 0 0 0 0 0 0 0 0\n")
    assert abs(float(tool[0].split()[0]) - got) <= 1e-15


def test_export_is_deterministic_and_cli_errors_are_one_line(built, tmp_path):
    from pkm_dynamics.export import export

    b = built("3RRR")
    again = export(b.path, "c", tmp_path / "again")
    for f in b.dir.rglob("*"):
        if f.is_file():
            assert (again / f.relative_to(b.dir)).read_bytes() == f.read_bytes(), f
    env = dict(os.environ, PYTHONPATH=str(REPO))
    for args, needle in ((["nosuchrobot", "--lang", "c", "--out", str(tmp_path / "x")], "unknown robot"),
                         (["3RRR", "--lang", "fortran", "--out", str(tmp_path / "x")], "invalid choice")):
        proc = subprocess.run([sys.executable, "-m", "pkm_dynamics", "export", *args], capture_output=True,
                              text=True, timeout=120, env=env)
        assert proc.returncode == 2 and needle in proc.stderr and proc.stderr.count("\n") == 1, proc.stderr
        assert len(proc.stderr) <= 500 and "Traceback" not in proc.stderr


def test_one_evaluator_text_in_the_artifact_and_the_export(built):
    """The artifact's model_functions.c (run by native.py) and the export hold the same kernel, once."""
    from pkm_dynamics.artifact import c_kernel

    b = built("3RRR")
    model = load_model(b.path)
    artifact = (Path(model.model_path) / "model_functions.c").read_text()
    exported = (b.dir / "src" / f"{b.prefix}.c").read_text()
    for text in (artifact, exported):
        assert text.count(c_kernel.KERNEL) == 1 and text.count("pkm_core_leg_newton(int") == 1
        assert c_kernel.layout_defines(model.definition) in text
    assert "int pkm_evaluate(" in artifact and "int pkm_evaluate(" not in exported    # ABI only in the artifact


def limit_rows(model):
    """Poses of the 6UPS along z and x from home: inside and outside the stroke limits [0.45, 0.80] m."""
    rows = []
    for axis, span in ((2, 0.45), (0, 0.35)):
        for d in np.linspace(-span, span, 19):
            pos = np.array(model.home_position, float)
            pos[axis] += d
            rows.append(np.concatenate([pos, [0, 0, 0, 1], [0.01, -0.02, 0.03, 0.1, -0.1, 0.05], np.zeros(6)]))
    return rows


def test_limits_give_the_python_verdicts(built):
    """6UPS stroke limits: the eval tool and the driver after values_update (home IK in C) say
    OUTSIDE_JOINT_LIMITS exactly where the Python model raises OutsideLimitsError."""
    b = built("6UPS")
    model = load_model(b.path, backend="python")     # the NumPy evaluator: independent of the C kernel
    rows = limit_rows(model)
    want = python_stream(model, rows)
    kinds = [w if isinstance(w, frozenset) else "ok" for w in want]
    assert kinds.count(frozenset({"OUTSIDE_JOINT_LIMITS"})) >= 6 and kinds.count("ok") >= 6, kinds
    compare(b.run(b.eval, stdin=lines_of(rows)), want, "6UPS limits eval")
    compare(b.run(b.driver, ["update"], lines_of(rows)), want, "6UPS limits after values_update")


def test_assembly_mode_gives_the_python_verdicts(built):
    """A delta sequence (home, a far pose, home) and a warm start poisoned with another branch of
    leg 1 (found by test_assembly_mode's own forward kinematics): the C library stays in the
    assembly mode of ik_seed as the Python model does."""
    sys.path.insert(0, str(HERE))
    from test_assembly_mode import FAR, other_branches_at_home

    b = built("delta")
    model = load_model(b.path, backend="python")     # the NumPy evaluator: independent of the C kernel
    home = np.concatenate([model.home_position, model.home_quaternion, np.zeros(12)])
    far = home.copy()
    far[:3] = FAR
    rows = [home, far, home, far, home] + good_rows(model, 10)
    compare(b.run(b.eval, stdin=lines_of(rows)), python_stream(model, rows), "delta far/home eval")
    others, _ = other_branches_at_home(model, 0)
    assert others
    for wrong in others:
        data = model.create_data()
        data.q = [wrong] + data.q[1:]
        want = python_stream(model, [home, far, home], data=data)
        got = b.run(b.driver, ["poison", *[repr(float(x)) for x in wrong]], lines_of([home, far, home]))
        compare(got, want, f"delta poisoned with {wrong}")


@pytest.mark.slow
def test_pinocchio_peer_agrees_with_the_c_library(tmp_path):
    """bench/pinocchio_peer (C++ Pinocchio: Newton IK, rnea per leg, platform Newton-Euler) vs the library."""
    if not shutil.which("g++"):
        pytest.skip("no C++ compiler")
    sys.path.insert(0, str(REPO / "bench"))
    import bench_c

    peer = tmp_path / "peer"
    subprocess.run([str(REPO / "bench" / "pinocchio_peer" / "build.sh"), str(peer), sys.executable], check=True,
                   timeout=1200)
    for robot in ("6UPS", "3RRR"):
        model = load_model(robot)
        exe = bench_c.build_ours(robot, tmp_path)
        text, n = bench_c.states_text(model, 0.5)
        ours = np.array([[float(x) for x in ln.split()] for ln in bench_c.run([str(exe), "single", "1"], text)
                         .splitlines()[:-1]])
        theirs = np.array([[float(x) for x in ln.split()] for ln in bench_c.run(
            [str(peer), "1"], bench_c.peer_robot_text(model) + text).splitlines()[:-1]])
        assert ours.shape == theirs.shape == (n, model.dof)
        assert np.max(np.abs(ours - theirs)) <= 1e-10 * max(1.0, np.max(np.abs(ours))), robot


def test_mjcf_is_dispatched_to_the_sim_exporter(tmp_path, monkeypatch):
    """--lang mjcf calls pkm_dynamics.export.mjcf.export_mjcf(definition, values, out_dir) (the sim helper's)."""
    import types

    from pkm_dynamics.export import ExportError, export

    calls = []
    fake = types.ModuleType("pkm_dynamics.export.mjcf")
    fake.export_mjcf = lambda definition, values, out_dir: calls.append((definition.name, out_dir)) or out_dir
    monkeypatch.setitem(sys.modules, "pkm_dynamics.export.mjcf", fake)
    assert export("3RRR", "mjcf", tmp_path) == tmp_path and calls == [("3RRR", tmp_path)]
    monkeypatch.setitem(sys.modules, "pkm_dynamics.export.mjcf", None)      # not installed: a clear error
    with pytest.raises(ExportError, match="export_mjcf"):
        export("3RRR", "mjcf", tmp_path)


@pytest.mark.parametrize("robot", FAST + ["6UPS"])
def test_forward_dynamics_inverts_the_validated_inverse_model(built, robot):
    """Forward dynamics exists in the C library too. The accelerations it returns under
    efforts τ_a and an external wrench must make the (Pinocchio-checked) Python inverse model need
    exactly τ_s = J_s^qaᵀ τ_a + w_ext, and equal the Python forward dynamics."""
    b = built(robot)
    model = load_model(b.path)
    rows = good_rows(model, 10)
    free = [("x", "y", "z", "rx", "ry", "rz").index(a) for a in model.platform_dof]
    w6 = np.zeros(6)
    w6[free] = np.linspace(0.7, -1.3, len(free))
    out = b.run(b.driver, ["forward", *w6[free]], lines_of(rows))
    assert len(out) == 2 * len(rows) and not any(line.startswith("error") for line in out), out[:4]
    for k, r in enumerate(rows):
        tau = np.array(out[2 * k].split(), float)
        acc = np.zeros(6)
        acc[free] = np.array(out[2 * k + 1].split(), float)
        res = model.inverse_dynamics(r[:3], r[3:7], r[7:10], r[10:13], acc[:3], acc[3:])
        need = res.inverse_jacobian.T @ tau + w6[free]
        assert np.allclose(res.platform_wrench, need, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(need).max()))
        fd = model.forward_dynamics(r[:3], r[3:7], r[7:10], r[10:13], tau, external_wrench=w6)
        py = np.concatenate([fd.linear_acceleration, fd.angular_acceleration])
        assert np.allclose(py, acc, rtol=1e-9, atol=1e-9 * max(1.0, np.abs(acc).max()))
