"""Identification closed loop: MuJoCo (an engine nobody here wrote) simulates the robot's MJCF under
"true" values that differ from the definition's (masses ±20 %, CoMs, inertias) and with actuator
friction; its encoder positions and commanded efforts, with noise, at 1 kHz, go into bags;
`identify` must recover the true base parameters within 3σ, predict a validation bag's efforts
within 2 % (the CAD values: ≥ 20 % off), and its values must make feedforward + PD track better.
"""

import numpy as np
import pytest
from dataclasses import replace

mujoco = pytest.importorskip("mujoco")

EPOCH = 1_700_000_000_000_000_000
FRICTION_SHARE = 0.15      # Coulomb c_i and viscous b_i·RMS(q̇_i) as shares of the actuator's RMS effort


def _true_model(model, seed=3):
    rng = np.random.default_rng(seed)

    def body(b):
        return replace(b, mass=b.mass * rng.choice([0.8, 1.2]), com=np.asarray(b.com) + rng.uniform(-0.01, 0.01, 3),
                       inertia=np.asarray(b.inertia) * rng.uniform(0.8, 1.2))
    return model.with_values(platform=body(model.values.platform), links=[body(b) for b in model.values.links])


def _logs(tmp, model, true, period, harmonics, iterations, noise=0.01):
    from pkm_dynamics.identification.excitation import Bounds, optimise_excitation
    from pkm_dynamics.identification.logs import write_actuator_log
    from pkm_dynamics.identification.plant import MujocoPlant

    bounds = Bounds((0.05, 0.15), (0.5, 2.0), (5.0, 20.0))
    ex = optimise_excitation(model, period, harmonics, ("coulomb", "viscous"), bounds, iterations)
    probe = model.inverse_dynamics(*ex.fourier.states(np.arange(2000) * period / 2000))
    rms_tau = np.sqrt(np.mean(np.asarray(probe.actuator_efforts) ** 2, axis=0))
    rms_qd = np.sqrt(np.mean(np.asarray(probe.actuator_velocities) ** 2, axis=0))
    friction = {a: {"coulomb": FRICTION_SHARE * f, "viscous": FRICTION_SHARE * f / v}
                for a, f, v in zip(model.actuator_names, rms_tau, rms_qd)}
    plant = MujocoPlant(true, friction)
    paths = []
    for k, periods in enumerate((2, 1)):
        t = np.arange(int(round(periods * period * 1000)) + 1) / 1000.0
        ref = ex.fourier.states(t)
        ff = model.inverse_dynamics(*ref).actuator_efforts
        sigma = noise * np.sqrt(np.mean(ff ** 2, axis=0))        # 1 % of the feedforward's RMS effort
        run = plant.run(ref, ff, control_model=model, position_noise=1e-6, effort_noise=sigma, rng=k)
        path = tmp / f"{model.name}_{k}.mcap"
        write_actuator_log(path, model, EPOCH + np.round(run.t * 1e9).astype(np.int64), run.actuator_positions,
                           run.efforts)
        paths.append(path)
    return ex, plant, friction, paths


def closed_loop(tmp, robot, period, harmonics, iterations):
    from pkm_dynamics import load_model
    from pkm_dynamics.definition.load import resolve_robot
    from pkm_dynamics.identification import regression as reg
    from pkm_dynamics.identification.pipeline import Options, identify

    model = load_model(resolve_robot(robot), parameters=3)
    true = _true_model(model)
    ex, plant, friction, (train, valid) = _logs(tmp, model, true, period, harmonics, iterations)
    result = identify(model, [str(train)], [str(valid)], Options(friction=("coulomb", "viscous")))
    est = result.estimate
    truth = dict(true.base_parameters)
    z = {n: (v - truth[n]) / s for n, v, s in zip(est.names, est.values, est.sigma) if n in truth and n not in est.silent}
    ident_val, cad_val = result.residuals[str(valid)]
    print(f"\nIDENTIFY {model.name}: κ {est.condition:.3g} (excitation {ex.condition:.3g}, random "
          f"{ex.random_condition:.3g}); max |z| {max(abs(v) for v in z.values()):.2f} ({max(z, key=lambda n: abs(z[n]))}); validation rel. RMS "
          f"identified {100 * ident_val.max():.2f} %, CAD {100 * cad_val.min():.1f} %")
    # tracking with feedforward + weak PD: identified vs CAD feedforward on a fresh period
    t = np.arange(int(round(period * 1000)) + 1) / 1000.0
    ref = ex.fourier.states(t)
    stacked = reg.actuator_regressor(model, ref, model.inverse_dynamics(*ref).actuator_velocities,
                                     ("coulomb", "viscous"))
    ff_ident = reg.predicted_efforts(stacked, est)
    ff_cad = stacked.efforts
    err_ident = plant.run(ref, ff_ident, natural_frequency=5.0, control_model=model).position_error
    err_cad = plant.run(ref, ff_cad, natural_frequency=5.0, control_model=model).position_error
    print(f"IDENTIFY {model.name}: tracking error feedforward + PD identified {err_ident:.3g} m, CAD {err_cad:.3g} m")
    assert all(abs(v) <= 3.0 for v in z.values()), z
    assert ident_val.max() <= 0.02 and cad_val.min() >= 0.20, (ident_val, cad_val)
    assert err_ident < 0.5 * err_cad
    return model, result, (train, valid)


@pytest.fixture(scope="module")
def fast_loop(tmp_path_factory):
    return closed_loop(tmp_path_factory.mktemp("ident"), "test/robots/3PRR.yaml", 4.0, 4, 20)


def test_closed_loop_3prr(fast_loop):
    model, result, _ = fast_loop
    assert result.estimate.names[:len(model.base_parameters)] == tuple(model.base_parameters)


@pytest.mark.slow
@pytest.mark.parametrize("robot", ["3RRR", "6UPS"])
def test_closed_loop_slow(tmp_path, robot):
    closed_loop(tmp_path, robot, 5.0, 4, 60)


def _cli(*argv):
    from pkm_dynamics.cli.main import main
    return main([str(a) for a in argv])


def test_identify_cli_writes_a_values_file_the_reader_accepts(fast_loop, tmp_path, capsys):
    from pkm_dynamics.artifact.values_file import read_values_file

    model, result, (train, valid) = fast_loop
    out = tmp_path / "identified.yaml"
    assert _cli("identify", "test/robots/3PRR.yaml", "--bag", train, "--validate", valid, "--friction",
                "coulomb,viscous", "--out", out) == 0
    text = capsys.readouterr().out
    assert "condition number" in text and "validation" in text
    vf = read_values_file(out, model.definition, list(model.base_parameters))
    assert vf.parameter_form == 3 and set(vf.parameters) == set(model.base_parameters)
    assert vf.parameters["mP"] == pytest.approx(result.estimate.as_dict()["mP"])
    assert set(vf.friction) == set(model.actuator_names)


@pytest.fixture(scope="module")
def bad_logs(fast_loop, tmp_path_factory):
    """Logs that must be refused: NaN, too short, no JointState topic, a still robot (rank)."""
    from pkm_dynamics.identification.logs import read_actuator_log, write_actuator_log

    model, _, (train, _) = fast_loop
    tmp = tmp_path_factory.mktemp("bad")
    log = read_actuator_log(train, model)
    q, tau = log.positions.copy(), log.efforts.copy()
    q[500, 1] = np.nan
    write_actuator_log(tmp / "nan.mcap", model, log.stamp_ns, q, log.efforts)
    write_actuator_log(tmp / "short.mcap", model, log.stamp_ns[:300], log.positions[:300], tau[:300])
    write_actuator_log(tmp / "topic.mcap", model, log.stamp_ns, log.positions, tau, topic="/other")
    still = np.repeat(log.positions[:1], len(log.positions), axis=0)      # nothing but gravity and offsets
    write_actuator_log(tmp / "rank.mcap", model, log.stamp_ns, still, log.efforts)
    return tmp


@pytest.mark.parametrize("case,expect", [("nan", "NaN"), ("short", "too short"), ("topic", "no position topic"),
                                         ("robot", "another robot"), ("rank", "rank-deficient"),
                                         ("delay", "effort-delay")])
def test_bad_logs_are_one_line_errors(fast_loop, bad_logs, tmp_path, capsys, case, expect):
    model, _, (train, _) = fast_loop
    args = ["--friction", "offset" if case == "rank" else "coulomb,viscous"]
    path = bad_logs / f"{case}.mcap"
    robot = "test/robots/3PRR.yaml"
    if case == "robot":
        robot = "test/robots/3PUU.yaml"          # 3 actuators too, but other joint names / structure
        path = train
    if case == "delay":                          # a lag of more than one sample is no held effort
        args, path = args + ["--effort-delay", "2"], train
    assert _cli("identify", robot, "--bag", path, *args, "--out", tmp_path / "x.yaml") == 2
    err = capsys.readouterr().err.strip()
    assert expect in err and "\n" not in err and "Traceback" not in err, err
    assert not (tmp_path / "x.yaml").exists()


def test_excite_prints_both_condition_numbers_and_writes_a_playable_bag(tmp_path, capsys):
    from pkm_dynamics.bags.reader import input_states, read_bag

    out = tmp_path / "excite.mcap"
    assert _cli("excite", "test/robots/3PRR.yaml", "--duration", 2, "--harmonics", 3, "--iterations", 30,
                "--rate", 200, "--out", out) == 0
    text = capsys.readouterr().out
    optimised, random = (float(x) for x in
                         text.split("regressor ")[1].split(" (a plain random trajectory: ")[:1]
                         + [text.split("random trajectory: ")[1].split(")")[0]])
    assert optimised <= random
    states = input_states(read_bag(out))
    assert len(states) == 401
    assert np.allclose(states.position[0], states.position[-1], atol=1e-12)     # periodic, from home at rest
    assert np.allclose(states.linear_velocity[[0, -1]], 0.0, atol=1e-12)


def test_essential_and_consistent_solutions(fast_loop):
    from pkm_dynamics.identification import regression as reg
    from pkm_dynamics.identification.consistent import consistent_solution
    from pkm_dynamics.identification.pipeline import stack

    model, result, _ = fast_loop
    stacked, efforts = stack(result.training)
    essential = reg.essential_parameters(stacked, efforts, threshold=2.0)
    kept = [i for i, n in enumerate(essential.names)
            if n not in essential.dropped + essential.silent and "." not in n]      # friction columns always stay
    assert essential.dropped and all(essential.values[essential.names.index(n)] == 0 for n in essential.dropped)
    assert kept and np.all(essential.relative_sigma[kept] <= 2.0)
    pytest.importorskip("cvxpy")
    consistent, status = consistent_solution(model, stacked, efforts, result.estimate)
    assert status.startswith("optimal")
    final = reg.Estimate(result.estimate.names, np.array([consistent[n] for n in result.estimate.names]),
                         result.estimate.sigma, result.estimate.actuator_sigma, result.estimate.condition)
    def weighted_cost(estimate):
        r = (efforts - reg.predicted_efforts(stacked, estimate)) * stacked.mask / result.estimate.actuator_sigma
        return float(np.sum(r ** 2))
    assert weighted_cost(final) >= weighted_cost(result.estimate) * (1 - 1e-6)   # constrained: no better fit
    assert reg.relative_rms(efforts, reg.predicted_efforts(stacked, final), stacked.mask).max() <= 0.02
