"""`pkm-dynamics urdf`: the URDF closes every leg on the platform (yourdfpy forward kinematics).

At random IK-consistent states the leg joints come from the library (inverse_dynamics(...)
.leg_joint_positions), the coupling-row angles from pkm_dynamics.kinematics.leg_frames; yourdfpy, an
independent URDF parser and FK, must then put every leg's coupling point on the platform's
(the platform itself hangs from leg 1) within 1e-9 m, and the platform at the commanded pose.
"""
import io
import subprocess
import sys
import textwrap
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.kinematics.leg_frames import LegChains
from pkm_dynamics.kinematics.trajectory import random_states
from pkm_dynamics.export.urdf import joint_names, joint_positions, urdf_text

yourdfpy = pytest.importorskip("yourdfpy")

ROBOTS = ["3RRR", "3RPR", "delta", "4PRRR", "6UPS"]

# A robot outside config/robots: planar 3-RRR with MDH offsets in every row kind (b, theta, r),
# unequal leg spacing, a CoM off the link axes, another Euler convention and mixed actuation.
OFFSET_3RRR = textwrap.dedent("""\
    name: offset3RRR
    description: planar 3-RRR with MDH offsets (b, theta, r), unequal leg bases
    platform_dof: [x, y, rz]
    euler: zyx
    gravity: [0, 0, -9.81]
    constants: {l1: 0.45, l2: 0.30, rb: 0.55, rp: 0.12, h: 0.04}
    chain:
      - {type: R, b: h}
      - {type: R, d: l1, theta: 0.2}
      - {type: R, d: l2, r: 0.01}
    coupling_joint: 3
    links:
      - {mass: 1.0, com: [0.22, 0.01, 0.005], inertia: [0.0004, 0.017, 0.017, 0.0001, 0, 0]}
      - {mass: 0.7, com: [0.15, -0.01, 0], inertia: [0.0003, 0.006, 0.006, 0, 0.0001, 0]}
    platform: {mass: 2.0, com: [0.01, 0, 0.02], inertia: [0.02, 0.025, 0.04, 0.001, 0, 0]}
    legs:
      - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
        coupling: [rp, 0, "h + 0.01"]
        active_joint: 1
        ik_seed: [2.1, 1.7]
      - base: {position: ["rb*cos(2.2)", "rb*sin(2.2)", 0], euler: [2.2, 0, 0]}
        coupling: ["rp*cos(2.0)", "rp*sin(2.0)", "h + 0.01"]
        active_joint: 1
        ik_seed: [2.1, 1.7]
      - base: {position: ["rb*cos(4.1)", "rb*sin(4.1)", 0], euler: [4.1, 0, 0]}
        coupling: ["rp*cos(4.2)", "rp*sin(4.2)", "h + 0.01"]
        active_joint: 2
        ik_seed: [2.1, 1.7]
    home: {position: [0.01, -0.01, 0], euler: [0.05, 0, 0]}
""")


# A spatial robot outside config/robots: a 6-RUS hexapod (rotary cranks, universal joints at the
# elbows, spherical coupling joints: three coupling rows to close on the platform).
HEXA_RUS = textwrap.dedent("""\
    name: hexaRUS
    description: 6-RUS hexapod (rotary cranks, universal + spherical joints), outside config/robots
    platform_dof: [x, y, z, rx, ry, rz]
    euler: zyx
    gravity: [0, 0, -9.81]
    constants: {l1: 0.15, l2: 0.45, rb: 0.5, rp: 0.22}
    chain:
      - {type: R}
      - {d: l1, type: R}
      - {alpha: pi/2, type: R}
      - {d: l2, type: R}
      - {alpha: pi/2, type: R}
      - {alpha: pi/2, type: R}
    coupling_joint: 4
    links:
      - {com: [0.07, 0, 0], inertia: [0.0001, 0.001, 0.001, 0, 0, 0], mass: 0.5}
      - {com: [0, 0, 0], inertia: [1.0e-05, 1.0e-05, 1.0e-05, 0, 0, 0], mass: 0.05}
      - {com: [0.22, 0, 0], inertia: [0.0001, 0.01, 0.01, 0, 0, 0], mass: 0.6}
    platform: {com: [0, 0, 0.01], inertia: [0.03, 0.03, 0.05, 0, 0, 0], mass: 3.0}
    legs:
      - {active_joint: 1, base: {euler: [0, pi/2, "-0.35"], position: [rb*cos(-0.35), rb*sin(-0.35), 0]}, coupling: [rp*cos(-0.6), rp*sin(-0.6), 0], ik_seed: [1.764, 1.388, -0.601]}
      - {active_joint: 1, base: {euler: [0, pi/2, "0.35"], position: [rb*cos(0.35), rb*sin(0.35), 0]}, coupling: [rp*cos(0.6), rp*sin(0.6), 0], ik_seed: [-1.764, 1.754, -2.541]}
      - {active_joint: 1, base: {euler: [0, pi/2, "1.743"], position: [rb*cos(1.743), rb*sin(1.743), 0]}, coupling: [rp*cos(1.493), rp*sin(1.493), 0], ik_seed: [1.75, 1.389, 0.593]}
      - {active_joint: 1, base: {euler: [0, pi/2, "2.444"], position: [rb*cos(2.444), rb*sin(2.444), 0]}, coupling: [rp*cos(2.694), rp*sin(2.694), 0], ik_seed: [1.395, 1.42, 0.008]}
      - {active_joint: 1, base: {euler: [0, pi/2, "3.839"], position: [rb*cos(3.839), rb*sin(3.839), 0]}, coupling: [rp*cos(3.587), rp*sin(3.587), 0], ik_seed: [-1.395, 1.722, 3.134]}
      - {active_joint: 1, base: {euler: [0, pi/2, "4.539"], position: [rb*cos(4.539), rb*sin(4.539), 0]}, coupling: [rp*cos(4.787), rp*sin(4.787), 0], ik_seed: [-1.75, -1.39, 0.592]}
    home: {euler: [0, 0, 0], position: [0, 0, 0.4]}
""")


@pytest.fixture(scope="module")
def offset_robot(tmp_path_factory):
    path = tmp_path_factory.mktemp("robots") / "offset3RRR.yaml"
    path.write_text(OFFSET_3RRR)
    return str(path)


def _closure_errors(robot, n=12, seed=3):
    model = load_model(robot)
    d, v = model.definition, model.values
    parsed = yourdfpy.URDF.load(io.StringIO(urdf_text(d, v)), load_meshes=False)
    states = random_states(d, v, n=n, rng=seed)
    legs_q = model.inverse_dynamics(*states.arrays()).leg_joint_positions
    c, worst_leg, worst_pose = d.coupling_joint, 0.0, 0.0
    chains = LegChains(d, v)
    for k in range(n):
        rot, pos = states.rotation[k], states.position[k]
        parsed.update_cfg(joint_positions(chains, legs_q[k], pos, rot))
        plat = parsed.get_transform("platform", "base")
        worst_pose = max(worst_pose, np.abs(plat[:3, 3] - pos).max(), np.abs(plat[:3, :3] - rot).max())
        for i, leg in enumerate(v.legs):
            b_urdf = parsed.get_transform(f"leg{i + 1}_link{c}", "base")[:3, 3]
            b_platform = plat[:3, :3] @ leg.coupling + plat[:3, 3]
            worst_leg = max(worst_leg, np.linalg.norm(b_urdf - b_platform))
    return worst_leg, worst_pose


@pytest.mark.parametrize("robot", ROBOTS)
def test_every_leg_meets_the_platform(robot):
    leg, pose = _closure_errors(robot)
    assert leg < 1e-9 and pose < 1e-9, (leg, pose)


def test_every_leg_meets_the_platform_outside_config(offset_robot):
    leg, pose = _closure_errors(offset_robot)
    assert leg < 1e-9 and pose < 1e-9, (leg, pose)


def test_inertials_and_joints(offset_robot):
    d = load_definition(resolve_robot(offset_robot))
    v = d.values()
    root = ET.fromstring(urdf_text(d, v))
    links = {e.get("name"): e for e in root.findall("link")}
    joints = {e.get("name"): e for e in root.findall("joint")}
    masses = {n: float(e.find("inertial/mass").get("value")) for n, e in links.items()
              if e.find("inertial") is not None}
    total = v.platform.mass + len(v.legs) * sum(b.mass for b in v.links)
    assert sum(masses.values()) == pytest.approx(total, rel=1e-12)
    for i in range(len(v.legs)):
        for j, body in enumerate(v.links, start=1):
            inertial = links[f"leg{i + 1}_link{j}"].find("inertial")
            com = [float(x) for x in inertial.find("origin").get("xyz").split()]
            np.testing.assert_allclose(com, body.com, atol=0)
            ii = inertial.find("inertia")
            got = np.array([[float(ii.get(f"i{a}{b}" if f"i{a}{b}" in ii.attrib else f"i{b}{a}"))
                             for b in "xyz"] for a in "xyz"])
            np.testing.assert_allclose(got, body.inertia, atol=0)
        assert f"leg{i + 1}_link{d.coupling_joint}" in links and \
            links[f"leg{i + 1}_link{d.coupling_joint}"].find("inertial") is None
    names = [n for leg in joint_names(d) for n in leg]
    assert all(joints[n].get("type") == "continuous" for n in names)   # all rows are R here
    assert set(d.actuator_names) <= set(names)
    assert joints["platform_joint"].find("parent").get("link") == f"leg1_link{len(v.chain)}"
    # deterministic: same definition -> same bytes
    assert urdf_text(d, v) == urdf_text(d, d.values())


def test_cli_urdf_and_bad_robot(tmp_path):
    out = subprocess.run([sys.executable, "-m", "pkm_dynamics", "urdf", "3RPR", "--ros2-control"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    d = load_definition(resolve_robot("3RPR"))
    assert out.stdout == urdf_text(d, ros2_control=True)
    root = ET.fromstring(out.stdout)
    assert [j.get("type") for j in root.findall("joint") if j.get("name").endswith("_q2")] == ["prismatic"] * 3
    bad = subprocess.run([sys.executable, "-m", "pkm_dynamics", "urdf", "no_such_robot"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "Traceback" not in bad.stderr
    assert "no_such_robot" in bad.stderr and len(bad.stderr) <= 500


@pytest.mark.slow
def test_every_leg_meets_the_platform_hexapod_outside_config(tmp_path):
    path = tmp_path / "hexaRUS.yaml"
    path.write_text(HEXA_RUS)
    leg, pose = _closure_errors(str(path), n=20)
    assert leg < 1e-9 and pose < 1e-9, (leg, pose)
