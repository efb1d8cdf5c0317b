"""URDF of a PKM: every leg as a serial chain on the base, the platform on leg 1 (`pkm-dynamics urdf`).

URDF describes trees, a PKM has closed loops. The loops are closed by a convention written into
the file: the platform is a fixed child of the LAST chain frame of leg 1 (its coupling rows,
``coupling_joint`` .. n, included), with the transform it has at the definition's ``home`` pose
when all coupling-row variables are zero (pkm_dynamics/leg_frames.py). The other legs' chains end
open; given the right coupling-row angles their coupling points meet the platform.
``~/leg_joint_states`` of the node carries these angles (leg<i>_q<j> for every row j of every
leg), so robot_state_publisher draws all chains closed.

Frames: ``base`` is frame 0 (the robot base, REP-103); ``leg<i>_link<j>`` is MDH frame j of leg i
(``leg<i>_link0`` = its base frame A_i); ``platform`` is frame P. Each URDF joint has the constant
part of its MDH row as origin and axis z, so its position is the MDH joint variable. Link
inertials: mass, CoM and inertia about the CoM in the link's own frame (the definition's values,
already in MDH frame j / frame P); coupling rows are massless, as in the dynamics model.

Joint limits: a row with ``limits`` gives its joints ``lower``/``upper`` (an R row is then
``revolute``, otherwise ``continuous``); a P row without them gets +-PRISMATIC_RANGE, since URDF
requires a range there. ``effort``/``velocity`` are the row's ``effort_limit``/``velocity_limit``;
a bound the definition does not give is written as UNBOUNDED (the largest double, the value
ros2_control's JointLimits::disable_all_limits uses for "no limit"), never 0: hardware_interface
reads ``effort="0"`` as a limit of 0 and its saturation limiter clamps every effort command to 0,
and it zeroes the effort that pushes a joint faster than ``velocity``.
"""

import math
import sys
from xml.sax.saxutils import quoteattr

import numpy as np

from pkm_dynamics.kinematics import leg_frames

PRISMATIC_RANGE = 10.0      # m: URDF needs a range on prismatic joints; a row without ``limits`` gets +-this
UNBOUNDED = sys.float_info.max   # effort/velocity of a <limit> the definition leaves open (module docstring)


def joint_names(definition):
    """Per leg, the URDF joint name of every chain row: leg<i>_q<j>, except the actuated joints,
    which carry their actuator names (the same by default)."""
    out = []
    for i, leg in enumerate(definition.legs):
        names = [f"leg{i + 1}_q{j + 1}" for j in range(len(definition.leg_chain(i)))]
        for j, name in zip(leg.active_joints, leg.actuator_names):
            names[j - 1] = name
        out.append(names)
    return out


def _num(x):
    x = float(x)
    return "0" if x == 0 else repr(x)


def _rpy(r):
    """URDF roll-pitch-yaw (R = Rz(yaw)·Ry(pitch)·Rx(roll)) of a rotation matrix."""
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if math.hypot(r[0, 0], r[1, 0]) < 1e-12:           # gimbal: put all of it into roll
        return math.atan2(-r[1, 2], r[1, 1]), pitch, 0.0
    return math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])


def _origin(t):
    xyz = " ".join(_num(v) for v in t[:3, 3])
    rpy = " ".join(_num(v) for v in _rpy(t[:3, :3]))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


def _inertial(body, indent):
    i = body.inertia
    return (f"{indent}<inertial>\n"
            f'{indent}  <origin xyz="{" ".join(_num(v) for v in body.com)}" rpy="0 0 0"/>\n'
            f'{indent}  <mass value="{_num(body.mass)}"/>\n'
            f'{indent}  <inertia ixx="{_num(i[0, 0])}" ixy="{_num(i[0, 1])}" ixz="{_num(i[0, 2])}" '
            f'iyy="{_num(i[1, 1])}" iyz="{_num(i[1, 2])}" izz="{_num(i[2, 2])}"/>\n'
            f"{indent}</inertial>\n")


def _link(name, body=None):
    if body is None or body.mass == 0:
        return f'  <link name="{name}"/>\n'
    return f'  <link name="{name}">\n{_inertial(body, "    ")}  </link>\n'


def _limit(kind, position_limits, rates):
    """The <limit> element of a joint (module docstring), or "" where URDF needs none."""
    if kind == "fixed" or (kind == "continuous" and not rates):
        return ""
    effort = rates.get("effort_limit", UNBOUNDED)
    velocity = rates.get("velocity_limit", UNBOUNDED)
    if kind == "continuous":
        return f'\n    <limit effort="{_num(effort)}" velocity="{_num(velocity)}"/>'
    lo, hi = position_limits if position_limits is not None else (-PRISMATIC_RANGE, PRISMATIC_RANGE)
    return (f'\n    <limit lower="{_num(lo)}" upper="{_num(hi)}" effort="{_num(effort)}" '
            f'velocity="{_num(velocity)}"/>')


def _joint(name, kind, parent, child, t, comment="", position_limits=None, rates=None):
    axis = '\n    <axis xyz="0 0 1"/>' if kind != "fixed" else ""
    limit = _limit(kind, position_limits, rates or {})
    note = f"  <!-- {comment} -->\n" if comment else ""
    return (f'{note}  <joint name="{name}" type="{kind}">\n    <parent link="{parent}"/>\n'
            f'    <child link="{child}"/>\n    {_origin(t)}{axis}{limit}\n  </joint>\n')


def _joint_kind(row_type, position_limits):
    if row_type == "P":
        return "prismatic"
    return "revolute" if position_limits is not None else "continuous"


def ros2_control_block(definition, plugin="mock_components/GenericSystem"):
    """`<ros2_control>` system with one effort-commanded joint per actuator (position, velocity and
    effort state interfaces), in actuator order."""
    lines = [f'  <ros2_control name={quoteattr(definition.name)} type="system">',
             f"    <hardware>\n      <plugin>{plugin}</plugin>\n    </hardware>"]
    for name in definition.actuator_names:
        lines += [f'    <joint name="{name}">', '      <command_interface name="effort"/>',
                  '      <state_interface name="position"/>', '      <state_interface name="velocity"/>',
                  '      <state_interface name="effort"/>', "    </joint>"]
    lines.append("  </ros2_control>")
    return "\n".join(lines) + "\n"


def _leg_xml(definition, values, i, names, attachment):
    c, leg = definition.leg_coupling_joint(i), values.legs[i]
    chain, links, limits, rate_limits = (values.leg_chain(i), values.leg_links(i), values.leg_limits(i),
                                         values.leg_rate_limits(i))     # a leg's own (asymmetric PKMs)
    out = [_link(f"leg{i + 1}_link0"),
           _joint(f"leg{i + 1}_base_joint", "fixed", "base", f"leg{i + 1}_link0", leg_frames.leg_base(leg),
                  f"leg {i + 1}: base frame A_{i + 1}")]
    for j, row in enumerate(chain, start=1):
        body = links[j - 1] if j < c else None
        role = ("actuated" if j in definition.legs[i].active_joints else
                "coupling joint" if j == c else "coupling row (massless)" if j > c else "passive")
        position_limits = limits[j - 1] if j <= len(limits) else None
        rates = rate_limits[j - 1] if j <= len(rate_limits) else {}
        out.append(_link(f"leg{i + 1}_link{j}", body))
        out.append(_joint(names[j - 1], _joint_kind(row["type"], position_limits),
                          f"leg{i + 1}_link{j - 1}", f"leg{i + 1}_link{j}", leg_frames.mdh_offset(row),
                          f"leg {i + 1}, MDH row {j}: {role}", position_limits, rates))
    if attachment is not None:
        out.append(_joint("platform_joint", "fixed", f"leg{i + 1}_link{len(chain)}", "platform",
                          attachment, "loop closure: the platform is carried by leg 1's last frame "
                                      "(the home transform with zero coupling angles)"))
    return "".join(out)


def urdf_text(definition, values=None, ros2_control=False):
    """The URDF (a str) of a definition with its values (default: the definition's own)."""
    values = definition.values() if values is None else values
    x = leg_frames.LegChains(definition, values).attachments
    names = joint_names(definition)
    head = (f'<?xml version="1.0"?>\n<!-- Generated by `pkm-dynamics urdf {definition.name}` '
            f"(pkm_dynamics/export/urdf.py); values sha256 {values.sha256()[:16]}.\n"
            + __doc__.split("\n\n", 2)[1].replace("--", "- -") + "\n-->\n"
            f'<robot name={quoteattr(definition.name)}>\n  <link name="base"/>\n'
            f'  <link name="platform">\n{_inertial(values.platform, "    ")}  </link>\n')
    legs = "".join(_leg_xml(definition, values, i, names[i], x[0] if i == 0 else None)
                   for i in range(len(values.legs)))
    tail = ros2_control_block(definition) if ros2_control else ""
    return head + legs + tail + "</robot>\n"


def joint_positions(chains, leg_joint_positions, position, rotation, start=None):
    """{URDF joint name: position} at a state: the leg joints (e.g. a result's
    leg_joint_positions) and the coupling-row angles that close every chain. ``chains``: a
    leg_frames.LegChains (build it once per model); ``start``: the previous state's coupling
    angles (chains.coupling_positions) to warm-start the solve."""
    q_legs = np.asarray(leg_joint_positions, dtype=float)
    qc = chains.coupling_positions(q_legs, position, rotation, start)
    out = {}
    for names, q in zip(joint_names(chains.definition), np.hstack([q_legs, qc])):
        out.update(zip(names, (float(v) for v in q)))
    return out


def controllers_yaml(definition, update_rate=1000):
    """ros2_control controller configuration for this robot's actuators (controller_manager
    parameters): a JointGroupEffortController fed by the node's Float64MultiArray, or a
    JointTrajectoryController (effort command interface) fed by ~/joint_trajectory."""
    names = definition.actuator_names
    units = ", ".join(f"{n} [{'N' if t == 'P' else 'N*m'}]" for n, t in zip(names, definition.actuator_types))
    joints = "[" + ", ".join(names) + "]"
    gains = "\n".join(f"      {n}: {{p: 0.0, i: 0.0, d: 0.0}}" for n in names)
    return f"""\
# ros2_control controllers of {definition.name} (generated by tools/make_ros2_control.py from the
# definition; `pkm-dynamics urdf {definition.name} --ros2-control` writes the matching URDF).
# Actuators in the order of pkm_dynamics_node's outputs: {units}.
# Activate ONE of effort_controller / joint_trajectory_controller: both claim the effort
# command interfaces. README "ros2_control" says how to wire them to the node.
controller_manager:
  ros__parameters:
    update_rate: {update_rate}  # Hz
    joint_state_broadcaster:
      type: joint_state_broadcaster/JointStateBroadcaster
    effort_controller:
      type: effort_controllers/JointGroupEffortController
    joint_trajectory_controller:
      type: joint_trajectory_controller/JointTrajectoryController

# Feedforward only: the node's effort_command_topic (std_msgs/Float64MultiArray, actuator
# order) -> /effort_controller/commands. The controller holds the last command until a new one
# arrives (the array has no stamp): see README on staleness and on what happens if the node dies.
effort_controller:
  ros__parameters:
    joints: {joints}

# ~/joint_trajectory of the node (positions, velocities, accelerations, efforts per point) ->
# /joint_trajectory_controller/joint_trajectory. Effort command interface only: PID on the
# position/velocity error plus the trajectory's effort as feedforward (ros2_controllers >= 4.22).
# Gains 0 = pure feedforward; tune p/d for feedback.
joint_trajectory_controller:
  ros__parameters:
    joints: {joints}
    command_interfaces: [effort]
    state_interfaces: [position, velocity]
    allow_nonzero_velocity_at_trajectory_end: true
    cmd_timeout: 0.5  # s after the last point: then the controller stops commanding the setpoint
    gains:
{gains}
"""
