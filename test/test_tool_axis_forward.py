"""Forward dynamics and simulation of a 3T2R platform (robot-definition.md "3T2R platforms") on the
5-RRRPR test robot (outside config/robots), against references that share no code with it:

- the Pinocchio reference's efforts on states of its own loop closure (test/pkm_reference/
  tool_axis_reference.py) give back those states' accelerations, the dependent ω̇ included;
- ½ ṡᵀ M ṡ is the reference's kinetic energy of every leg body and the platform;
- along a simulated free motion the kinetic energy (no gravity) and T + U (gravity; U of every body
  from the reference) stay constant, and the simulated pose lies on the reference's loop closure;
- the round trip through the inverse dynamics, the external wrench, the controllers.
"""

import warnings
from pathlib import Path

import numpy as np
import pytest

import pkm_dynamics
from pkm_dynamics import load_model
from pkm_dynamics.core.rotations import matrix_to_quaternion, quaternion_to_matrix
from pkm_dynamics.kinematics.trajectory import random_states
from pkm_dynamics.runtime.forward import kinetic_energy, prepare
from pkm_reference.states import random_gravity
from pkm_reference.tool_axis_reference import TiltTrajectory, ToolAxisReference

ROBOT = Path(__file__).resolve().parent / "robots" / "t2r" / "5RRRPR.yaml"


@pytest.fixture(scope="module")
def robot():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # the NumPy fallback warning (no C evaluator for 3T2R)
        base = load_model(str(ROBOT))
    model = base.with_values(gravity=list(random_gravity(np.random.default_rng(23))))
    ref = ToolAxisReference(model.definition, model.values)
    traj = TiltTrajectory(model.values.home_position, tilt=0.15, seed=4)
    states = [ref.state(traj, t) for t in (0.4, 1.1)]
    return model, ref, states


def _rel(ours, theirs):
    return float(np.max(np.abs(np.asarray(ours) - theirs)) / np.max(np.abs(theirs)))


def _inputs(s):
    return s["position"], matrix_to_quaternion(s["rotation_in"]), s["v"], s["w_in"]


def test_forward_of_the_reference_efforts(robot):
    """The reference's efforts (RNEA per leg, its constraint reaction) give back its accelerations:
    a, ω̇_in = z × z̈ (the inputs' form) and the full ω̇ with the dependent part; ψ as its closure."""
    model, ref, states = robot
    data = model.create_data()
    for s in states:
        tau = ref.inverse_dynamics_closed(s)["actuator_efforts"]
        f = model.forward_dynamics(*_inputs(s), tau, data=data)
        dr = f.dependent_rotation
        assert _rel(f.linear_acceleration, s["a"]) < 1e-8
        assert _rel(f.angular_acceleration, s["dw_in"]) < 1e-8
        assert _rel(dr.angular_acceleration, s["dw"]) < 1e-8
        assert abs(float(dr.torsion) - s["torsion"]) < 1e-12 and _rel(dr.angular_velocity, s["w"]) < 1e-12
        assert abs(s["dw"] @ s["rotation"][:, 2]) > 1e-3 * np.linalg.norm(s["dw"])     # a real dependent part


def test_forward_of_inverse_round_trip_and_the_external_wrench(robot):
    model, ref, states = robot
    st = random_states(model.definition, model.values, n=4, rng=7)
    r = model.inverse_dynamics(*st.arrays(), data=model.create_data())
    f = model.forward_dynamics(*st.arrays()[:4], r.actuator_efforts, data=model.create_data())
    assert f.platform_acceleration.shape == (4, 5) and f.dependent_rotation.torsion.shape == (4,)
    assert _rel(f.linear_acceleration, st.linear_acceleration) < 1e-9
    assert _rel(f.angular_acceleration, st.angular_acceleration) < 1e-9
    assert _rel(f.dependent_rotation.full_wrench, r.dependent_rotation.full_wrench) < 1e-9
    x = [a[2] for a in st.arrays()]
    one = model.forward_dynamics(*x[:4], r.actuator_efforts[2])
    assert np.allclose(one.angular_acceleration, f.angular_acceleration[2], rtol=1e-9, atol=1e-12)
    # no efforts, the full platform wrench τ_s6 from outside: the same motion
    pushed = model.forward_dynamics(*x[:4], np.zeros(5), external_wrench=r.dependent_rotation.full_wrench[2])
    assert _rel(np.concatenate([pushed.linear_acceleration, pushed.angular_acceleration]), np.concatenate(x[4:])) < 1e-9


def test_kinetic_energy_is_the_reference_energy(robot):
    model, ref, states = robot
    for s in states:
        prep = prepare(model, *_inputs(s), model.create_data())
        legs = ref.inverse_dynamics_closed(s)["leg_joint_velocities"]
        t_ref, _ = ref.energy(s["q"], legs, s["position"], s["rotation"], s["v"], s["w"])
        assert abs(kinetic_energy(prep, s["v"], s["w"], model.platform_dof) - t_ref) <= 1e-10 * t_ref


def _free_motion(model, duration, dt, seed=3):
    rng = np.random.default_rng(seed)
    z = quaternion_to_matrix(model.home_quaternion)[:, 2]
    w = rng.uniform(-0.3, 0.3, 3)
    start = (model.home_position, model.home_quaternion, rng.uniform(-0.05, 0.05, 3), w - (w @ z) * z)
    res = pkm_dynamics.simulate(model, start, lambda t, s: np.zeros(5), duration, dt)
    assert res.completed, res.message
    return res


def _on_the_reference_closure(ref, res, k):
    """The reference's loop closure at the simulated pose k (position, tool axis of R) gives R back
    (ψ = 0) and its energies there: (T, U) of every body."""
    p, rot = res.position[k], quaternion_to_matrix(res.quaternion[k])
    psi, _, q = ref.closed_pose(p, rot)
    assert abs(psi) < 1e-9, psi
    s = {"position": p, "rotation": rot, "q": q, "v": res.linear_velocity[k], "w": res.angular_velocity[k],
         "a": np.zeros(3), "dw": np.zeros(3)}
    legs = ref.inverse_dynamics_closed(s)["leg_joint_velocities"]
    return ref.energy(q, legs, p, rot, s["v"], s["w"])


def test_free_motion_conserves_kinetic_energy(robot):
    """No gravity, no efforts: T constant; the last state's T is the reference's there."""
    model, ref, _ = robot
    free = model.with_values(gravity=[0.0, 0.0, 0.0])
    res = _free_motion(free, 0.2, 0.005)
    energy = res.kinetic_energy
    drift = np.max(np.abs(energy - energy[0])) / energy[0]
    tilt = np.arccos(quaternion_to_matrix(res.quaternion[-1])[2, 2])
    print(f"\n5-RRRPR free motion 0.2 s, dt 5 ms: max |T - T0| / T0 = {drift:.2e}; tool axis tilted {tilt:.3f} rad")
    assert drift <= 1e-8
    assert np.max(np.abs(res.position - free.home_position)) > 3e-3 and tilt > 0.02      # it really moved
    t_ref, _ = _on_the_reference_closure(ToolAxisReference(free.definition, free.values), res, len(res.t) - 1)
    assert abs(energy[-1] - t_ref) <= 1e-9 * t_ref


def test_motion_under_gravity_conserves_total_energy(robot):
    model, ref, _ = robot
    res = _free_motion(model, 0.15, 0.005, seed=5)
    n = model.definition.n_chain_joints
    pad = np.zeros((res.leg_joint_positions.shape[1], n - res.leg_joint_positions.shape[2]))  # massless after them
    u = np.array([ref.energy(np.hstack([q, pad]), np.zeros((len(q), n)), p, quaternion_to_matrix(r), np.zeros(3),
                             np.zeros(3))[1] for q, p, r in zip(res.leg_joint_positions, res.position, res.quaternion)])
    total, scale = res.kinetic_energy + u, np.max(res.kinetic_energy)
    drift = np.max(np.abs(total - total[0])) / scale
    print(f"\n5-RRRPR under gravity 0.15 s, dt 5 ms: max |E - E0| / max T = {drift:.2e} (U range / max T "
          f"{(np.max(u) - np.min(u)) / scale:.3g})")
    assert np.max(u) - np.min(u) > 0.5 * scale              # gravity did real work
    assert np.max(np.abs(total - total[0])) <= 1e-7 * scale
    _, u_ref = _on_the_reference_closure(ref, res, len(res.t) // 2)
    assert abs(u_ref - u[len(res.t) // 2]) <= 1e-12 * max(1.0, abs(u_ref))


def test_controllers_follow_the_tool_path(robot):
    """From the middle of the 1 s built-in trajectory (the tool axis moving): feedforward alone
    follows it; computed torque from 4 mm off decays as the exact model's critically damped
    e(t) = e0 (1 + ω t) exp(−ω t)."""
    from pkm_dynamics.runtime.simulate import Reference, computed_torque, feedforward, tracking_error

    model, _, _ = robot
    duration, dt, t0 = 0.045, 0.003, 0.5
    whole = Reference(model, 1.0)

    def ref(t):
        return whole(t + t0)

    p, q, v, w, _, dw = ref(0.0)
    assert np.linalg.norm(w) > 0.05 and np.linalg.norm(dw) > 0.5         # the tool axis turns
    res = pkm_dynamics.simulate(model, (p, q, v, w), feedforward(model, ref), duration, dt)
    err_p, err_r = tracking_error(res, ref, model)
    assert res.completed and err_p.max() <= 1e-8 and err_r.max() <= 1e-8, (err_p.max(), err_r.max())
    res = pkm_dynamics.simulate(model, (p + np.array([0.0, 0.004, 0.0]), q, v, w),
                                computed_torque(model, ref, natural_frequency=20.0), duration, dt)
    err_p, _ = tracking_error(res, ref, model)
    assert res.completed and err_p[-1] == pytest.approx(0.004 * (1 + 0.9) * np.exp(-0.9), rel=1e-3)


def test_an_initial_rate_along_the_tool_axis_must_be_the_dependent_one(robot):
    model, _, _ = robot
    z = quaternion_to_matrix(model.home_quaternion)[:, 2]
    w_in = np.array([0.2, -0.1, 0.0]) - (np.array([0.2, -0.1, 0.0]) @ z) * z
    zero = lambda t, s: np.zeros(5)  # noqa: E731
    good = pkm_dynamics.simulate(model, (model.home_position, model.home_quaternion, np.zeros(3), w_in), zero, 0.01,
                                 0.005)
    assert good.completed, good.message
    full = good.angular_velocity[0]           # ω with its dependent part: accepted as well
    again = pkm_dynamics.simulate(model, (model.home_position, model.home_quaternion, np.zeros(3), full), zero, 0.01,
                                  0.005)
    assert again.completed and np.allclose(again.position, good.position, rtol=0, atol=1e-15)
    bad = pkm_dynamics.simulate(model, (model.home_position, model.home_quaternion, np.zeros(3), w_in + 0.05 * z), zero,
                                0.01, 0.005)
    assert bad.reason == "invalid_state" and "along the tool axis" in bad.message and len(bad.t) == 0


def test_the_orientation_error_of_a_tool_axis_ignores_the_rotation_about_it():
    """tracking_error and sim-plot (cli/simulate.tracking_series) compare 3T2R tool axes: a rotation
    about z is no error there, a tilt of z by θ is θ."""
    from pkm_dynamics.runtime.simulate import orientation_error_angle

    r_in = quaternion_to_matrix(np.array([0.1, -0.2, 0.05, 0.97]) / np.linalg.norm([0.1, -0.2, 0.05, 0.97]))
    about_z = r_in @ np.array([[np.cos(0.3), -np.sin(0.3), 0], [np.sin(0.3), np.cos(0.3), 0], [0, 0, 1]])
    tilted = r_in @ np.array([[1, 0, 0], [0, np.cos(0.1), -np.sin(0.1)], [0, np.sin(0.1), np.cos(0.1)]])
    q_in, q_z, q_t = (matrix_to_quaternion(r) for r in (r_in, about_z, tilted))
    assert orientation_error_angle(q_in, q_z, tool_axis=True) < 1e-15
    assert orientation_error_angle(q_in, q_z) == pytest.approx(0.3, rel=1e-12)
    assert orientation_error_angle(q_in, q_t, tool_axis=True) == pytest.approx(0.1, rel=1e-12)
