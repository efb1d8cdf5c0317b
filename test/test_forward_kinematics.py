"""Forward kinematics: FK(IK(x)) = x on random reachable states, the platform's twist and
acceleration from the actuators' (checked by differentiating the IK numerically along a smooth
motion, not with the code under test), the assembly mode of home, and bad input."""

from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.core.errors import ForwardKinematicsError, StateError
from pkm_dynamics.kinematics.trajectory import random_states, smooth_trajectory
from pkm_dynamics.runtime.forward_kinematics import (forward_kinematics, home_mode_sign, platform_motion,
                                                     platform_trajectory)

REPO = Path(__file__).resolve().parents[1]
ROBOTS = ["3RRR", "3RPR", "delta", "4PRRR", "6UPS", str(REPO / "test/robots/3PUU.yaml"),
          str(REPO / "test/robots/6RUS.yaml"), str(REPO / "test/robots/3PRR.yaml")]


def rotation_distance(q1, q2):
    """About the rotation angle between two unit quaternions (q and −q are one rotation)."""
    q1, q2 = np.asarray(q1), np.asarray(q2)
    return 2 * min(np.linalg.norm(q1 - q2), np.linalg.norm(q1 + q2))


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: Path(r).stem)
def test_fk_of_ik_is_the_pose(robot):
    model = load_model(robot)
    s = random_states(model.definition, model.values, n=20, rng=np.random.default_rng(3))
    r = model.inverse_dynamics(*s.arrays())
    for k in range(20):
        pos, quat, iterations = forward_kinematics(model, r.actuator_positions[k])
        assert np.max(np.abs(pos - s.position[k])) < 1e-9
        assert rotation_distance(quat, s.quaternion[k]) < 1e-9
        assert iterations >= 1


@pytest.mark.parametrize("robot", ["3RRR", "6UPS", str(REPO / "test/robots/3PUU.yaml")],
                         ids=lambda r: Path(r).stem)
def test_twist_and_acceleration_from_the_actuators(robot):
    """ṡ and s̈ recovered from q̇_a and q̈_a; q̇_a, q̈_a themselves from central differences of the
    IK's q_a along a smooth motion (an independent derivative, not J_s^qa)."""
    model = load_model(robot)
    dt = 1e-4
    tr = smooth_trajectory(model.definition, model.values, duration=1.0, rate=1 / dt)
    zero = np.zeros_like(tr.position)
    q = model.inverse_dynamics(tr.position, tr.quaternion, zero, zero, zero, zero).actuator_positions
    for k in (2000, 5000, 7000):
        qd = (q[k + 1] - q[k - 1]) / (2 * dt)
        qdd = (q[k + 1] - 2 * q[k] + q[k - 1]) / dt ** 2
        m = platform_motion(model, q[k], qd, qdd)
        scale_v = max(1e-3, np.max(np.abs(tr.linear_velocity[k])), np.max(np.abs(tr.angular_velocity[k])))
        scale_a = max(1e-2, np.max(np.abs(tr.linear_acceleration[k])), np.max(np.abs(tr.angular_acceleration[k])))
        assert np.max(np.abs(m.linear_velocity - tr.linear_velocity[k])) < 1e-6 * scale_v
        assert np.max(np.abs(m.angular_velocity - tr.angular_velocity[k])) < 1e-6 * scale_v
        assert np.max(np.abs(m.linear_acceleration - tr.linear_acceleration[k])) < 1e-3 * scale_a
        assert np.max(np.abs(m.angular_acceleration - tr.angular_acceleration[k])) < 1e-3 * scale_a


def test_platform_trajectory_warm_starts_along_a_log():
    model = load_model("6UPS")
    tr = smooth_trajectory(model.definition, model.values, duration=0.5, rate=200)
    r = model.inverse_dynamics(*tr.arrays())
    out = platform_trajectory(model, r.actuator_positions, r.actuator_velocities, r.actuator_accelerations)
    assert np.max(np.abs(out[0] - tr.position)) < 1e-9
    assert np.max(np.abs(out[2] - tr.linear_velocity)) < 1e-9
    assert np.max(np.abs(out[5] - tr.angular_acceleration)) < 1e-7


def test_another_assembly_mode_of_the_platform_is_refused():
    """The 3RRR's actuator positions of home, with Newton started from home's mirror image (the
    platform rotated by π about z): if Newton lands on a pose whose det J_s^qa has the other
    sign, it is an error; a pose of home's sign must be home itself."""
    model = load_model("3RRR")
    home = model.inverse_dynamics(model.values.home_position, [0, 0, 0, 1])
    sign = home_mode_sign(model)
    assert sign == np.sign(np.linalg.det(home.inverse_jacobian))
    with pytest.raises(ForwardKinematicsError, match="another assembly mode"):
        forward_kinematics(model, home.actuator_positions, mode_sign=-sign)


def test_unreachable_actuator_positions_and_bad_input():
    model = load_model("6UPS")
    home = model.inverse_dynamics(model.values.home_position, [0, 0, 0, 1])
    with pytest.raises(ForwardKinematicsError):
        forward_kinematics(model, home.actuator_positions + 5.0)      # 5 m longer legs: no pose
    with pytest.raises(StateError):
        forward_kinematics(model, [0.6] * 5)
    with pytest.raises(StateError):
        forward_kinematics(model, [np.nan] * 6)


def test_the_model_method_is_the_free_function():
    model = load_model("3RPR")
    home = model.inverse_dynamics(model.values.home_position, model.home_quaternion)
    pos, quat, _ = model.forward_kinematics(home.actuator_positions)
    assert np.max(np.abs(pos - model.values.home_position)) < 1e-9
    m = model.platform_motion(home.actuator_positions, np.zeros(3), np.zeros(3))
    assert np.allclose(m.linear_velocity, 0) and np.allclose(m.angular_acceleration, 0)
