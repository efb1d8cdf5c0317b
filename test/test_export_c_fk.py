"""Forward kinematics of the exported C library (``pkm_<name>_forward_kinematics``): FK(IK(x)) = x on
random states, agreement with the NumPy forward kinematics (runtime/forward_kinematics.py, the
same actuator positions), the home assembly mode, unreachable and bad input; compiled as strict
C99 (-std=c99 -pedantic -Wall -Wextra -Werror). A test robot outside config/robots fast, 6UPS,
delta (spatial rotations, another DOF set) and the full-frame 4-RUU slow."""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.core.rotations import quaternion_to_matrix
from pkm_dynamics.export import export
from pkm_dynamics.kinematics.trajectory import random_states

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]

pytestmark = pytest.mark.skipif(not shutil.which("gcc"), reason="no C compiler (gcc) on PATH")


def build(robot_path, folder):
    """The exported project of ``robot_path`` and its FK driver, compiled with the strict flags."""
    model = load_model(robot_path)
    out = export(robot_path, "c", folder / "export")
    name = f"pkm_{model.name}"
    driver = folder / "fk_driver.c"
    driver.write_text((HERE / "export_c" / "fk_driver.c").read_text().replace("pkm_X", name)
                      .replace("PKM_X", name.upper()))
    exe = folder / "fk_driver"
    proc = subprocess.run(["gcc", *STRICT, "-O0", "-I", str(out / "include"), str(out / "src" / f"{name}.c"),
                           str(driver), "-lm", "-o", str(exe)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return model, exe


def run(exe, rows, *args):
    text = "".join(" ".join(repr(float(x)) for x in row) + "\n" for row in rows)
    proc = subprocess.run([str(exe), *args], input=text, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-500:] + proc.stderr[-500:]
    return proc.stdout.splitlines()


def poses(lines):
    out = []
    for line in lines:
        assert line.startswith("OK "), line
        numbers = [float(x) for x in line.split()[2:]]
        out.append((np.array(numbers[:3]), np.array(numbers[3:])))
    return out


def check_round_trip(robot_path, folder, n=12):
    model, exe = build(robot_path, folder)
    s = random_states(model.definition, model.values, n=n, rng=np.random.default_rng(8))
    r = model.inverse_dynamics(*s.arrays())
    got = poses(run(exe, r.actuator_positions))
    for k, (pos, quat) in enumerate(got):
        assert np.abs(pos - s.position[k]).max() < 1e-9, (k, pos, s.position[k])
        assert np.abs(quaternion_to_matrix(quat) - quaternion_to_matrix(s.quaternion[k])).max() < 1e-9, k
        np_pos, np_quat, _ = model.forward_kinematics(r.actuator_positions[k])
        assert np.abs(pos - np_pos).max() < 1e-10 and np.abs(quat - np_quat).max() < 1e-10, k
    return model, exe, r


def test_c_forward_kinematics_of_ik_is_the_pose(tmp_path):
    model, exe, r = check_round_trip(REPO / "test" / "robots" / "3PRR.yaml", tmp_path)
    q = r.actuator_positions
    flipped = run(exe, q[:2], "flip")           # the home mode's sign flipped: every solution is refused
    assert flipped == ["error FK_OTHER_ASSEMBLY_MODE"] * 2
    far = run(exe, [q[0] + 5.0, [np.nan] * model.dof, q[1]])
    assert far[0].startswith("error ") and far[0] != "error OK"
    assert far[1] == "error NONFINITE_INPUT" and far[2].startswith("OK ")
    assert run(exe, [], "bad") == ["INVALID_ARGUMENT"] * 3 + ["NONFINITE_INPUT", "INVALID_ARGUMENT"]


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["config/robots/6UPS", "config/robots/delta", "test/robots/full_frame/4RUU"])
def test_c_forward_kinematics_spatial_robots(robot, tmp_path):
    check_round_trip(REPO / f"{robot}.yaml", tmp_path)


@pytest.mark.slow
def test_c_forward_kinematics_of_a_robot_singular_at_home(tmp_path):
    """3RRR actuated at the middle joint is singular at home: the export still builds, its
    values.home_mode_sign is 0 and forward kinematics refuses with PARALLEL_SINGULAR."""
    text = (REPO / "config" / "robots" / "3RRR.yaml").read_text()
    assert "active_joint: 1" in text
    path = tmp_path / "RRR_mid_fk.yaml"
    path.write_text(text.replace("name: 3RRR", "name: RRR_mid_fk").replace("active_joint: 1", "active_joint: 2"))
    model, exe = build(path, tmp_path)
    assert run(exe, [[0.1] * model.dof]) == ["error PARALLEL_SINGULAR"]
