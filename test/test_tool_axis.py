"""3T2R platforms (robot-definition.md "3T2R platforms"): the rotation about the tool axis is fixed
by the legs. The 5-RRRPR test robot (outside config/robots) against independent references on
states of an independent loop closure (test/pkm_reference/tool_axis_reference.py: scipy least
squares over all legs and the torsion, finite-difference rates, Pinocchio RNEA, the constraint
reaction instead of any projection), the power balance, and the refusals of the paths that do not
handle it."""

import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from pkm_dynamics import load_model
from pkm_dynamics.core.checks import condition_1norm
from pkm_dynamics.core.errors import DefinitionError, ForwardKinematicsError, StateError
from pkm_dynamics.core.rotations import matrix_to_quaternion, quaternion_to_matrix, rotation_vector_to_matrix
from pkm_dynamics.definition.load import load_definition, load_definition_text
from pkm_dynamics.runtime.forward_kinematics import home_mode_sign
from pkm_reference.states import random_gravity
from pkm_reference.tool_axis_reference import TiltTrajectory, ToolAxisReference

ROBOT = Path(__file__).resolve().parent / "robots" / "t2r" / "5RRRPR.yaml"
EXTRA_LINK = 3          # the strut (body 4): beyond the three bodies the method's restriction allows
RTOL = 1e-9
H = 0.01                # time step of dE/dt, the reference's finite-difference step (shared closed poses)


def reference_setup(seed):
    """Definition, main model and values under a random gravity (``seed``), the independent
    reference and the reference trajectory around home (shared by the 3T2R test modules)."""
    d = load_definition(ROBOT)
    g = random_gravity(np.random.default_rng(seed))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # a NumPy fallback warning where no C compiler is there
        model = load_model(str(ROBOT)).with_values(gravity=list(g))
    values = d.values(gravity=g)
    ref = ToolAxisReference(d, values)
    return d, model, values, ref, TiltTrajectory(values.home_position, tilt=0.15, seed=4)


@pytest.fixture(scope="module")
def robot():
    d, model, values, ref, traj = reference_setup(23)
    states = [ref.state(traj, t) for t in (0.0, 0.6, 1.2)]
    return d, model, values, ref, traj, states


def _evaluate(model, s):
    return model.inverse_dynamics(s["position"], matrix_to_quaternion(s["rotation_in"]), s["v"], s["w_in"], s["a"],
                                  s["dw_in"])


def _rel(ours, theirs):
    return float(np.max(np.abs(np.asarray(ours) - theirs)) / np.max(np.abs(theirs)))


def _efforts_deviation(model, ref, states):
    return max(_rel(_evaluate(model, s).actuator_efforts, ref.inverse_dynamics_closed(s)["actuator_efforts"])
               for s in states)


def test_definition_and_refusals():
    data = yaml.safe_load(ROBOT.read_text())
    d = load_definition(ROBOT)
    assert d.dof == 5 and d.full_frame
    for leg in data["legs"]:
        del leg["coupling_euler"]
    with pytest.raises(DefinitionError, match=r"platform_dof: 3T2R \(dependent rotation about the tool axis\) needs "
                                              "full-frame legs"):
        load_definition_text(yaml.safe_dump(data, sort_keys=False), "robots/t2r.yaml")


def test_against_the_pinocchio_reference(robot):
    """Efforts, the dependent rotation (ψ, ω, ω̇, orientation), the leg motion and the actuator rates
    agree with the reference; the torsion and the dependent rate are far from zero."""
    d, model, values, ref, traj, states = robot
    worst = dependent = 0.0
    m = d.n_leg_joints
    for s in states:
        r, o = _evaluate(model, s), ref.inverse_dynamics_closed(s)
        dr = r.dependent_rotation
        assert abs(float(dr.torsion) - s["torsion"]) < 1e-12
        rot = np.array(matrix_to_quaternion(s["rotation"]))
        assert min(np.max(np.abs(dr.quaternion_xyzw - rot)), np.max(np.abs(dr.quaternion_xyzw + rot))) < 1e-12
        assert _rel(dr.angular_velocity, s["w"]) < 1e-12 and _rel(dr.angular_acceleration, s["dw"]) < 1e-9
        for ours, theirs in ((r.actuator_efforts, o["actuator_efforts"]), (dr.full_wrench, o["full_wrench"]),
                             (r.actuator_velocities, o["actuator_velocities"]), (r.leg_joint_positions, s["q"][:, :m]),
                             (r.leg_joint_velocities, o["leg_joint_velocities"][:, :m]),
                             (r.leg_joint_accelerations, o["leg_joint_accelerations"][:, :m])):
            worst = max(worst, _rel(ours, theirs))
        z = s["rotation_in"][:, 2]
        dependent = max(dependent, abs(s["torsion"]), abs(s["w"] @ z) / np.linalg.norm(s["w"]))
    print(f"\n5-RRRPR: max relative deviation from the Pinocchio reference {worst:.2e}; largest |torsion| or "
          f"tool-axis share of ω {dependent:.2e}")
    assert worst < RTOL
    assert dependent > 1e-3


def test_the_reference_sees_the_extra_link(robot):
    d, model, values, ref, traj, states = robot
    b = values.links[EXTRA_LINK]
    links = [None] * len(values.links)
    links[EXTRA_LINK] = {"inertia": (np.asarray(b.inertia) * 4.0 + np.trace(b.inertia) * np.eye(3)).tolist()}
    worst = _efforts_deviation(model.with_values(links=links), ref, states[:2])
    print(f"\n5-RRRPR: strut inertia perturbed: deviation {worst:.2e}")
    assert worst > 1e3 * RTOL


def _energy_rates(ref, traj, times):
    """(closed states at ``times``, dE/dt there from the reference's energies, 6th-order differences)."""
    states, rates = [], []
    for t in times:
        states.append(ref.state(traj, t))
        e = []
        for k in (-3, -2, -1, 1, 2, 3):
            u = ref.state(traj, t + k * H)
            o = ref.inverse_dynamics_closed(u)
            e.append(sum(ref.energy(u["q"], o["leg_joint_velocities"], u["position"], u["rotation"], u["v"], u["w"])))
        rates.append((-e[0] + 9 * e[1] - 45 * e[2] + 45 * e[3] - 9 * e[4] + e[5]) / (60 * H))
    return states, np.array(rates)


def _power_residual(model, states, rates):
    powers = []
    for s in states:
        r = _evaluate(model, s)
        powers.append(float(r.actuator_efforts @ r.actuator_velocities))
        rot = s["rotation"]
        sdot = np.concatenate([s["v"], [s["w"] @ rot[:, 0], s["w"] @ rot[:, 1]]])     # the five free coordinates
        assert abs(powers[-1] - r.platform_wrench @ sdot) < 1e-12 * max(1.0, abs(powers[-1]))
    powers = np.array(powers)
    assert np.max(np.abs(powers)) > 1e-3
    return float(np.max(np.abs(powers - rates)) / np.max(np.abs(powers)))


def test_power_balance(robot):
    """τ_a·q̇_a = τ_s·ṡ = d/dt (T + U), Pinocchio energies of the whole leg chains and the platform."""
    d, model, values, ref, traj, states = robot
    links = [None] * len(values.links)
    b = values.links[EXTRA_LINK]
    links[EXTRA_LINK] = {"inertia": (np.asarray(b.inertia) * 4.0 + np.trace(b.inertia) * np.eye(3)).tolist()}
    closed, rates = _energy_rates(ref, traj, (0.3, 1.4))
    res = _power_residual(model, closed, rates)
    perturbed = _power_residual(model.with_values(links=links), closed, rates)
    print(f"\n5-RRRPR: power balance residual {res:.2e}; with the strut inertia perturbed {perturbed:.2e}")
    assert res < RTOL
    assert perturbed > 1e3 * RTOL


def test_terms_and_regressor_agree_with_the_wrench(robot):
    d, model, values, ref, traj, states = robot
    s = states[1]
    r = _evaluate(model, s)
    args = (s["position"], matrix_to_quaternion(s["rotation_in"]), s["v"], s["w_in"])
    mass, c, g = model.dynamics_terms(*args)
    dw = r.dependent_rotation.angular_acceleration
    assert mass.shape == (5, 5)
    sdd = np.concatenate([s["a"], [dw @ s["rotation"][:, 0], dw @ s["rotation"][:, 1]]])      # d/dt of ṡ
    assert np.allclose(mass @ sdd + c + g, r.platform_wrench, rtol=1e-10, atol=1e-10)
    y, _ = model.regressor(*args, s["a"], s["dw_in"])
    assert np.allclose(y @ model.dynamics_parameters(), r.platform_wrench, rtol=1e-10, atol=1e-10)


def test_batch_equals_single_states(robot):
    d, model, values, ref, traj, states = robot
    stack = {k: np.array([s[k] for s in states[:3]]) for k in ("position", "v", "w_in", "a", "dw_in")}
    quats = np.array([matrix_to_quaternion(s["rotation_in"]) for s in states[:3]])
    batch = model.inverse_dynamics(stack["position"], quats, stack["v"], stack["w_in"], stack["a"], stack["dw_in"])
    for k, s in enumerate(states[:3]):
        one = _evaluate(model, s)
        assert np.allclose(batch.actuator_efforts[k], one.actuator_efforts, rtol=1e-10, atol=1e-12)
        assert np.allclose(batch.dependent_rotation.torsion[k], one.dependent_rotation.torsion, atol=1e-12)


def test_a_rate_along_the_tool_axis_is_refused(robot):
    d, model, values, ref, traj, states = robot
    s = states[0]
    z = s["rotation_in"][:, 2]
    for w, dw, name in ((s["w_in"] + 1e-6 * z, s["dw_in"], "angular_velocity"),
                        (s["w_in"], s["dw_in"] - 1e-6 * z, "angular_acceleration")):
        with pytest.raises(StateError, match=f"{name} has .* along the tool axis z of the orientation; for platform "
                                             r"DOF .* \(3T2R\) that component is dependent"):
            model.inverse_dynamics(s["position"], matrix_to_quaternion(s["rotation_in"]), s["v"], w, s["a"], dw)


def test_mujoco_sees_the_dependent_rate_close_the_loops(robot, tmp_path):
    """MuJoCo (the MJCF export: a free platform, each leg's coupling hinge as a connect and lever
    tendons, export/mjcf.py) as an independent check of the dependent rotation: our closed pose
    closes every loop and our ω (with the dependent rate) and leg rates satisfy MuJoCo's constraint
    Jacobian, J_eq q̇ = 0; ω without the dependent rate does not. (Its dynamics:
    test/test_mujoco_t2r.py.)"""
    mujoco = pytest.importorskip("mujoco")
    from pkm_dynamics.export.mjcf import export_mjcf, qpos_qvel

    d, model, values, ref, traj, states = robot
    mm = mujoco.MjModel.from_xml_path(str(export_mjcf(model.definition, model.values, tmp_path)))
    md = mujoco.MjData(mm)
    assert mm.nu == 5 and mm.neq == 2 * len(d.legs) + 1       # a connect and a tendon per leg, one more tendon
    for s in states:
        r = _evaluate(model, s)
        dr = r.dependent_rotation
        residual = []
        for w in (dr.angular_velocity, s["w_in"]):
            qpos, qvel = qpos_qvel(mm, d, model.values, s["position"], dr.quaternion_xyzw, s["v"], w,
                                   r.leg_joint_positions, r.leg_joint_velocities)
            md.qpos[:], md.qvel[:] = qpos, qvel
            mujoco.mj_forward(mm, md)
            for i in range(len(d.legs)):
                gap = md.site(f"leg{i + 1}_coupling").xpos - md.site(f"platform_coupling{i + 1}").xpos
                assert np.linalg.norm(gap) <= 1e-9
            residual.append(np.abs(md.efc_J.reshape(md.nefc, mm.nv) @ qvel).max() / np.abs(qvel).max())
        assert residual[0] < 1e-12 and residual[1] > 1e-5, residual


def test_evaluate_service_answer_carries_the_full_wrench(robot):
    """The node's ~/evaluate answer (geometry_msgs/Wrench in frame 0): for 3T2R the full platform
    wrench τ_s6, since the five rows of τ_s are not frame-0 axes."""
    pytest.importorskip("rclpy")
    from std_msgs.msg import Header

    from pkm_dynamics.ros.interfaces import EvaluateInverseDynamics
    from pkm_dynamics.ros.messages import fill_evaluation

    d, model, values, ref, traj, states = robot
    r = _evaluate(model, states[1])
    response = fill_evaluation(EvaluateInverseDynamics.Response(), Header(), list(model.actuator_names), model, r)
    w = response.platform_wrench
    got = [w.force.x, w.force.y, w.force.z, w.torque.x, w.torque.y, w.torque.z]
    assert got == pytest.approx(list(r.dependent_rotation.full_wrench), rel=1e-15)
    assert len(response.platform_wrench_rows) == 6


def _actuator_positions(ref, q):
    return np.array([q[i][leg.active] for i, leg in enumerate(ref.legs)])


def _mode_along(model, traj, times):
    """(sign(det J_s^qa), κ₁(J_s^qa)) of the model along ``traj`` from home (the leg IK warm-started
    sample by sample, home to traj(0) in ten steps, as the reference's closure continues)."""
    import pinocchio as pin      # reason: log3 of the start's rotation (the reference's dependency)

    data, zero, out = model.create_data(), np.zeros(3), []
    home = np.asarray(model.values.home_position, float)
    p0, _, _, r0 = traj(times[0])
    steps = [(home + f * (p0 - home), pin.exp3(f * pin.log3(r0))) for f in np.linspace(0.0, 1.0, 11)]
    for p, r in steps + [traj(t)[::3] for t in times]:
        j = np.asarray(model.inverse_dynamics(p, matrix_to_quaternion(r), zero, zero, zero, zero,
                                              data=data).inverse_jacobian)
        out.append((np.sign(np.linalg.det(j)), condition_1norm(j, np.linalg.inv(j))))
    return np.array(out)


def _reference_jacobian(ref, position, rotation_in, h=1e-6):
    """∂q_a/∂(x, y, z, tilts about the closed x_P, y_P) by central differences of the reference's
    loop closure: J_s^qa without the model."""
    _, rot, _ = ref.closed_pose(position, rotation_in)
    cols = []
    for k in range(5):
        dp, dr = np.zeros(3), np.zeros(3)
        if k < 3:
            dp[k] = h
        else:
            dr = h * rot[:, k - 3]
        plus = _actuator_positions(ref, ref.closed_pose(position + dp, rotation_vector_to_matrix(dr) @ rotation_in)[2])
        minus = _actuator_positions(ref, ref.closed_pose(position - dp, rotation_vector_to_matrix(-dr) @ rotation_in)[2])
        cols.append((plus - minus) / (2 * h))
    ref.closed_pose(position, rotation_in)
    return np.column_stack(cols)


def test_reference_trajectories_stay_in_the_home_assembly_mode(robot):
    """The states every 3T2R test validates (TiltTrajectory, tilt 0.15 and 0.2) are reached from home
    without a parallel singularity: det J_s^qa keeps home's sign, κ₁ ≤ 1e3. Tilting about y instead
    (φ(t) = 0 ± 1.5) crosses det J_s^qa = 0 at a tilt of about 0.06 rad; the reference's own
    J_s^qa (differences of its loop closure) changes sign there too."""
    d, model, values, ref, traj, states = robot
    sign, times = home_mode_sign(model), np.arange(0.0, 2.6, 0.02)
    for trajectory in (traj, TiltTrajectory(values.home_position, tilt=0.2, seed=4)):
        mode = _mode_along(model, trajectory, times)
        assert np.all(mode[:, 0] == sign) and np.max(mode[:, 1]) <= 1e3, np.max(mode[:, 1])
    about_y = TiltTrajectory(values.home_position, tilt=0.15, seed=4, direction=0.0, spread=1.5)
    mode = _mode_along(model, about_y, times)[11:]
    changes = np.nonzero(np.diff(mode[:, 0]))[0]
    assert len(changes) > 0
    k = changes[0] + 1
    before, after = (about_y(t) for t in times[k - 1:k + 1])
    assert 0.04 < np.arccos(before[3][2, 2]) < 0.1
    reference = ToolAxisReference(d, values)
    dets = [np.linalg.det(_reference_jacobian(reference, s[0], s[3])) for s in (before, after)]
    assert np.sign(dets[0]) == mode[k - 1, 0] and np.sign(dets[1]) == mode[k, 0], dets


def test_forward_kinematics_recovers_the_reference_pose(robot):
    """Forward kinematics of the reference's actuator positions (its own closure's leg joints),
    started 5 mm and 0.025 rad off, gives back the reference's position and tool axis in Newton's
    quadratic convergence: it steps the tilts about the closed orientation's x and y axes, as
    J_s^qa's columns are (about frame 0's axes it needs up to 8 iterations). A pose beyond the
    parallel singularity (tilted 0.08 rad about y at home's position: det J_s^qa of the other sign)
    is refused as another assembly mode; from home, Newton finds the home-mode pose of the same
    actuator positions, 5 cm away, which the reference's closure confirms."""
    d, model, values, ref, traj, states = robot
    wide = TiltTrajectory(values.home_position, tilt=0.2, seed=4)
    for s in states + [ref.state(wide, t) for t in (0.3, 0.9, 1.5, 2.1)]:
        q_a = _actuator_positions(ref, s["q"])
        start = (s["position"] + 0.005,
                 matrix_to_quaternion(rotation_vector_to_matrix(np.array([0.02, -0.015, 0.0])) @ s["rotation_in"]))
        position, quaternion, iterations = model.forward_kinematics(q_a, initial_pose=start)
        axis = quaternion_to_matrix(quaternion)[:, 2]
        assert np.max(np.abs(position - s["position"])) < 1e-9 and np.max(np.abs(axis - s["rotation"][:, 2])) < 1e-9
        assert iterations <= 6
    home = np.asarray(values.home_position, float)
    other = ToolAxisReference(d, values)
    beyond = np.array([[np.cos(0.08), 0.0, np.sin(0.08)], [0.0, 1.0, 0.0], [-np.sin(0.08), 0.0, np.cos(0.08)]])
    q_a = _actuator_positions(other, other.closed_pose(home, beyond)[2])
    zero = np.zeros(3)
    at = model.inverse_dynamics(home, matrix_to_quaternion(beyond), zero, zero, zero, zero)
    assert np.sign(np.linalg.det(at.inverse_jacobian)) != home_mode_sign(model)
    with pytest.raises(ForwardKinematicsError, match="another assembly mode"):
        model.forward_kinematics(q_a, initial_pose=(home + 0.002, matrix_to_quaternion(beyond)))
    position, quaternion, _ = model.forward_kinematics(q_a)
    assert np.linalg.norm(position - home) > 0.03
    found = _actuator_positions(other, other.closed_pose(position, quaternion_to_matrix(quaternion))[2])
    assert np.max(np.abs(found - q_a)) < 1e-9
