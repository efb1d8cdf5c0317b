"""A robot outside config/robots for the forward-dynamics, simulation and MuJoCo tests.

3-PRR (2T1R): each leg a prismatic actuator along its base y axis, then a revolute joint and a
link of length l2 to the coupling revolute, bases with other radii than the built-in robots,
links with off-axis centres of mass and products of inertia. A structure none of the five robots
has (prismatic first joint with alpha = -pi/2 rows), so nothing here can rely on those five.
This module holds no tests; the other test modules import ``ROBOTS``, ``write_extra_robot`` and the
``robot_models`` fixture from it.
"""

import pytest

ROBOTS = ["3RPR", "3RRR", "4PRRR", "6UPS", "delta", "extra"]     # "extra": the robot below

EXTRA_ROBOT = """
name: sim3PRR
description: planar 3-PRR, test robot of the simulation tests
platform_dof: [x, y, rz]
euler: xyz
gravity: [0, 0, -9.81]
constants: {l2: 0.5, rb: 0.6, rp: 0.15}
chain:
  - {type: P, alpha: -pi/2}
  - {type: R, alpha: pi/2}
  - {type: R, d: l2}
coupling_joint: 3
links:
  - {mass: 0.8, com: [0.01, 0.02, -0.03], inertia: [0.002, 0.003, 0.0025, 0.0002, -0.0001, 0.0003]}
  - {mass: 0.6, com: [0.24, 0.01, 0], inertia: [0.0012, 0.011, 0.0115, 0.0001, 0, -0.0002]}
platform:
  mass: 1.7
  com: [0.01, -0.02, 0.005]
  inertia: [0.015, 0.017, 0.03, 0.001, 0, 0.0005]
legs:
  - base: {position: [rb, 0, 0], euler: [0, 0, 0]}
    coupling: [rp, 0, 0]
    active_joint: 1
    ik_seed: [-0.218, 2.69]
  - base: {position: ["rb*cos(2*pi/3)", "rb*sin(2*pi/3)", 0], euler: [0, 0, "2*pi/3"]}
    coupling: ["rp*cos(2*pi/3)", "rp*sin(2*pi/3)", 0]
    active_joint: 1
    ik_seed: [-0.218, 2.69]
  - base: {position: ["rb*cos(4*pi/3)", "rb*sin(4*pi/3)", 0], euler: [0, 0, "4*pi/3"]}
    coupling: ["rp*cos(4*pi/3)", "rp*sin(4*pi/3)", 0]
    active_joint: 1
    ik_seed: [-0.218, 2.69]
home: {position: [0.01, -0.005, 0], euler: [0, 0, 0.05]}
"""


def write_extra_robot(directory):
    """Path of the extra robot's YAML, written into ``directory``."""
    path = directory / "sim3PRR.yaml"
    path.write_text(EXTRA_ROBOT)
    return path


@pytest.fixture(scope="module")
def robot_models(tmp_path_factory):
    """Called with ``name``: the Model of a config/robots robot or of ``"extra"``, loaded once."""
    from pkm_dynamics import load_model
    from pkm_dynamics.definition.load import resolve_robot

    extra = write_extra_robot(tmp_path_factory.mktemp("robots"))
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = load_model(extra if name == "extra" else resolve_robot(name))
        return cache[name]

    return get
