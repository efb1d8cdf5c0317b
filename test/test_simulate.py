"""Simulator: feedforward tracking with exact initial conditions, PD with a model error, clean stops, CLI."""

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from test_forward_robots import ROBOTS, robot_models  # noqa: F401 (a fixture)

def _feedforward_run(model, duration, dt):
    import pkm_dynamics
    from pkm_dynamics.runtime.simulate import Reference, feedforward, tracking_error

    ref = Reference(model, duration, dt=dt)
    res = pkm_dynamics.runtime.simulate(model, ref.initial_state(), feedforward(model, ref), duration, dt)
    assert res.completed, res.message
    assert res.t[-1] == pytest.approx(duration)
    return tracking_error(res, ref), res


@pytest.mark.parametrize("robot", ROBOTS)
def test_feedforward_alone_follows_the_trajectory_short(robot_models, robot):
    """The fast version: the 1 s built-in trajectory at 500 Hz."""
    (err_p, err_r), res = _feedforward_run(robot_models(robot), 1.0, 0.002)
    assert err_p.max() <= 1e-6 and err_r.max() <= 1e-6, (err_p.max(), err_r.max())
    assert np.allclose(np.linalg.norm(res.quaternion, axis=1), 1.0, atol=1e-12, rtol=0)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ROBOTS)
def test_feedforward_alone_follows_the_trajectory_2s(robot_models, robot):
    (err_p, err_r), _ = _feedforward_run(robot_models(robot), 2.0, 0.001)
    print(f"\nFEEDFORWARD {robot}: max error {err_p.max():.3g} m, {err_r.max():.3g} rad over 2 s at 1 kHz")
    assert err_p.max() <= 1e-6 and err_r.max() <= 1e-6


def _plant_with_mass_error(model, error=0.05):
    platform = model.values.platform
    return model.with_values(platform=replace(platform, mass=platform.mass * (1 + error)))


def _closed_loop(model, controller, duration=1.0, dt=0.002):
    import pkm_dynamics
    from pkm_dynamics.runtime.simulate import CONTROLLERS, Reference, tracking_error

    ref = Reference(model, duration, dt=dt)
    res = pkm_dynamics.runtime.simulate(_plant_with_mass_error(model), ref.initial_state(),
                                CONTROLLERS[controller](model, ref), duration, dt)
    assert res.completed, res.message
    return tracking_error(res, ref)


def _pd_comparison(model):
    with_ff, pd_only = _closed_loop(model, "pd"), _closed_loop(model, "pd-only")
    print(f"\nPD {model.name}: 5 % platform mass error: PD+FF {with_ff[0].max():.3g} m / {with_ff[1].max():.3g} rad,"
          f" PD only {pd_only[0].max():.3g} m / {pd_only[1].max():.3g} rad")
    assert 10 * with_ff[0].max() <= pd_only[0].max()
    if with_ff[1].any():
        assert 10 * with_ff[1].max() <= pd_only[1].max()


@pytest.mark.parametrize("robot", ["extra"])
def test_pd_with_feedforward_beats_pd_alone_under_mass_error(robot_models, robot):
    _pd_comparison(robot_models(robot))


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["3RPR", "3RRR", "4PRRR", "6UPS", "delta"])
def test_pd_with_feedforward_beats_pd_alone_under_mass_error_all(robot_models, robot):
    _pd_comparison(robot_models(robot))


def test_computed_torque_recovers_from_an_offset(robot_models):
    """Task-space computed torque from 5 mm off: the error decays (a PD on the task error)."""
    import pkm_dynamics
    from pkm_dynamics.runtime.simulate import Reference, computed_torque, tracking_error
    from pkm_dynamics.kinematics.trajectory import free_masks

    model = robot_models("extra")
    ref = Reference(model, 1.0, dt=0.002)
    start = ref.initial_state()
    lin, _ = free_masks(model.platform_dof)
    start.position = start.position + 0.005 * lin / np.linalg.norm(lin)
    res = pkm_dynamics.runtime.simulate(model, start, computed_torque(model, ref, natural_frequency=20.0), 1.0, 0.002)
    assert res.completed, res.message
    err_p, _ = tracking_error(res, ref)
    assert err_p[0] == pytest.approx(0.005, rel=1e-9)
    # exact model: e(t) = e0 (1 + ω t) exp(−ω t) (critically damped); at 1 s that is 21 e0 e^-20
    assert err_p[-1] <= 1e-6


def test_stops_cleanly_when_leaving_the_workspace(robot_models):
    import pkm_dynamics

    model = robot_models("3RRR")
    push = np.full(model.dof, 50.0)
    res = pkm_dynamics.runtime.simulate(model, (model.home_position, model.home_quaternion, np.zeros(3), np.zeros(3)),
                                lambda t, s: push, 5.0, 0.002)
    assert not res.completed
    assert res.reason in ("ik_failure", "singular", "invalid_state")
    assert 0 < res.stop_time < 5.0 and len(res.message) <= 500 and "\n" not in res.message
    assert np.all(np.isfinite(res.position)) and np.all(np.isfinite(res.actuator_efforts))
    assert len(res.t) == len(res.position) == len(res.leg_joint_positions)


def test_controller_returning_nan_stops_the_run(robot_models):
    import pkm_dynamics

    model = robot_models("3RRR")
    res = pkm_dynamics.runtime.simulate(model, (model.home_position, model.home_quaternion, np.zeros(3), np.zeros(3)),
                                lambda t, s: np.full(model.dof, np.nan if t > 0.01 else 0.0), 1.0, 0.002)
    assert res.reason == "invalid_effort" and 0.006 <= res.stop_time <= 0.012
    assert not np.any(np.isnan(res.actuator_efforts))


def test_bad_arguments(robot_models):
    import pkm_dynamics
    from pkm_dynamics.core.errors import StateError

    model = robot_models("3RRR")
    zero = lambda t, s: np.zeros(3)  # noqa: E731
    good = (model.home_position, model.home_quaternion, np.zeros(3), np.zeros(3))
    for args in ((good, zero, -1.0, 0.001), (good, zero, 1.0, 0.0), ((good[0], [0, 0, 0, np.nan]) + good[2:], zero,
                                                                     1.0, 0.01)):
        with pytest.raises(StateError):
            pkm_dynamics.runtime.simulate(model, *args)


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "pkm_dynamics", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=300)


def test_cli_simulate_writes_a_log_and_sim_plot_reads_it(tmp_path):
    from pkm_dynamics.bags.reader import read_bag

    out = tmp_path / "sim.mcap"
    r = _cli("simulate", "3RRR", "--controller", "pd", "--duration", "0.3", "--rate", "500", "--mass-error",
             "0.05", "--out", str(out))
    assert r.returncode == 0, r.stderr
    bag = read_bag(out)
    assert bag.count("/sim/platform/state") == bag.count("/platform/state") == bag.count(
        "/pkm_dynamics/joint_efforts") == 151
    assert bag.info["kind"] == "simulation" and bag.info["controller"] == "pd"
    png = tmp_path / "sim.png"
    r = _cli("sim-plot", str(out), "--out", str(png))
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    r = _cli("sim-plot", str(tmp_path / "missing.mcap"))
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1


def test_cli_simulate_bad_arguments(tmp_path):
    for args in (("--duration", "-1"), ("--controller", "nope"), ("--rate", "0"),
                 ("--out", str(tmp_path / "no" / "such" / "x.mcap"))):
        r = _cli("simulate", "3RRR", *args)
        assert r.returncode == 2, (args, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1 and "Traceback" not in r.stderr
