"""MuJoCo model (MJCF) of a robot definition: an independent simulator to check the dynamics against.

Built from the definition's *numbers* (``definition.values()``) only; it shares no code with the
generator or the runtime dynamics (the home configuration comes from the numeric leg kinematics of
pkm_dynamics/kinematics/, chain.py and leg_frames.py). Layout of ``DIR/<name>.xml``:

- every leg i a chain of bodies ``leg<i>_body<j>`` (j = 1 .. coupling_joint-1), body j placed in
  body j-1 (the first in the world, premultiplied by the leg base frame A_i) by the whole MDH row
  ``T = Rz(gamma) Tz(b) Rx(alpha) Tx(d) Rz(theta) Tz(r)`` taken at the home IK value of its joint,
  with a hinge (R) or slide (P) joint ``leg<i>_q<j>`` about/along its local z axis and
  ``ref`` = that home value, so ``qpos`` *is* the MDH joint variable q_j and ``qpos0`` is the
  assembled home configuration (Rz(θ) and Tz(r) commute with the joint motion, so the joint acts
  at the row's end frame);
- inertia exactly as in the definition: ``mass``, ``pos`` = CoM and ``fullinertia`` =
  [xx, yy, zz, xy, xz, yz] about the CoM, in the body's own frame (MDH frame j, frame P);
- the platform ``platform``: a free body (``freejoint``) for 3T3R and 3T2R robots (the legs fix a
  3T2R platform's rotation about its tool axis). A reduced-DOF platform
  instead carries the joints of its free coordinates (slides ``platform_x/y/z`` along the frame-0
  axes, a hinge ``platform_rz`` about frame-0 z through the origin of P) in a massless carrier
  body at home: in the real mechanism the coupling joints (the Delta's parallelograms, the
  revolute couplings of a 3T1R robot) keep the platform from tilting; cut to point constraints
  they would leave it free, so this guidance, which does no work, is given directly;
- the loops closed by ``<equality><connect site1 site2>`` at the coupling points (a site at the
  origin of frame ``coupling_joint`` on the last leg body, one at B_i on the platform); a
  full-frame leg (``coupling_euler``) with one coupling row is a revolute joint between its last
  body and the platform: a second connect at :data:`HINGE_ARM` along that axis (on the leg, the
  last row's z axis; on the platform, z of the coupling frame). The coupling rows stay massless
  and out of the model, as for the other robots;
- a 3T2R platform's hinges instead close with a set of loop constraints without redundancy, so
  that the MJCF's rigid-constraint equations [M Jᵀ; J 0] are regular (test/test_mujoco_t2r.py).
  Every leg imposes the same constraint couple m (the one wrench reciprocal to its joints at home:
  the rotation about the tool axis that the legs fix), so each hinge beyond the first needs, after
  the connect at B_i, only the one rotation constraint that m does not already give: a spatial
  tendon of constant length :data:`LEVER` from the leg's axis point to a platform point
  :data:`LEVER` off the platform's axis point along e (the part of m normal to the hinge axis c),
  which holds the rotation about c x e. The first leg's hinge holds both rotations normal to c
  (tendons along e and along c x e). The rows are then 3 + 2 + 4 (n_legs - 1) = the constraints of
  the closed chains, all independent;
- the definition's optional joint ``limits`` as joint ``range`` (MuJoCo enforces them by soft
  limit constraints; the library refuses such a state instead);
- a ``motor`` (gear 1, no control limit) on every active joint, named after the actuator; no
  geoms, contacts disabled, no joint damping, friction or armature.

Solver settings (the constraints as stiff as MuJoCo allows, :data:`SOLVER`): ``solref`` = (2·dt, 1)
(time constant at its lower bound 2·timestep, critical damping), ``solimp`` = (0.9999, 0.9999,
0.001, 0.5, 2) (impedance at its maximum 0.9999, so a constraint yields at most about 1e-4 of the
force it carries), timestep 0.25 ms, the RK4 integrator, the Newton solver with tolerance 1e-12.
MuJoCo's constraint law J q̈ = −b J q̇ − k r has no J̇ q̇ term: along a motion the loop closures
are held by this stabilisation, not exactly.
"""

import math
from pathlib import Path
import xml.etree.ElementTree as ET

import numpy as np

from pkm_dynamics.core.checks import dependent_torsion, TWIST_AXES
from pkm_dynamics.core.errors import DefinitionError
from pkm_dynamics.core.optional import require
from pkm_dynamics.core.rotations import matrix_to_quaternion, quaternion_to_matrix
from pkm_dynamics.export.output import write_files
from pkm_dynamics.kinematics.chain import row_transform
from pkm_dynamics.kinematics.leg_frames import joint_columns, LegChains

HINGE_ARM = 0.05          # m: the second point on a full-frame leg's coupling axis
LEVER = 0.05              # m: a 3T2R hinge's tendon length (its platform point off the axis point)
SOLVER = {"timestep": 0.00025, "integrator": "RK4", "solver": "Newton", "tolerance": 1e-12, "iterations": 200,
          "solimp": (0.9999, 0.9999, 0.001, 0.5, 2.0)}


def _num(x):
    """Shortest text that reads back as exactly the same double."""
    return repr(float(x))


def _nums(xs):
    return " ".join(_num(x) for x in xs)


def home_ik(definition, values):
    """Leg joints (n_legs, n) at home from ``ik_seed`` (the numeric leg IK of kinematics/)."""
    return LegChains(definition, values).solve_legs(values.home_position, values.home_rotation)


def _coupling_hinge(definition):
    """True for full-frame legs with one coupling row (a revolute joint between the last leg body and
    the platform: two connects on its axis); other full-frame couplings are a DefinitionError, except
    three rows through B_i (a spherical joint: the one connect at B_i, as for the other robots)."""
    if not definition.full_frame:
        return False
    rows = len(definition.chain) - definition.n_leg_joints
    if rows == 2:
        raise DefinitionError([f"coupling_joint: a universal coupling of full-frame legs (rows "
                               f"{definition.coupling_joint} .. {len(definition.chain)}) has no MJCF layout yet "
                               "(MuJoCo has no equality constraint for it)"], definition.source)
    return rows == 1


def torsion_levers(definition, values, q_home):
    """Per leg of a 3T2R platform the tendon directions e (frame P) of its hinge's rotation
    constraints: [e, c x e] for the first leg, [e] for the others (e the unit part, normal to the
    hinge axis c, of the constraint couple m every leg imposes: leg 1's wrench reciprocal to its
    joints at home). None for other robots, and where leg 1's constraint is not a couple."""
    if not (dependent_torsion(definition.platform_dof) and _coupling_hinge(definition)):
        return None
    chains = LegChains(definition, values)
    home_r = np.asarray(values.home_rotation, float)
    point = np.asarray(values.home_position, float) + home_r @ np.asarray(values.legs[0].coupling, float)
    n = len(values.leg_chain(0))
    frames = chains.frames(0, list(q_home[0]) + [0.0] * (n - len(q_home[0])))
    twists = joint_columns(frames[1:n + 1], chains.types[0], point)
    wrench = np.linalg.svd(twists.T)[2][-1]             # (force, moment about B_1), power-orthogonal to every joint
    force, couple = wrench[:3], wrench[3:]
    if np.linalg.norm(force) * HINGE_ARM > 1e-9 * np.linalg.norm(couple):
        return None
    levers = []
    for i, leg in enumerate(values.legs):
        c = np.asarray(leg.coupling_rotation, float)[:, 2]
        m = home_r.T @ couple
        e = m - (m @ c) * c
        if not np.linalg.norm(e) > 1e-6 * np.linalg.norm(m):
            return None
        e /= np.linalg.norm(e)
        levers.append([e, np.cross(c, e)] if i == 0 else [e])
    return levers


def _inertial(parent, body):
    i = np.asarray(body.inertia, dtype=float)
    ET.SubElement(parent, "inertial", pos=_nums(body.com), mass=_num(body.mass),
                  fullinertia=_nums([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]))


def _quat_wxyz(rot):
    x, y, z, w = matrix_to_quaternion(rot)
    return [w, x, y, z]


def _add_leg(world, definition, values, i, q_home):
    parent = world
    n = definition.leg_coupling_joint(i) - 1
    leg = values.legs[i]
    chain, links = values.leg_chain(i), values.leg_links(i)      # a leg's own (asymmetric PKMs)
    for j in range(n):
        rot, pos = row_transform(chain[j], q_home[j])
        if j == 0:
            rb = np.asarray(leg.base_rotation, float)
            rot, pos = rb @ rot, np.asarray(leg.base_position, float) + rb @ pos
        body = ET.SubElement(parent, "body", name=f"leg{i + 1}_body{j + 1}", pos=_nums(pos),
                             quat=_nums(_quat_wxyz(rot)))
        _inertial(body, links[j])
        kind = "hinge" if chain[j]["type"] == "R" else "slide"
        joint = ET.SubElement(body, "joint", name=f"leg{i + 1}_q{j + 1}", type=kind, axis="0 0 1",
                              ref=_num(q_home[j]))
        limits = list(values.leg_limits(i) or ())      # optional (lo, hi) per chain row
        if j < len(limits) and limits[j] is not None:
            joint.set("range", _nums(limits[j]))               # autolimits: a limited joint
        parent = body
    r_c, p_c = row_transform(chain[n], 0.0)
    ET.SubElement(parent, "site", name=f"leg{i + 1}_coupling", pos=_nums(p_c))
    if _coupling_hinge(definition):      # a point on the coupling axis, HINGE_ARM from B_i
        ET.SubElement(parent, "site", name=f"leg{i + 1}_axis", pos=_nums(p_c + HINGE_ARM * r_c[:, 2]))


def _add_platform(world, definition, values, levers=None):
    free = [c for c in TWIST_AXES if c in definition.platform_dof]
    home_p, home_r = np.asarray(values.home_position, float), np.asarray(values.home_rotation, float)
    if len(free) == 6 or dependent_torsion(definition.platform_dof):
        body = ET.SubElement(world, "body", name="platform", pos=_nums(home_p), quat=_nums(_quat_wxyz(home_r)))
        ET.SubElement(body, "freejoint", name="platform_free")
    else:
        carrier = ET.SubElement(world, "body", name="platform_carrier", pos=_nums(home_p))
        for c in free:
            axis = _nums(np.eye(3)["xyz".index(c[-1])])
            ET.SubElement(carrier, "joint", name=f"platform_{c}", type="hinge" if c.startswith("r") else "slide",
                          axis=axis)
        body = ET.SubElement(carrier, "body", name="platform", quat=_nums(_quat_wxyz(home_r)))
    _inertial(body, values.platform)
    for i, leg in enumerate(values.legs):
        ET.SubElement(body, "site", name=f"platform_coupling{i + 1}", pos=_nums(leg.coupling))
        if _coupling_hinge(definition):
            axis = np.asarray(leg.coupling_rotation, float)[:, 2]
            ET.SubElement(body, "site", name=f"platform_axis{i + 1}", pos=_nums(leg.coupling + HINGE_ARM * axis))
        for k, e in enumerate(levers[i] if levers else ()):
            ET.SubElement(body, "site", name=f"platform_lever{i + 1}_{k + 1}",
                          pos=_nums(leg.coupling + HINGE_ARM * axis + LEVER * e))


def mjcf_text(definition, values=None):
    """The MJCF document (str) of ``definition`` with ``values`` (default: its own)."""
    values = definition.values() if values is None else values
    free = [c for c in TWIST_AXES if c in definition.platform_dof]
    if any(c in ("rx", "ry") for c in free) and len(free) != 6 and not dependent_torsion(free):
        raise DefinitionError([f"platform_dof: {free} has no MJCF platform joint layout (only 3T3R platforms "
                               "rotate about x/y)"], definition.source)
    hinge = _coupling_hinge(definition)
    q_home = home_ik(definition, values)
    dt = SOLVER["timestep"]
    root = ET.Element("mujoco", model=definition.name)
    ET.SubElement(root, "compiler", angle="radian", autolimits="true")
    opt = ET.SubElement(root, "option", timestep=_num(dt), integrator=SOLVER["integrator"], solver=SOLVER["solver"],
                        tolerance=_num(SOLVER["tolerance"]), iterations=str(SOLVER["iterations"]),
                        gravity=_nums(values.gravity))
    ET.SubElement(opt, "flag", contact="disable")
    world = ET.SubElement(root, "worldbody")
    for i in range(len(values.legs)):
        _add_leg(world, definition, values, i, q_home[i])
    levers = torsion_levers(definition, values, q_home)
    _add_platform(world, definition, values, levers)
    if levers:
        _add_lever_tendons(root, levers)
    eq = ET.SubElement(root, "equality")
    solref, solimp = _nums([2 * dt, 1.0]), _nums(SOLVER["solimp"])
    for i in range(len(values.legs)):
        ET.SubElement(eq, "connect", name=f"loop{i + 1}", site1=f"leg{i + 1}_coupling",
                      site2=f"platform_coupling{i + 1}", solref=solref, solimp=solimp)
        for k in range(len(levers[i]) if levers else 0):
            ET.SubElement(eq, "tendon", name=f"loop{i + 1}_lever{k + 1}", tendon1=f"leg{i + 1}_lever{k + 1}",
                          solref=solref, solimp=solimp)
        if hinge and not levers:
            ET.SubElement(eq, "connect", name=f"loop{i + 1}_axis", site1=f"leg{i + 1}_axis",
                          site2=f"platform_axis{i + 1}", solref=solref, solimp=solimp)
    act = ET.SubElement(root, "actuator")
    for name, (i, j) in zip(definition.actuator_names, definition.actuators):    # every active joint
        ET.SubElement(act, "motor", name=name, joint=f"leg{i + 1}_q{j + 1}", gear="1", ctrllimited="false")
    ET.indent(root)
    return ET.tostring(root, encoding="unicode") + "\n"


def _add_lever_tendons(root, levers):
    """The spatial tendons of :func:`torsion_levers`: leg i's axis point to its platform lever
    point (length LEVER at the assembled home, qpos0, which the tendon equality keeps)."""
    tendons = ET.SubElement(root, "tendon")
    for i, leg_levers in enumerate(levers):
        for k in range(len(leg_levers)):
            spatial = ET.SubElement(tendons, "spatial", name=f"leg{i + 1}_lever{k + 1}")
            ET.SubElement(spatial, "site", site=f"leg{i + 1}_axis")
            ET.SubElement(spatial, "site", site=f"platform_lever{i + 1}_{k + 1}")


def export_mjcf(definition, values, out_dir):
    """Write ``out_dir/<name>.xml`` (folder created) and return its Path."""
    name = f"{definition.name}.xml"
    write_files(out_dir, {name: mjcf_text(definition, values)})
    return Path(out_dir) / name


# ---- state mapping (used by the tests and by anyone driving the MJCF with this library's states) ----


def qpos_qvel(mj_model, definition, values, position, quaternion_xyzw, linear_velocity, angular_velocity,
              leg_q, leg_qd):
    """MuJoCo qpos, qvel of a platform state and its leg joints (n_legs, n) and rates."""
    mujoco = require("mujoco")

    qpos, qvel = np.array(mj_model.qpos0, dtype=float), np.zeros(mj_model.nv)
    for i in range(len(leg_q)):
        for j in range(len(leg_q[i])):
            jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, f"leg{i + 1}_q{j + 1}")
            qpos[mj_model.jnt_qposadr[jid]], qvel[mj_model.jnt_dofadr[jid]] = leg_q[i][j], leg_qd[i][j]
    free = [c for c in TWIST_AXES if c in definition.platform_dof]
    x, y, z, w = (float(c) for c in quaternion_xyzw)
    if len(free) == 6 or dependent_torsion(definition.platform_dof):
        jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, "platform_free")
        a, d = mj_model.jnt_qposadr[jid], mj_model.jnt_dofadr[jid]
        qpos[a:a + 7] = list(position) + [w, x, y, z]
        qvel[d:d + 3] = linear_velocity
        qvel[d + 3:d + 6] = quaternion_to_matrix([x, y, z, w]).T @ np.asarray(angular_velocity, float)  # body frame
        return qpos, qvel
    home_p = np.asarray(values.home_position, float)
    home_rz = math.atan2(values.home_rotation[1][0], values.home_rotation[0][0])
    for c in free:
        jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, f"platform_{c}")
        k = "xyz".index(c[-1])
        if c == "rz":
            qpos[mj_model.jnt_qposadr[jid]] = _wrap(2 * math.atan2(z, w) - home_rz)
            qvel[mj_model.jnt_dofadr[jid]] = angular_velocity[2]
        else:
            qpos[mj_model.jnt_qposadr[jid]] = position[k] - home_p[k]
            qvel[mj_model.jnt_dofadr[jid]] = linear_velocity[k]
    return qpos, qvel


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def platform_acceleration(mj_model, mj_data, definition):
    """(linear, angular) acceleration of the platform in frame 0 from ``mj_data.qacc``."""
    mujoco = require("mujoco")

    free = [c for c in TWIST_AXES if c in definition.platform_dof]
    lin, ang = np.zeros(3), np.zeros(3)
    if len(free) == 6 or dependent_torsion(definition.platform_dof):
        jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, "platform_free")
        d = mj_model.jnt_dofadr[jid]
        bid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, "platform")
        rot = np.asarray(mj_data.xmat[bid], float).reshape(3, 3)
        return np.array(mj_data.qacc[d:d + 3]), rot @ np.array(mj_data.qacc[d + 3:d + 6])   # dω = R dω_body
    for c in free:
        jid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_JOINT, f"platform_{c}")
        (ang if c == "rz" else lin)["xyz".index(c[-1])] = mj_data.qacc[mj_model.jnt_dofadr[jid]]
    return lin, ang


def platform_pose(mj_model, mj_data):
    """(position, quaternion xyzw) of the platform body in frame 0."""
    mujoco = require("mujoco")

    bid = mujoco.mj_name2id(mj_model, mujoco.mjtObj.mjOBJ_BODY, "platform")
    w, x, y, z = mj_data.xquat[bid]
    return np.array(mj_data.xpos[bid]), np.array([x, y, z, w])
