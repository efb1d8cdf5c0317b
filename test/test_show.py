"""`pkm-dynamics show`: PNG at a pose, GIF along the trajectory, clear errors."""
import subprocess
import sys

import numpy as np
import pytest

from pkm_dynamics.kinematics import leg_frames
from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.viz.show import robot_geometry, show_pose

Image = pytest.importorskip("PIL.Image")

TAB_RED = np.array([214, 39, 40])


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "pkm_dynamics", *args], capture_output=True, text=True,
                          timeout=300)


def _red_pixels(img):
    a = np.asarray(img.convert("RGB"), dtype=int)
    return int((np.abs(a - TAB_RED).sum(axis=2) < 60).sum())


def test_png_at_a_pose(tmp_path):
    out = tmp_path / "robot.png"
    from pkm_dynamics.cli.main import main
    assert main(["show", "6UPS", "--pose-euler", "0.02", "0.01", "0.61", "0.05", "-0.03", "0.1",
                 "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    img = Image.open(out)
    img.verify()
    img = Image.open(out)
    assert img.size[0] >= 600 and img.size[1] >= 600
    colours = len(np.unique(np.asarray(img.convert("RGB")).reshape(-1, 3), axis=0))
    assert colours > 100, colours                  # a drawing, not an empty canvas
    assert _red_pixels(img) > 500                  # the six actuators are highlighted


def test_geometry_puts_every_leg_on_the_platform():
    """What is drawn: each leg's polyline ends at its coupling point on the platform and starts at
    its base frame; the numeric IK matches at the definition's home."""
    d = load_definition(resolve_robot("delta"))
    v = d.values()
    pos = v.home_position + np.array([0.02, -0.03, 0.04])
    g = robot_geometry(d, v, pos, v.home_rotation)
    for i, (pts, leg) in enumerate(zip(g["legs"], v.legs)):
        np.testing.assert_allclose(pts[0], leg.base_position, atol=1e-12)
        np.testing.assert_allclose(pts[-1], pos + v.home_rotation @ leg.coupling, atol=1e-10)
        np.testing.assert_allclose(pts[-1], g["coupling"][i], atol=1e-10)
    actuated = [j for j in g["joints"] if j[3]]
    assert len(actuated) == len(v.legs)


def test_gif_along_the_trajectory(tmp_path):
    out = tmp_path / "robot.gif"
    res = _cli("show", "3RPR", "--trajectory", "--frames", "6", "--out", str(out))   # the real CLI
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == f"3RPR: 6 frames -> {out}"
    img = Image.open(out)
    assert img.format == "GIF" and img.n_frames == 6
    frames = []
    for k in (0, 3):
        img.seek(k)
        frames.append(np.asarray(img.convert("RGB"), dtype=int))
    assert np.abs(frames[0] - frames[1]).sum() > 0          # the robot moves


@pytest.mark.parametrize("args, words", [
    (["show", "3RRR", "--out", "x.gif"], "--trajectory"),
    (["show", "3RRR", "--trajectory", "--out", "x.png"], ".gif"),
    (["show", "3RRR", "--pose", "0", "0", "0", "0", "0", "0", "2", "--out", "x.png"], "unit norm"),
    (["show", "3RRR", "--pose", "3", "0", "0", "0", "0", "0", "1", "--out", "x.png"], "leg"),
    (["show", "6UPS", "--trajectory", "--frames", "1", "--out", "x.gif"], "--frames"),
    (["show", "no_such_robot", "--out", "x.png"], "no_such_robot"),
    (["show", "3RRR", "--pose", "nan", "0", "0", "0", "0", "0", "1", "--out", "x.png"], "finite"),
    (["show", "3RRR", "--out", "nofolder/x.png"], "does not exist"),
    (["urdf", "3RRR", "--out", "nofolder/x.urdf"], "does not exist"),
])
def test_bad_input_one_line_exit_2(tmp_path, capsys, args, words):
    from pkm_dynamics.cli.main import main
    args = [str(tmp_path / a) if a.startswith(("x.", "nofolder/")) else a for a in args]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and len(err) <= 500 and "Traceback" not in err
    assert words in err, err
    assert not any(p.exists() for p in tmp_path.iterdir())


def test_show_pose_direct(tmp_path):
    d = load_definition(resolve_robot("4PRRR"))
    v = d.values()
    from pkm_dynamics.core.rotations import matrix_to_quaternion
    g = show_pose(d, v, v.home_position, matrix_to_quaternion(v.home_rotation), tmp_path / "p.png")
    q_home = leg_frames.LegChains(d, v).solve_legs(v.home_position, v.home_rotation)
    np.testing.assert_allclose(g["q"], q_home, atol=1e-12)
    assert (tmp_path / "p.png").stat().st_size > 20_000
