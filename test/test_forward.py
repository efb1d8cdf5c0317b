"""Forward dynamics: forward(inverse(x)) = x, energy balance, guards.

Independent checks: the actuator efforts of the Pinocchio reference (RNEA per leg, Newton–Euler
platform) must give back the accelerations they were computed for, the kinetic energy
½ ṡᵀ M ṡ of the code under test must equal the reference's sum over all bodies, and along a
simulated free motion the kinetic energy (no gravity) and T + U (gravity; U of every body from the
reference) must stay constant.
"""

import numpy as np
import pytest

from test_forward_robots import ROBOTS, robot_models  # noqa: F401 (a fixture)

def _reference(model):
    from pkm_reference.pinocchio_reference import ReferenceModel

    return ReferenceModel(model.definition, model.values)


def _states(model, n=20, seed=0):
    from pkm_dynamics.kinematics.trajectory import random_states

    return random_states(model.definition, model.values, n=n, rng=seed)


def _rel(got, want):
    return float(np.linalg.norm(got - want) / max(np.linalg.norm(want), 1e-300))


@pytest.mark.parametrize("robot", ROBOTS)
def test_forward_of_inverse_is_identity(robot_models, robot):
    model = robot_models(robot)
    st = _states(model)
    tau = model.inverse_dynamics(*st.arrays(), data=model.create_data()).actuator_efforts
    fwd = model.forward_dynamics(st.position, st.quaternion, st.linear_velocity, st.angular_velocity, tau,
                                 data=model.create_data())
    assert fwd.linear_acceleration.shape == (20, 3) and fwd.angular_acceleration.shape == (20, 3)
    for k in range(20):
        want = np.concatenate([st.linear_acceleration[k], st.angular_acceleration[k]])
        got = np.concatenate([fwd.linear_acceleration[k], fwd.angular_acceleration[k]])
        assert _rel(got, want) <= 1e-9, (k, got, want)
    # single states agree with the batch
    one = model.forward_dynamics(st.position[3], st.quaternion[3], st.linear_velocity[3], st.angular_velocity[3],
                                 tau[3])
    assert np.allclose(one.linear_acceleration, fwd.linear_acceleration[3], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("robot", ROBOTS)
def test_forward_of_reference_efforts(robot_models, robot):
    """The Pinocchio reference's efforts for x give back x's accelerations."""
    model = robot_models(robot)
    ref = _reference(model)
    st = _states(model, n=8, seed=1)
    data = model.create_data()
    for k in range(8):
        x = [a[k] for a in st.arrays()]
        tau = ref.inverse_dynamics(*x)["actuator_efforts"]
        fwd = model.forward_dynamics(*x[:4], tau, data=data)
        got = np.concatenate([fwd.linear_acceleration, fwd.angular_acceleration])
        assert _rel(got, np.concatenate(x[4:])) <= 1e-8


@pytest.mark.parametrize("robot", ROBOTS)
def test_external_wrench_enters_on_the_free_rows(robot_models, robot):
    """τ_a = 0 and w_ext = the wrench the motion needs gives the motion; non-free rows are ignored."""
    from pkm_dynamics.runtime.forward import free_rows

    model = robot_models(robot)
    st = _states(model, n=5, seed=2)
    rows = free_rows(model.platform_dof)
    rng = np.random.default_rng(5)
    for k in range(5):
        x = [a[k] for a in st.arrays()]
        wrench = rng.normal(size=6) * 100           # junk on the rows the platform cannot move along
        wrench[rows] = model.inverse_dynamics(*x).platform_wrench
        fwd = model.forward_dynamics(*x[:4], np.zeros(model.dof), external_wrench=wrench)
        assert _rel(np.concatenate([fwd.linear_acceleration, fwd.angular_acceleration]),
                    np.concatenate(x[4:])) <= 1e-9


@pytest.mark.parametrize("robot", ROBOTS)
def test_kinetic_energy_matches_reference(robot_models, robot):
    """T = ½ ṡᵀ M ṡ with M of the code under test = Σ bodies' kinetic energy (Pinocchio)."""
    from pkm_dynamics.runtime.forward import kinetic_energy, prepare
    from pkm_dynamics.core.rotations import quaternion_to_matrix

    model = robot_models(robot)
    ref = _reference(model)
    st = _states(model, n=6, seed=3)
    data = model.create_data()
    for k in range(6):
        p, q, v, w = (a[k] for a in st.arrays()[:4])
        prep = prepare(model, p, q, v, w, data)
        t_ours = kinetic_energy(prep, v, w, model.platform_dof)
        t_ref, _ = ref.energy(prep.leg_joint_positions, prep.leg_joint_velocities, p, quaternion_to_matrix(q), v, w)
        assert abs(t_ours - t_ref) <= 1e-10 * t_ref, (t_ours, t_ref)


def _free_motion(model, duration, dt, v_scale, w_scale, seed=3):
    import pkm_dynamics
    from pkm_dynamics.kinematics.trajectory import free_masks

    lin, ang = free_masks(model.platform_dof)
    rng = np.random.default_rng(seed)
    v, w = lin * rng.uniform(-v_scale, v_scale, 3), ang * rng.uniform(-w_scale, w_scale, 3)
    res = pkm_dynamics.runtime.simulate(model, (model.home_position, model.home_quaternion, v, w),
                                lambda t, s: np.zeros(model.dof), duration, dt)
    assert res.completed, res.message
    return res


def _energy_check_against_reference(model, res, k):
    """The simulator's T at sample k equals the reference's (Pinocchio) T there."""
    from pkm_dynamics.runtime.forward import prepare
    from pkm_dynamics.core.rotations import quaternion_to_matrix

    prep = prepare(model, res.position[k], res.quaternion[k], res.linear_velocity[k], res.angular_velocity[k],
                   model.create_data())
    t_ref, u_ref = _reference(model).energy(prep.leg_joint_positions, prep.leg_joint_velocities, res.position[k],
                                            quaternion_to_matrix(res.quaternion[k]), res.linear_velocity[k],
                                            res.angular_velocity[k])
    assert abs(res.kinetic_energy[k] - t_ref) <= 1e-10 * t_ref
    return t_ref, u_ref


@pytest.mark.parametrize("robot", ROBOTS)
def test_free_motion_conserves_kinetic_energy_short(robot_models, robot):
    """1 s at dt = 5 ms with larger velocities (the fast version of the 10 s check)."""
    model = robot_models(robot).with_values(gravity=[0.0, 0.0, 0.0])
    res = _free_motion(model, 1.0, 0.005, 0.04, 0.25)
    drift = np.max(np.abs(res.kinetic_energy - res.kinetic_energy[0])) / res.kinetic_energy[0]
    print(f"\nENERGY {model.name}: free motion 1 s, dt 5 ms: max |T - T0| / T0 = {drift:.3g}")
    assert drift <= 1e-6, drift
    assert np.max(np.abs(res.position - model.home_position)) > 0.01      # it really moved
    _energy_check_against_reference(model, res, len(res.t) - 1)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS)
def test_free_motion_conserves_kinetic_energy_10s(robot_models, robot):
    model = robot_models(robot).with_values(gravity=[0.0, 0.0, 0.0])
    res = _free_motion(model, 10.0, 0.005, 0.004, 0.02)   # slow enough to stay inside the joint limits for 10 s
    drift = np.max(np.abs(res.kinetic_energy - res.kinetic_energy[0])) / res.kinetic_energy[0]
    print(f"\nENERGY {model.name}: free motion 10 s, dt 5 ms: max |T - T0| / T0 = {drift:.3g}")
    assert drift <= 1e-6, drift
    assert res.t[-1] == pytest.approx(10.0)
    _energy_check_against_reference(model, res, len(res.t) - 1)


@pytest.mark.parametrize("robot", ROBOTS)
def test_motion_under_gravity_conserves_total_energy(robot_models, robot):
    """T + U constant, U = −Σ m g·r_S of every body (reference); gravity with in-plane parts."""
    from pkm_dynamics.core.rotations import quaternion_to_matrix

    base = robot_models(robot)
    model = base.with_values(gravity=list(1.0 * np.array([0.6, -0.48, -0.64])))
    res = _free_motion(model, 0.4, 0.005, 0.01, 0.05)
    ref = _reference(model)
    u = np.array([ref.energy(q, np.zeros_like(q), p, quaternion_to_matrix(r), np.zeros(3), np.zeros(3))[1]
                  for q, p, r in zip(res.leg_joint_positions, res.position, res.quaternion)])
    total = res.kinetic_energy + u
    scale = np.max(res.kinetic_energy)
    print(f"\nENERGY {model.name}: gravity 0.4 s, dt 5 ms: max |E - E0| / max T = "
          f"{np.max(np.abs(total - total[0])) / scale:.3g} (U range / max T {(np.max(u) - np.min(u)) / scale:.3g})")
    assert np.max(u) - np.min(u) > 0.5 * scale                  # gravity did real work
    assert np.max(np.abs(total - total[0])) <= 1e-7 * scale
    _energy_check_against_reference(model, res, len(res.t) // 2)


def test_bad_input_and_refused_states(robot_models):
    from pkm_dynamics.core.errors import IKError, PkmDynamicsError, StateError

    model = robot_models("3RRR")
    p, q = model.home_position, model.home_quaternion
    z = np.zeros(3)
    for kwargs, exc in (({"actuator_efforts": [1.0, np.nan, 0.0]}, StateError),
                        ({"actuator_efforts": [1.0, 2.0]}, StateError),
                        ({"actuator_efforts": [0.0] * 3, "external_wrench": [0.0] * 5}, StateError),
                        ({"actuator_efforts": [0.0] * 3, "external_wrench": [np.inf] + [0.0] * 5}, StateError)):
        with pytest.raises(exc) as err:
            model.forward_dynamics(p, q, z, z, **kwargs)
        assert len(str(err.value)) <= 500 and "\n" not in str(err.value)
    with pytest.raises(StateError):                     # non-free velocity component
        model.forward_dynamics(p, q, [0, 0, 0.1], z, [0.0] * 3)
    with pytest.raises(IKError):                        # far outside the workspace
        model.forward_dynamics([2.0, 0, 0], q, z, z, [0.0] * 3)
    with pytest.raises(PkmDynamicsError) as err:        # a batch names the state
        model.forward_dynamics(np.array([p, [2.0, 0, 0]]), np.array([q, q]), np.zeros((2, 3)), np.zeros((2, 3)),
                               np.zeros((2, 3)), data=model.create_data())
    assert "state 1" in str(err.value)


def test_singular_state_is_refused():
    """A threshold every state exceeds: SingularityError, as the inverse dynamics gives."""
    from pkm_dynamics import load_model
    from pkm_dynamics.definition.load import resolve_robot
    from pkm_dynamics.core.errors import SingularityError

    strict = load_model(resolve_robot("3RRR"), max_condition=1.0)
    with pytest.raises(SingularityError):
        strict.forward_dynamics(strict.home_position, strict.home_quaternion, np.zeros(3), np.zeros(3),
                                np.zeros(3))
