"""`pkm-dynamics export ROBOT --lang c` of robots with actuation redundancy (test/robots/redundant/).

The exported library, compiled with the strict flags, against the NumPy evaluator (backend
"python", 1e-12) along a stream with weights and a null-space preload per state: every actuator's
effort, position, velocity, acceleration, J_s^qa, and forward dynamics under the efforts (which must
give back the state's accelerations). Against the independent Pinocchio reference: J_s^qaᵀ τ_a = τ_s
(RNEA on the legs), the exported J_s^qa equals finite differences of the reference's leg IK, and
W (τ_a − p) lies in the range of J_s^qa (the weighted optimum). The 4-RRR is fast; the 7-UPS (two
actuators in one leg, weights in the definition) is slow.
"""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.export import export
from pkm_reference.pinocchio_reference import AXES, ReferenceModel
from pkm_reference.states import Trajectory, random_state
from test_export_c import STRICT, cc
from test_redundancy import fd_actuator_jacobian

HERE = Path(__file__).resolve().parent
ROBOTS = HERE / "robots" / "redundant"
TOL = 1e-12

pytestmark = pytest.mark.skipif(not shutil.which("gcc"), reason="no C compiler (gcc) on PATH")


class Built:
    """The exported project of one redundant robot: library, eval tool and the redundancy driver."""

    def __init__(self, path, root, flags=("-O2",)):
        self.root = Path(root)
        self.dir = export(path, "c", self.root / "export")
        self.prefix = next((self.dir / "src").glob("pkm_*.c")).stem
        self.model = load_model(path, backend="python")
        inc = ["-I", str(self.dir / "include")]
        obj = self.root / "lib.o"
        cc(*STRICT, *flags, *inc, "-c", self.dir / "src" / f"{self.prefix}.c", "-o", obj)
        self.eval = self.root / "eval"
        cc(*STRICT, *flags, *inc, self.dir / "tools" / f"{self.prefix}_eval.c", obj, "-lm", "-o", self.eval)
        driver = self.root / "driver.c"
        driver.write_text((HERE / "export_c" / "redundant_driver.c").read_text().replace("pkm_X", self.prefix)
                          .replace("PKM_X", self.prefix.upper()))
        self.driver = self.root / "driver"
        cc(*STRICT, *flags, *inc, driver, obj, "-lm", "-o", self.driver)

    def run(self, exe, args=(), stdin=""):
        proc = subprocess.run([str(exe), *args], input=stdin, capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stdout[-500:] + proc.stderr[-500:]
        return proc.stdout.splitlines()


@pytest.fixture(scope="module")
def planar(tmp_path_factory):
    return Built(ROBOTS / "4RRR.yaml", tmp_path_factory.mktemp("export_4RRR"))


def _states(model, n_traj, n_random, seed):
    tr = Trajectory(model.values, model.platform_dof, seed=seed)
    rng = np.random.default_rng(seed)
    states = [tr(t) for t in np.linspace(0.0, 2.0, n_traj)]
    return states + [random_state(model.values, model.platform_dof, rng) for _ in range(n_random)]


def _row(s):
    return np.concatenate([s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"]])


def _args(r):
    return r[:3], r[3:7], r[7:10], r[10:13], r[13:16], r[16:19]


def _close(got, want, what):
    scale = max(1.0, float(np.max(np.abs(want))))
    assert np.max(np.abs(np.asarray(got) - want)) <= TOL * scale, (what, got, want)


def check_stream(b, n_traj=12, n_random=6, seed=11):
    """The driver's stream against the NumPy evaluator (same order, one warm start each)."""
    model, n_a, n = b.model, b.model.n_actuators, b.model.dof
    rng = np.random.default_rng(seed)
    states = _states(model, n_traj, n_random, seed)
    rows = [_row(s) for s in states]
    loads = [(rng.uniform(-20.0, 20.0, n_a), rng.uniform(0.5, 3.0, n_a)) for _ in rows]
    stdin = "".join(" ".join(f"{x:.17g}" for x in np.concatenate([r, p, w])) + "\n" for r, (p, w) in zip(rows, loads))
    lines = b.run(b.driver, ["stream"], stdin)
    assert len(lines) == len(rows)
    data, twist = model.create_data(), [AXES.index(c) for c in model.platform_dof]
    for k, (line, r, (p, w)) in enumerate(zip(lines, rows, loads)):
        assert line.startswith("ok |"), f"state {k}: {line}"
        g = [np.array([float(x) for x in part.split()]) for part in line.split(" | ")[1:]]
        plain = model.inverse_dynamics(*_args(r), weights=w, data=data)
        want = model.inverse_dynamics(*_args(r), weights=w, preload=p, data=data)
        _close(g[0], plain.actuator_efforts, "tau_a")
        _close(g[1], want.actuator_efforts, "tau_a with preload")
        _close(g[2], want.platform_wrench, "tau_s")
        _close(g[3].reshape(n_a, n), want.inverse_jacobian, "J of the result")
        for got, name in zip(g[4:7], ("actuator_positions", "actuator_velocities", "actuator_accelerations")):
            assert got.shape == (n_a,)
            _close(got, getattr(want, name), name)
        _close(g[7].reshape(n_a, n), want.inverse_jacobian, "pkm_X_inverse_jacobian")
        # forward dynamics under the efforts gives back the state's accelerations [a; dw] (free rows)
        accel = np.concatenate([r[13:16], r[16:19]])[twist]
        assert np.max(np.abs(g[8] - accel)) <= 1e-9 * max(1.0, np.abs(accel).max())
    # the eval tool: every actuator, the definition's weights, no preload
    eval_lines = b.run(b.eval, stdin="".join(" ".join(f"{x:.17g}" for x in r) + "\n" for r in rows))
    data = model.create_data()
    for line, r in zip(eval_lines, rows):
        want = model.inverse_dynamics(*_args(r), data=data).actuator_efforts
        _close(np.array([float(x) for x in line.split()]), want, "eval tool")
    return states, loads, lines


def check_reference(b, states, loads, lines, n=2, fd=1e-9):
    """The exported efforts and J_s^qa against the Pinocchio reference at the first n states; ``fd``:
    how closely J_s^qaᵀ τ_a with the finite-difference J_s^qa must give τ_s (what the FD resolves)."""
    model = b.model
    ref = ReferenceModel(model.definition, model.values)
    actives = [[j - 1 for j in leg.active_joints] for leg in model.definition.legs]
    for s, (p, w), line in list(zip(states, loads, lines))[:n]:
        g = [np.array([float(x) for x in part.split()]) for part in line.split(" | ")[1:]]
        tau_s = ref.inverse_dynamics(*_args(_row(s)))["platform_wrench"]
        jac = fd_actuator_jacobian(ref, actives, s)
        tau_a = g[1]
        assert np.max(np.abs(jac.T @ tau_a - tau_s)) <= fd * np.abs(tau_s).max()       # J^T tau_a = tau_s
        assert np.max(np.abs(g[3].reshape(jac.shape) - jac)) <= 1e-7 * np.abs(jac).max()
        x = w * (tau_a - p)                                     # KKT: W (tau_a - p) in range(J)
        assert np.max(np.abs(x - jac @ np.linalg.lstsq(jac, x, rcond=None)[0])) <= 1e-8 * np.abs(x).max()


def test_planar_export_against_numpy_and_reference(planar):
    states, loads, lines = check_stream(planar)
    check_reference(planar, states, loads, lines)


def test_planar_export_refuses_bad_preload_and_weights(planar):
    s = _row(_states(planar.model, 1, 0, 3)[0])
    lines = planar.run(planar.driver, ["errors"], " ".join(f"{x:.17g}" for x in s) + "\n")
    assert lines == ["nan_preload NONFINITE_INPUT 1", "null_result INVALID_ARGUMENT 1", "zero_weight INVALID_VALUES 1",
                     "negative_weight INVALID_VALUES 1", "nan_weight INVALID_VALUES 1",
                     "null_weights INVALID_ARGUMENT 1", "edited_weight INVALID_VALUES 1",
                     "nan_effort NONFINITE_INPUT 1", "good_weights OK 1"]


def test_planar_export_api_and_defaults(planar):
    p, model = planar.prefix, planar.model
    header = (planar.dir / "include" / f"{p}.h").read_text()
    source = (planar.dir / "src" / f"{p}.c").read_text()
    big = p.upper()
    assert f"#define {big}_N_ACTUATORS 4\n" in header and f"#define {big}_DOF 3\n" in header
    assert f"double inverse_jacobian[{big}_N_ACTUATORS][{big}_DOF];" in header
    assert f"{p}_inverse_dynamics_preload(" in header and f"{p}_set_actuator_weights(" in header
    # no forward kinematics: over-determined by the actuators, no assembly-mode sign
    assert f"{p}_forward_kinematics" not in header + source
    weights = ", ".join(repr(float(w)) for w in model.actuator_weights)
    assert f"{{{weights}}}\n    }};" in source                  # the defaults' last field: the definition's W
    readme = (planar.dir / "README.md").read_text()
    assert "## Actuation redundancy" in readme and "forward_kinematics" not in readme
    if shutil.which("g++"):         # the header as C++17 (a ros2_control controller includes it)
        cc("-std=c++17", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", "-x", "c++", planar.dir / "include" / f"{p}.h",
           compiler="g++")


@pytest.mark.slow
def test_planar_export_under_address_and_undefined_behaviour_sanitizers(tmp_path):
    """The adapted buffers (NA x DOF Jacobians, NA efforts) under ASan/UBSan: the stream and the refusals."""
    b = Built(ROBOTS / "4RRR.yaml", tmp_path, flags=("-g", "-O1", "-fsanitize=address,undefined",
                                                     "-fno-sanitize-recover=all"))
    check_stream(b, n_traj=6, n_random=4)
    s = _row(_states(b.model, 1, 0, 3)[0])
    assert b.run(b.driver, ["errors"], " ".join(f"{x:.17g}" for x in s) + "\n")[-1] == "good_weights OK 1"


@pytest.mark.slow
def test_spatial_export_against_numpy_and_reference(tmp_path):
    """7-UPS: leg 7 actuates two joints (ACTLEG), its weights come from the definition."""
    b = Built(ROBOTS / "7UPS.yaml", tmp_path)
    assert b.model.n_actuators == 8 and len(set(b.model.actuator_weights)) > 1
    states, loads, lines = check_stream(b, n_traj=6, n_random=3)
    check_reference(b, states, loads, lines, n=1)
