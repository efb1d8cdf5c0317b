"""Built-in smooth trajectory and random states: exact derivatives, reduced DOF, amplitudes."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.core.rotations import euler_to_matrix, matrix_to_quaternion, quaternion_to_matrix
from pkm_dynamics.kinematics.trajectory import (ROTATION_AMPLITUDE, TRANSLATION_AMPLITUDE, States,
                                                Trajectory, random_states, smooth_trajectory,
                                                trajectory_at)

DOF_SETS = {
    "2T1R": ("x", "y", "rz"),
    "3T0R": ("x", "y", "z"),
    "3T1R": ("x", "y", "z", "rz"),
    "3T3R": ("x", "y", "z", "rx", "ry", "rz"),
}
# Home poses that are not the identity (a rotation about z for the Schoenflies/planar robots, as
# the reduced-DOF rules allow; a general rotation for the 6-DOF robot).
HOMES = {
    "2T1R": ([0.01, -0.02, 0.0], euler_to_matrix([0, 0, 0.3])),
    "3T0R": ([0.0, 0.0, -0.55], np.eye(3)),
    "3T1R": ([0.02, 0.0, 0.3], euler_to_matrix([0, 0, -0.7])),
    "3T3R": ([0.01, 0.02, 0.6], euler_to_matrix([0.2, -0.3, 2.5], "zyz")),
}


def robot(kind):
    """A minimal stand-in: the trajectory only uses platform_dof and the home pose."""
    p, r = HOMES[kind]
    return SimpleNamespace(platform_dof=DOF_SETS[kind]), SimpleNamespace(home_position=np.array(p),
                                                                          home_rotation=np.asarray(r))


def omega_from_rotations(r_plus, r_minus, r, h):
    """ω from ω^ = Ṙ Rᵀ (central differences)."""
    w_hat = (r_plus - r_minus) / (2 * h) @ np.swapaxes(r, -1, -2)
    assert np.allclose(w_hat, -np.swapaxes(w_hat, -1, -2), atol=1e-7)
    return np.stack([w_hat[..., 2, 1], w_hat[..., 0, 2], w_hat[..., 1, 0]], axis=-1)


# times inside (0, T), including the ramp joins at 0.5 s and 1.5 s, and a coarse sweep
TIMES = np.concatenate([[0.013, 0.25, 0.4999, 0.5, 0.5001, 1.0, 1.4999, 1.5001, 1.9], np.linspace(0.05, 1.95, 39)])


@pytest.mark.parametrize("kind", list(DOF_SETS))
def test_derivatives_are_exact(kind):
    d, v = robot(kind)
    h = 1e-5
    tr, tp, tm = (trajectory_at(d, v, TIMES + dt) for dt in (0.0, h, -h))
    scale_v = np.abs(tr.linear_velocity).max()
    fd_v = (tp.position - tm.position) / (2 * h)
    assert np.abs(fd_v - tr.linear_velocity).max() < 1e-7 * max(scale_v, 1e-3)
    fd_a = (tp.linear_velocity - tm.linear_velocity) / (2 * h)
    assert np.abs(fd_a - tr.linear_acceleration).max() < 1e-6 * max(np.abs(tr.linear_acceleration).max(), 1e-3)
    # the true angular velocity of the rotation the quaternions describe
    fd_w = omega_from_rotations(tp.rotation, tm.rotation, tr.rotation, h)
    assert np.abs(fd_w - tr.angular_velocity).max() < 1e-7
    fd_dw = (tp.angular_velocity - tm.angular_velocity) / (2 * h)
    assert np.abs(fd_dw - tr.angular_acceleration).max() < 1e-6
    if "rz" in DOF_SETS[kind]:
        assert np.abs(tr.angular_velocity).max() > 0.1 and np.abs(tr.angular_acceleration).max() > 0.5


@pytest.mark.parametrize("kind", list(DOF_SETS))
def test_sampled_trajectory_is_consistent_on_its_grid(kind):
    d, v = robot(kind)
    tr = smooth_trajectory(d, v, duration=2.0, rate=2000.0)
    dt = 1 / 2000.0
    grad = np.gradient(tr.position, dt, axis=0)
    assert np.abs(grad - tr.linear_velocity)[1:-1].max() < 1e-5
    grad_w = np.gradient(tr.angular_velocity, dt, axis=0)
    assert np.abs(grad_w - tr.angular_acceleration)[1:-1].max() < 5e-4


@pytest.mark.parametrize("kind", list(DOF_SETS))
def test_reduced_dof_coordinates_stay_fixed(kind):
    d, v = robot(kind)
    dof = DOF_SETS[kind]
    tr = smooth_trajectory(d, v)
    for i, axis in enumerate("xyz"):
        moving = np.ptp(tr.position[:, i]) > 0.3 * TRANSLATION_AMPLITUDE
        if axis in dof:
            assert moving, axis
        else:
            assert np.all(tr.position[:, i] == v.home_position[i])
            assert np.all(tr.linear_velocity[:, i] == 0) and np.all(tr.linear_acceleration[:, i] == 0)
    for i, axis in enumerate(("rx", "ry", "rz")):
        if axis in dof:
            assert np.ptp(tr.angular_velocity[:, i]) > 0.05, axis
        else:
            assert np.all(tr.angular_velocity[:, i] == 0) and np.all(tr.angular_acceleration[:, i] == 0)
    rot = tr.rotation
    if not any(c.startswith("r") for c in dof):
        assert np.abs(rot - v.home_rotation).max() < 1e-12
    elif dof[-1] == "rz" and "rx" not in dof:        # rotation about z only: R e_z = e_z
        assert np.abs(rot[:, 2, :] - [0, 0, 1]).max() < 1e-12
        assert np.abs(rot[:, :, 2] - [0, 0, 1]).max() < 1e-12


@pytest.mark.parametrize("kind", list(DOF_SETS))
def test_starts_and_ends_at_rest_at_home_and_stays_small(kind):
    d, v = robot(kind)
    tr = smooth_trajectory(d, v, duration=2.0, rate=500.0)
    assert isinstance(tr, Trajectory) and len(tr) == 1001 and tr.t.shape == (1001,)
    assert tr.t[0] == 0 and tr.t[-1] == pytest.approx(2.0) and np.allclose(np.diff(tr.t), 1 / 500)
    for a in tr.arrays():
        assert a.shape[0] == 1001 and np.all(np.isfinite(a))
    assert tr.quaternion.shape == (1001, 4) and tr.position.shape == (1001, 3)
    for k in (0, -1):
        assert np.allclose(tr.position[k], v.home_position, atol=1e-15)
        assert np.allclose(tr.rotation[k], v.home_rotation, atol=1e-12)
        for a in tr.arrays()[2:]:
            assert np.abs(a[k]).max() < 1e-12
    assert np.abs(tr.position - v.home_position).max() <= TRANSLATION_AMPLITUDE + 1e-15
    rel = tr.rotation @ v.home_rotation.T
    angle = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
    assert angle.max() <= np.sqrt(3) * ROTATION_AMPLITUDE
    assert np.allclose(np.linalg.norm(tr.quaternion, axis=1), 1, atol=1e-14)
    assert np.all(np.einsum("ij,ij->i", tr.quaternion[1:], tr.quaternion[:-1]) > 0)   # no sign flips


def test_amplitude_scale_and_arguments():
    d, v = robot("3T3R")
    base = smooth_trajectory(d, v)
    double = smooth_trajectory(d, v, amplitude_scale=2.0)
    assert np.allclose(double.position - v.home_position, 2 * (base.position - v.home_position), atol=1e-15)
    assert np.allclose(double.linear_acceleration, 2 * base.linear_acceleration)
    still = smooth_trajectory(d, v, amplitude_scale=0.0)
    assert np.all(still.position == v.home_position) and np.all(still.angular_velocity == 0)
    assert len(smooth_trajectory(d, v, duration=1.0, rate=100.0)) == 101
    assert len(smooth_trajectory(d, v, duration=0.1, rate=1000.0)) == 101
    for kwargs in ({"duration": 0}, {"rate": -1}, {"duration": float("nan")}, {"amplitude_scale": -1}):
        with pytest.raises(ValueError):
            smooth_trajectory(d, v, **kwargs)
    with pytest.raises(ValueError):
        smooth_trajectory(SimpleNamespace(platform_dof=("x", "q")), v)


def test_short_trajectories_have_exact_derivatives_too():
    d, v = robot("3T1R")
    t = np.linspace(0.01, 0.29, 15)
    h = 1e-6
    tr, tp, tm = (trajectory_at(d, v, t + dt, duration=0.3) for dt in (0.0, h, -h))
    assert np.allclose((tp.position - tm.position) / (2 * h), tr.linear_velocity, atol=1e-7)
    assert np.allclose(omega_from_rotations(tp.rotation, tm.rotation, tr.rotation, h), tr.angular_velocity,
                       atol=1e-6)


def shipped_robots():
    return sorted(Path(__file__).resolve().parent.parent.joinpath("config", "robots").glob("*.yaml"))


@pytest.mark.parametrize("path", shipped_robots(), ids=lambda p: p.stem)
def test_shipped_robots_use_their_home(path):
    d = load_definition(path)
    v = d.values()
    tr = smooth_trajectory(d, v, duration=1.0, rate=200.0)
    assert np.allclose(tr.position[0], v.home_position)
    assert np.allclose(tr.quaternion[0], matrix_to_quaternion(v.home_rotation))
    assert smooth_trajectory(d, None, duration=1.0, rate=200.0).position == pytest.approx(tr.position)


@pytest.mark.parametrize("kind", list(DOF_SETS))
def test_random_states_respect_the_reduced_dof(kind):
    d, v = robot(kind)
    dof = DOF_SETS[kind]
    s = random_states(d, v, 500, np.random.default_rng(3), pos_scale=0.02, rot_scale=0.08)
    assert isinstance(s, States) and len(s) == 500
    assert s.position.shape == (500, 3) and s.quaternion.shape == (500, 4)
    assert all(a.shape == (500, 3) for a in s.arrays()[2:])
    assert np.allclose(np.linalg.norm(s.quaternion, axis=1), 1, atol=1e-14)
    dp = s.position - v.home_position
    for i, axis in enumerate("xyz"):
        if axis in dof:
            assert 0.015 < np.abs(dp[:, i]).max() <= 0.02
            assert np.abs(s.linear_velocity[:, i]).max() > 0.1 and np.abs(s.linear_acceleration[:, i]).max() > 1
        else:
            assert np.all(dp[:, i] == 0) and np.all(s.linear_velocity[:, i] == 0)
            assert np.all(s.linear_acceleration[:, i] == 0)
    for i, axis in enumerate(("rx", "ry", "rz")):
        free = axis in dof
        assert (np.abs(s.angular_velocity[:, i]).max() > 0.5) == free
        assert (np.abs(s.angular_acceleration[:, i]).max() > 5) == free
    rel = s.rotation @ v.home_rotation.T
    angle = np.arccos(np.clip((np.trace(rel, axis1=1, axis2=2) - 1) / 2, -1, 1))
    assert angle.max() <= np.sqrt(3) * 0.08 + 1e-12
    if "rx" not in dof:
        assert np.abs(s.rotation[:, 2, :] - [0, 0, 1]).max() < 1e-12
    if "rz" not in dof:
        assert np.abs(s.rotation - v.home_rotation).max() < 1e-12
    else:
        assert angle.max() > 0.05


def test_random_states_are_reproducible_and_scalable():
    d, v = robot("3T3R")
    a = random_states(d, v, 20, 42)
    b = random_states(d, v, 20, np.random.default_rng(42))
    assert all(np.array_equal(x, y) for x, y in zip(a.arrays(), b.arrays()))
    c = random_states(d, v, 20, 42, vel_scale=0.0, acc_scale=(0.0, 1.0))
    assert np.all(c.linear_velocity == 0) and np.all(c.angular_velocity == 0)
    assert np.all(c.linear_acceleration == 0) and np.abs(c.angular_acceleration).max() <= 1.0
    assert np.allclose(quaternion_to_matrix(a.quaternion[0]), a.rotation[0])
    for kwargs in ({"n": 0}, {"n": 2.5}, {"pos_scale": -1}, {"vel_scale": (1, 2, 3)}, {"acc_scale": float("inf")}):
        with pytest.raises(ValueError):
            random_states(d, v, **{"n": 5, **kwargs})
