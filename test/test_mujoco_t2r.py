"""MuJoCo (an engine nobody here wrote) against the dynamics of a 3T2R platform (5-RRRPR, outside
config/robots) on the exported MJCF, whose loops close with a constraint set without redundancy
(export/mjcf.py: each hinge beyond the first holds only the rotation the legs' common constraint
couple does not; ``torsion_levers``).

At states of the reference's own loop closure (test/pkm_reference/tool_axis_reference.py) under our
efforts for them:

- MuJoCo's mechanics with rigid constraints: its mass matrix (mj_fullM), bias forces (qfrc_bias:
  Coriolis, centrifugal, gravity), actuator forces and constraint Jacobian (efc_J, square rank:
  nv − 5 rows, all independent), the constraints' bias acceleration J̇ q̇ by 4th-order differences
  of efc_J along MuJoCo's own integration of qvel (mj_integratePos), and the regular system
  [M Jᵀ; J 0] [q̈; λ] = [τ − c; −J̇ q̇]: its platform acceleration (the dependent ω̇ included) and its
  leg joint accelerations are the state's;
- the strut's inertia changed in the MJCF only: the rigid answer is far off (the check can fail).

MuJoCo's own soft solver (mj_forward) is no reference for this robot: its rows are close to
dependent (the smallest eigenvalue of J M⁻¹ Jᵀ scaled to unit diagonal is ~4e-4 at these states),
and the softness at MuJoCo's maximum impedance 0.9999 (a regularisation of 1e-4 of that diagonal)
leaves platform accelerations off by factors, the extrapolation to rigid constraints too.
"""

import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.core.rotations import matrix_to_quaternion
from pkm_reference.states import random_gravity
from pkm_reference.tool_axis_reference import TiltTrajectory, ToolAxisReference

mujoco = pytest.importorskip("mujoco")

ROBOT = Path(__file__).resolve().parent / "robots" / "t2r" / "5RRRPR.yaml"
RIGID_RTOL = 1e-6
H = 1e-4                  # s: the step of the differences of efc_J along qvel


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    from pkm_dynamics.export.mjcf import export_mjcf

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # a NumPy fallback warning where no C compiler is there
        model = load_model(str(ROBOT)).with_values(gravity=list(random_gravity(np.random.default_rng(23))))
    ref = ToolAxisReference(model.definition, model.values)
    traj = TiltTrajectory(model.values.home_position, tilt=0.15, seed=4)
    states = [ref.state(traj, t) for t in (0.3, 0.9, 1.6)]
    root = tmp_path_factory.mktemp("mjcf_t2r")
    mm = mujoco.MjModel.from_xml_path(str(export_mjcf(model.definition, model.values, root / "as_defined")))
    return model, states, root, mm


def _load_state(mm, md, model, s):
    """MuJoCo's qpos, qvel, ctrl at the reference state ``s`` (the closed orientation, ω with the
    dependent rate, our leg joints and efforts); returns our result there."""
    from pkm_dynamics.export.mjcf import qpos_qvel

    r = model.inverse_dynamics(s["position"], matrix_to_quaternion(s["rotation_in"]), s["v"], s["w_in"], s["a"],
                               s["dw_in"])
    dr = r.dependent_rotation
    md.qpos[:], md.qvel[:] = qpos_qvel(mm, model.definition, model.values, s["position"], dr.quaternion_xyzw, s["v"],
                                       dr.angular_velocity, r.leg_joint_positions, r.leg_joint_velocities)
    md.ctrl[:] = r.actuator_efforts
    mujoco.mj_forward(mm, md)
    return r


def _constraint_jacobian(mm, md, qpos):
    md.qpos[:] = qpos
    mujoco.mj_forward(mm, md)
    return md.efc_J.reshape(md.nefc, mm.nv).copy()


def _rigid_acceleration(mm, md):
    """q̈ of MuJoCo's mechanics with rigid constraints at md's qpos, qvel, ctrl (md is left there)."""
    qpos, qvel = md.qpos.copy(), md.qvel.copy()
    mass = np.zeros((mm.nv, mm.nv))
    mujoco.mj_fullM(mm, md, mass)
    force = md.qfrc_actuator - md.qfrc_bias
    jac = md.efc_J.reshape(md.nefc, mm.nv).copy()
    shifted = {}
    for k in (-2, -1, 1, 2):
        q = qpos.copy()
        mujoco.mj_integratePos(mm, q, qvel, k * H)
        shifted[k] = _constraint_jacobian(mm, md, q)
    jdot = (shifted[-2] - 8 * shifted[-1] + 8 * shifted[1] - shifted[2]) / (12 * H)
    md.qpos[:] = qpos
    mujoco.mj_forward(mm, md)
    assert np.linalg.matrix_rank(jac, tol=1e-9) == len(jac)          # the KKT matrix is regular
    kkt = np.block([[mass, jac.T], [jac, np.zeros((len(jac), len(jac)))]])
    qacc = np.linalg.solve(kkt, np.concatenate([force, -jdot @ qvel]))[:mm.nv]
    return qacc, {"mass": mass, "bias": md.qfrc_bias.copy(), "actuator": md.qfrc_actuator.copy(), "jac": jac,
                  "jdot_qvel": jdot @ qvel}


def _our_qacc(mm, md, model, r, linear_acceleration):
    """MuJoCo's q̈ of our motion: the free joint's [a; Rᵀ ω̇] (ω̇ of our result ``r``, its dependent
    part included), then our leg joint accelerations."""
    from pkm_dynamics.export.mjcf import platform_pose
    from pkm_dynamics.core.rotations import quaternion_to_matrix

    qacc = np.zeros(mm.nv)
    d = mm.jnt_dofadr[mm.joint("platform_free").id]
    rot = quaternion_to_matrix(platform_pose(mm, md)[1])
    qacc[d:d + 3] = linear_acceleration
    qacc[d + 3:d + 6] = rot.T @ np.asarray(r.dependent_rotation.angular_acceleration)
    legs = np.asarray(r.leg_joint_accelerations)
    for i in range(len(model.definition.legs)):
        for j in range(model.definition.n_leg_joints):
            qacc[mm.jnt_dofadr[mm.joint(f"leg{i + 1}_q{j + 1}").id]] = legs[i, j]
    return qacc


def _inverse_residuals(mm, md, model, r, s, terms):
    """Our motion against MuJoCo's constraints, J q̈ + J̇ q̇ = 0, and our efforts against its
    M q̈ + c up to a constraint reaction, Nᵀ (M q̈ + c − τ) = 0 on the null space N of J (the
    free motions): both relative residuals."""
    ours = _our_qacc(mm, md, model, r, s["a"])
    free = np.linalg.svd(terms["jac"])[2][len(terms["jac"]):].T
    residual = free.T @ (terms["mass"] @ ours + terms["bias"] - terms["actuator"])
    return (float(np.linalg.norm(residual) / np.linalg.norm(free.T @ terms["actuator"])),
            _rel(-terms["jac"] @ ours, terms["jdot_qvel"]))


def _platform(mm, md, model, qacc):
    from pkm_dynamics.export.mjcf import platform_acceleration

    md.qacc[:] = qacc
    return np.concatenate(platform_acceleration(mm, md, model.definition))


def _leg_accelerations(mm, qacc, n_legs, n):
    return np.array([[qacc[mm.jnt_dofadr[mm.joint(f"leg{i + 1}_q{j + 1}").id]] for j in range(n)]
                     for i in range(n_legs)])


def _rel(ours, theirs):
    return float(np.linalg.norm(np.asarray(ours) - theirs) / np.linalg.norm(theirs))


def test_the_loop_constraints_have_no_redundancy(setup):
    """nv − 5 constraint rows (the platform's five DOF are all that is left), of full rank, closed at
    every reference state; our leg rates and ω with its dependent rate satisfy them."""
    model, states, _, mm = setup
    md = mujoco.MjData(mm)
    for s in states:
        _load_state(mm, md, model, s)
        jac = md.efc_J.reshape(md.nefc, mm.nv)
        assert md.nefc == mm.nv - model.dof and np.linalg.matrix_rank(jac, tol=1e-9) == md.nefc
        assert np.max(np.abs(md.efc_pos)) < 1e-9
        assert np.max(np.abs(jac @ md.qvel)) <= 1e-12 * np.max(np.abs(md.qvel))


def test_mujoco_rigid_dynamics_under_our_efforts(setup):
    model, states, root, mm = setup
    md = mujoco.MjData(mm)
    worst = worst_legs = worst_inverse = 0.0
    for s in states:
        r = _load_state(mm, md, model, s)
        qacc, terms = _rigid_acceleration(mm, md)
        want = np.concatenate([s["a"], s["dw"]])           # the reference's closed ω̇, dependent part included
        worst = max(worst, _rel(_platform(mm, md, model, qacc), want))
        # inverse: our motion satisfies MuJoCo's constraints, J q̈ + J̇ q̇ = 0, and our efforts balance its
        # M q̈ + c up to a constraint reaction: Nᵀ (M q̈ + c − τ) = 0 on the null space N of J (the free motions)
        worst_inverse = max(worst_inverse, *_inverse_residuals(mm, md, model, r, s, terms))
        legs = _leg_accelerations(mm, qacc, len(model.definition.legs), model.definition.n_leg_joints)
        worst_legs = max(worst_legs, _rel(legs, np.asarray(r.leg_joint_accelerations)[:, :legs.shape[1]]))
    print(f"\nMUJOCO 5-RRRPR (3T2R), rigid constraints: platform acceleration rel. error {worst:.3g}, "
          f"leg joint accelerations {worst_legs:.3g}; inverse (constraints, efforts on the free motions) "
          f"{worst_inverse:.3g}")
    assert worst <= RIGID_RTOL and worst_legs <= RIGID_RTOL and worst_inverse <= RIGID_RTOL


def test_a_changed_strut_inertia_is_seen(setup):
    from pkm_dynamics.export.mjcf import export_mjcf

    model, states, root, _ = setup
    links = list(model.values.links)
    links[3] = replace(links[3], mass=links[3].mass * 1.2)
    mm = mujoco.MjModel.from_xml_path(str(export_mjcf(model.definition, model.with_values(links=links).values,
                                                      root / "heavier_strut")))
    md = mujoco.MjData(mm)
    s = states[0]
    r = _load_state(mm, md, model, s)
    qacc, terms = _rigid_acceleration(mm, md)
    assert _rel(_platform(mm, md, model, qacc), np.concatenate([s["a"], s["dw"]])) > 1e3 * RIGID_RTOL
    efforts, constraints = _inverse_residuals(mm, md, model, r, s, terms)
    assert efforts > 1e3 * RIGID_RTOL and constraints < RIGID_RTOL       # the mass is wrong, the kinematics not
