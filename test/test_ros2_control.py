"""config/ros2_control/: the controller configurations and <ros2_control> blocks name exactly the
actuators each generated model has, in the node's output order, and are up to date."""
import os
import sys
import xml.etree.ElementTree as ET

import pytest
import yaml

from pkm_dynamics import load_model
from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.export.urdf import urdf_text

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
CONFIG = os.path.join(ROOT, "config", "ros2_control")
ROBOTS = sorted(f[:-5] for f in os.listdir(os.path.join(ROOT, "config", "robots")) if f.endswith(".yaml"))


def _files_of(definition):
    sys.path.insert(0, os.path.join(ROOT, "tools"))
    try:
        from make_ros2_control import files_of
    finally:
        sys.path.pop(0)
    return files_of(definition)


def test_one_folder_per_robot():
    assert sorted(os.listdir(CONFIG)) == ROBOTS


@pytest.mark.parametrize("robot", ROBOTS)
def test_controllers_name_the_model_actuators(robot):
    model = load_model(robot)
    names = list(model.actuator_names)
    with open(os.path.join(CONFIG, robot, "controllers.yaml")) as f:
        cfg = yaml.safe_load(f)
    cm = cfg["controller_manager"]["ros__parameters"]
    assert cm["effort_controller"]["type"] == "effort_controllers/JointGroupEffortController"
    assert cm["joint_trajectory_controller"]["type"] == "joint_trajectory_controller/JointTrajectoryController"
    assert cfg["effort_controller"]["ros__parameters"]["joints"] == names
    jtc = cfg["joint_trajectory_controller"]["ros__parameters"]
    assert jtc["joints"] == names and list(jtc["gains"]) == names
    assert jtc["command_interfaces"] == ["effort"] and jtc["state_interfaces"] == ["position", "velocity"]
    with open(os.path.join(CONFIG, robot, "controllers.yaml")) as f:
        header = f.read().split("controller_manager:")[0]
    for name, kind in zip(names, model.actuator_types):
        assert f"{name} [{'N' if kind == 'P' else 'N*m'}]" in header


@pytest.mark.parametrize("robot", ROBOTS)
def test_ros2_control_block_and_urdf(robot):
    model = load_model(robot)
    names = list(model.actuator_names)
    block = ET.parse(os.path.join(CONFIG, robot, "ros2_control.xml")).getroot()
    assert block.tag == "ros2_control" and block.get("type") == "system"
    joints = block.findall("joint")
    assert [j.get("name") for j in joints] == names
    for j in joints:
        assert [c.get("name") for c in j.findall("command_interface")] == ["effort"]
        assert {"position", "velocity"} <= {s.get("name") for s in j.findall("state_interface")}
    d = load_definition(resolve_robot(robot))
    urdf = ET.fromstring(urdf_text(d, ros2_control=True))
    urdf_joints = {j.get("name"): j.get("type") for j in urdf.findall("joint")}
    assert all(urdf_joints[n] in ("continuous", "prismatic") for n in names)
    assert [j.get("name") for j in urdf.find("ros2_control").findall("joint")] == names
    for name, text in _files_of(d).items():          # up to date with the definition
        with open(os.path.join(CONFIG, robot, name)) as f:
            assert f.read() == text, f"{robot}/{name}: run python tools/make_ros2_control.py"
