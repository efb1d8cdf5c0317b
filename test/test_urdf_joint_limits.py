"""The exported URDF's joint limits as ros2_control applies them to the effort commands.

No ros2_control wheel exists, so `hardware_interface_effort_bounds` below is a line-by-line port
of the code that turns a URDF `<limit>` into the bounds of an effort command (ros-controls/
ros2_control, read at the jazzy branch, hardware_interface 4.46, and at tag 4.28.0, the first
release with limit enforcement, ros2_control#2047):
- urdfdom `parseJointLimits` (ros/urdfdom urdf_parser/src/joint.cpp): `lower`/`upper` default to
  0, `effort` and `velocity` are required; revolute and prismatic joints must have a `<limit>`,
  continuous joints may;
- `joint_limits::getJointLimits` (joint_limits/include/joint_limits/joint_limits_urdf.hpp): a joint
  without `<limit>` keeps the default JointLimits (no limits at all); with one,
  has_position_limits for revolute/prismatic, has_velocity_limits = has_effort_limits = true,
  max_velocity = |velocity|, max_effort = |effort|;
- `detail::update_interface_limits` (hardware_interface/src/component_parser.cpp): for the effort
  command interface, min/max `<param>`s of the interface tighten max_effort (this exporter writes
  none), `<limits enable="false"/>` clears has_effort_limits;
- `compute_effort_limits` (joint_limits/src/joint_limits_helpers.cpp), used by
  JointSaturationLimiter<JointControlInterfacesData>::on_enforce (joint_range_limiter.cpp) to
  std::clamp the command: [-max_effort, max_effort]; the lower bound becomes 0 at or below
  min_position when moving down, the upper one at or above max_position when moving up; the lower
  bound becomes 0 below -max_velocity, the upper one above max_velocity. At 4.28.0 a disabled
  effort limit still gets these position/velocity zeroings; at jazzy it passes untouched.

For every robot in config/robots and test/robots (and edited copies with effort/velocity limits),
every actuator of `pkm-dynamics urdf ROBOT --ros2-control` must pass every command unchanged that
the definition's limits allow, at every state strictly inside its position and velocity limits.
"""

import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.core.errors import DefinitionError
from pkm_dynamics.export.urdf import urdf_text

REPO = Path(__file__).resolve().parent.parent
ROBOT_FILES = sorted((REPO / "config" / "robots").glob("*.yaml")) + sorted((REPO / "test" / "robots").glob("*.yaml"))
DBL_MAX = sys.float_info.max
VERSIONS = ("4.28.0", "jazzy")


def _urdfdom_limit(joint):
    """(lower, upper, effort, velocity) of a joint's <limit> as urdfdom reads it, or None."""
    el = joint.find("limit")
    kind = joint.get("type")
    if el is None:
        assert kind not in ("revolute", "prismatic"), f"urdfdom refuses a {kind} joint without <limit>"
        return None
    assert el.get("effort") is not None and el.get("velocity") is not None, "urdfdom: effort and velocity required"
    return (float(el.get("lower", 0)), float(el.get("upper", 0)), float(el.get("effort")), float(el.get("velocity")))


def _joint_limits(urdf_joint, effort_interface):
    """getJointLimits + update_interface_limits for a joint with one effort command interface."""
    lim = dict(has_position_limits=False, has_velocity_limits=False, has_effort_limits=False,
               min_position=math.nan, max_position=math.nan, max_velocity=math.nan, max_effort=math.nan)
    parsed = _urdfdom_limit(urdf_joint)
    if parsed is not None:
        lower, upper, effort, velocity = parsed
        lim["has_position_limits"] = urdf_joint.get("type") in ("revolute", "prismatic")
        if lim["has_position_limits"]:
            lim["min_position"], lim["max_position"] = lower, upper
        lim.update(has_velocity_limits=True, max_velocity=abs(velocity), has_effort_limits=True, max_effort=abs(effort))
    limits_el = effort_interface.find("limits")
    enabled = limits_el is None or limits_el.get("enable") in ("true", "True", "1")
    if not lim["has_effort_limits"]:
        lim["max_effort"] = DBL_MAX
    params = {p.get("name"): float(p.text) for p in effort_interface.findall("param")}
    if enabled and ("min" in params or "max" in params):
        lo, hi = params.get("min", -lim["max_effort"]), params.get("max", lim["max_effort"])
        lim["max_effort"] = min(min(abs(lo), hi), lim["max_effort"])
        lim["has_effort_limits"] = True
    lim["has_effort_limits"] &= enabled
    return lim


def hardware_interface_effort_bounds(lim, position, velocity, version):
    """compute_effort_limits of hardware_interface ``version`` at an actual position/velocity."""
    if not lim["has_effort_limits"] and version == "jazzy":
        return -math.inf, math.inf
    m = lim["max_effort"] if lim["has_effort_limits"] else math.inf
    lo, hi = -m, m
    if lim["has_position_limits"]:
        if position <= lim["min_position"] and velocity <= 0.0:
            lo = 0.0
        elif position >= lim["max_position"] and velocity >= 0.0:
            hi = 0.0
    if lim["has_velocity_limits"]:
        if velocity < -lim["max_velocity"]:
            lo = 0.0
        elif velocity > lim["max_velocity"]:
            hi = 0.0
    return min(lo, hi), max(lo, hi)


def _actuator_limits(text):
    """{actuator: JointLimits dict} of every <ros2_control> joint of a URDF text."""
    root = ET.fromstring(text)
    joints = {j.get("name"): j for j in root.findall("joint")}
    out = {}
    for j in root.find("ros2_control").findall("joint"):
        (effort,) = [c for c in j.findall("command_interface") if c.get("name") == "effort"]
        out[j.get("name")] = _joint_limits(joints[j.get("name")], effort)
    return out


def _states(lim, velocity_bound):
    """Actual (position, velocity) samples strictly inside the position and velocity limits."""
    if lim["has_position_limits"]:
        lo, hi = lim["min_position"], lim["max_position"]
        positions = lo + (hi - lo) * np.array([1e-6, 0.25, 0.5, 0.75, 1 - 1e-6])
    else:
        positions = np.array([-100.0, -np.pi, 0.0, 1.0, 100.0])
    speeds = velocity_bound * np.array([-0.999999, -0.5, 0.0, 0.5, 0.999999])
    return [(p, v) for p in positions for v in speeds]


def _check(definition, text):
    values = definition.values()
    limits = _actuator_limits(text)
    assert list(limits) == definition.actuator_names
    for leg, name in zip(definition.legs, definition.actuator_names):
        row = leg.active_joint - 1
        rates = values.rate_limits[row]
        effort_bound = rates.get("effort_limit", 1e9)        # no bound given: any effort a machine makes
        velocity_bound = rates.get("velocity_limit", 1e6)
        lim = limits[name]
        if values.limits[row] is not None:
            assert (lim["min_position"], lim["max_position"]) == values.limits[row], name
        if "effort_limit" in rates:
            assert lim["has_effort_limits"] and lim["max_effort"] == rates["effort_limit"], name
        commands = effort_bound * np.array([-1.0, -0.3, -1e-9, 1e-9, 0.3, 1.0])
        for version in VERSIONS:
            for position, velocity in _states(lim, velocity_bound):
                lo, hi = hardware_interface_effort_bounds(lim, position, velocity, version)
                clamped = np.clip(commands, lo, hi)
                assert np.array_equal(clamped, commands), (
                    f"{definition.name} {name} (hardware_interface {version}) at q={position:g}, "
                    f"v={velocity:g}: bounds [{lo:g}, {hi:g}]")


@pytest.mark.parametrize("path", ROBOT_FILES, ids=lambda p: p.stem)
def test_exported_urdf_passes_every_allowed_effort_command(path):
    definition = load_definition(path)
    _check(definition, urdf_text(definition, ros2_control=True))


def test_cli_urdf_6ups_writes_the_stroke_and_no_zero_effort():
    out = subprocess.run([sys.executable, "-m", "pkm_dynamics", "urdf", "6UPS", "--ros2-control"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lims = _actuator_limits(out.stdout)
    assert len(lims) == 6
    for lim in lims.values():
        assert (lim["min_position"], lim["max_position"]) == (0.45, 0.8)
        assert lim["max_effort"] == lim["max_velocity"] == DBL_MAX
    root = ET.fromstring(out.stdout)
    assert not [j.get("name") for j in root.iter("limit") if float(j.get("effort")) == 0
                or float(j.get("velocity")) == 0]


def _edited(tmp_path, source, old, new):
    text = source.read_text()
    assert old in text, old
    path = tmp_path / source.name
    path.write_text(text.replace(old, new, 1))
    return path


def test_effort_and_velocity_limits_from_the_definition(tmp_path):
    """A robot outside config/robots (3PRR: prismatic actuators) with effort/velocity limits on its
    actuated row and a range on a passive revolute row."""
    source = REPO / "test" / "robots" / "3PRR.yaml"
    path = _edited(tmp_path, source, "  - {type: P, alpha: -pi/2}",
                   "  - {type: P, alpha: -pi/2, limits: [-0.2, 0.3], effort_limit: 150, velocity_limit: '2*l'}")
    path.write_text(path.read_text().replace("  - {type: R, alpha: pi/2}",
                                             "  - {type: R, alpha: pi/2, limits: [-pi, pi], velocity_limit: 3}", 1))
    definition = load_definition(path)
    text = urdf_text(definition, ros2_control=True)
    _check(definition, text)
    lims = _actuator_limits(text)
    for lim in lims.values():
        assert (lim["min_position"], lim["max_position"]) == (-0.2, 0.3)
        assert lim["max_effort"] == 150.0 and lim["max_velocity"] == pytest.approx(0.9)
        # a command beyond the definition's effort limit is clamped to it, not to 0
        for version in VERSIONS:
            lo, hi = hardware_interface_effort_bounds(lim, 0.0, 0.0, version)
            assert np.clip([-400.0, 400.0], lo, hi).tolist() == [-150.0, 150.0]
    joints = {j.get("name"): j for j in ET.fromstring(text).findall("joint")}
    passive = joints["leg1_q2"]
    assert passive.get("type") == "revolute"
    assert float(passive.find("limit").get("velocity")) == 3.0
    assert float(passive.find("limit").get("effort")) == DBL_MAX
    assert joints["leg1_q3"].get("type") == "continuous" and joints["leg1_q3"].find("limit") is None


def test_continuous_actuator_with_an_effort_limit(tmp_path):
    """3RRR: revolute actuators without a range stay continuous; an effort_limit alone gives them
    a <limit> (effort and velocity, which urdfdom requires) that ros2_control applies."""
    source = REPO / "config" / "robots" / "3RRR.yaml"
    text = source.read_text()
    first_row = next(line for line in text.splitlines() if line.lstrip().startswith("- {type: R"))
    path = _edited(tmp_path, source, first_row, first_row.replace("{type: R", "{type: R, effort_limit: 12.5", 1))
    definition = load_definition(path)
    out = urdf_text(definition, ros2_control=True)
    _check(definition, out)
    for lim in _actuator_limits(out).values():
        assert not lim["has_position_limits"] and lim["max_effort"] == 12.5 and lim["max_velocity"] == DBL_MAX


@pytest.mark.parametrize("row, message", [
    ("effort_limit: -3", "chain[0].effort_limit: expected a positive bound"),
    ("velocity_limit: 0", "chain[0].velocity_limit: expected a positive bound"),
    ("effort_limit: 'l*foo'", "chain[0].effort_limit: unknown name"),
    ("velocity_limit: [1, 2]", "chain[0].velocity_limit"),
])
def test_bad_rate_limits_name_their_key_path(tmp_path, row, message):
    source = REPO / "test" / "robots" / "3PRR.yaml"
    path = _edited(tmp_path, source, "  - {type: P, alpha: -pi/2}", "  - {type: P, alpha: -pi/2, " + row + "}")
    with pytest.raises(DefinitionError) as err:
        load_definition(path).values()
    text = str(err.value)
    assert message in text and "\n" not in text.strip(), text


def test_rate_limits_on_the_coupling_joint_are_refused(tmp_path):
    source = REPO / "test" / "robots" / "3PRR.yaml"
    path = _edited(tmp_path, source, "  - {type: R, d: l}", "  - {type: R, d: l, effort_limit: 5}")
    with pytest.raises(DefinitionError, match=r"chain\[2\]\.effort_limit: limits on the coupling joint"):
        load_definition(path).values()


def test_rate_limits_change_no_hash(tmp_path):
    source = REPO / "test" / "robots" / "3PRR.yaml"
    plain = load_definition(source)
    limited = load_definition(_edited(tmp_path, source, "  - {type: P, alpha: -pi/2}",
                                      "  - {type: P, alpha: -pi/2, effort_limit: 150, velocity_limit: 2}"))
    assert plain.structure_sha256() == limited.structure_sha256()
    assert plain.values().sha256() == limited.values().sha256()
