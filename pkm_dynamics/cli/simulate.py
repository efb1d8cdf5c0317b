"""``pkm-dynamics simulate ROBOT`` (closed loop around the forward dynamics, MCAP log) and
``pkm-dynamics sim-plot LOG`` (tracking error and efforts of such a log, as a PNG).

The log has the node's topics, so the bag tools read it: ``/platform/state`` (the reference
state, what the node would get as input), ``/pkm_dynamics/joint_efforts`` (the efforts the
controller applied, with the simulated actuator positions and velocities), and
``/sim/platform/state`` (the simulated platform state). Stamps are EPOCH_NS + t (never wall time).
"""

from dataclasses import replace
import os
import shlex
import time

import numpy as np

from pkm_dynamics.artifact.values_file import read_values_file
from pkm_dynamics.bags.errors import BagError
from pkm_dynamics.bags.make import (BASE_FRAME, EPOCH_NS, INPUT_QOS, NODE_NAME, OUTPUT_QOS, state_dicts)
from pkm_dynamics.bags.reader import efforts, input_states, read_bag, STATE_TOPIC, STATE_TYPE
from pkm_dynamics.bags.writer import BagWriter, encode
from pkm_dynamics.cli.main import error_line
from pkm_dynamics.core.checks import dependent_torsion
from pkm_dynamics.core.version import __version__
from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.loading import load_model
from pkm_dynamics.runtime.simulate import (CONTROLLERS, orientation_error_angle, Reference, simulate, tracking_error)

SIM_STATE_TOPIC = "/sim/platform/state"
CONTROLLER_NAMES = ("feedforward", "pd", "pd-only", "computed-torque")


def add_commands(sub, commands):
    s = sub.add_parser("simulate", help="simulate the robot under a controller along the built-in trajectory",
                       description="Closed loop around the forward dynamics (RK4 at --rate) along the built-in "
                                   "trajectory of --duration s. Exit 0: completed; 3: the motion stopped early "
                                   "(IK failure, singularity, limits; the log holds it up to there); 2: bad input.")
    s.add_argument("robot", help="robot name in config/robots or a definition YAML path")
    s.add_argument("--model-dir", help="folder of precompiled models")
    s.add_argument("--controller", choices=CONTROLLER_NAMES, default="pd",
                   help="feedforward (open loop), pd (actuator-space PD + feedforward, default), pd-only, "
                        "computed-torque (task space)")
    s.add_argument("--duration", type=float, default=5.0, help="s (default 5)")
    s.add_argument("--rate", type=float, default=1000.0, help="integration and log rate, Hz (default 1000)")
    s.add_argument("--natural-frequency", type=float, default=20.0, help="feedback bandwidth ω_n, rad/s")
    s.add_argument("--mass-error", type=float, default=0.0,
                   help="relative platform-mass error of the plant against the controller's model (0.05 = 5%%)")
    s.add_argument("--values", metavar="FILE", help="a values file (e.g. from pkm-dynamics identify) for the "
                                                    "controller's model; the plant keeps the definition's values")
    s.add_argument("--out", help="MCAP log to write (default: print a summary only)")
    p = sub.add_parser("sim-plot", help="tracking error and efforts of a 'simulate' log as a PNG")
    p.add_argument("log", help="an MCAP file written by pkm-dynamics simulate")
    p.add_argument("--out", help="PNG (default: LOG with .png)")
    commands["simulate"] = cmd_simulate
    commands["sim-plot"] = cmd_sim_plot


def _fail(msg):
    error_line(f"pkm-dynamics: error: {msg}")
    return 2


def _values_form(args):
    """The parameter form of the values file of ``args`` (its model's artifact), or 2 without one."""
    if not args.values:
        return 2
    definition = load_definition(resolve_robot(args.robot))
    return read_values_file(args.values, definition).parameter_form


def cmd_simulate(args):

    if not (0 < args.duration < 1e4 and 0 < args.rate <= 1e5) or args.duration * args.rate > 1e6:
        return _fail("--duration and --rate must be > 0 and give at most 1e6 steps")
    if not (-0.9 < args.mass_error < 10 and 0 < args.natural_frequency < 1e4):
        return _fail("--mass-error must be in (-0.9, 10) and --natural-frequency in (0, 1e4)")
    if args.out and not os.path.isdir(os.path.dirname(os.path.abspath(args.out))):
        return _fail(f"--out {args.out}: the folder does not exist")
    plant = load_model(args.robot, model_dir=args.model_dir, parameters=_values_form(args))
    model = plant.with_values_file(args.values) if args.values else plant
    if args.mass_error:
        plant = plant.with_values(platform=replace(plant.values.platform,
                                                   mass=plant.values.platform.mass * (1 + args.mass_error)))
    dt = 1.0 / args.rate
    ref = Reference(model, args.duration, dt=dt)
    kw = {} if args.controller == "feedforward" else {"natural_frequency": args.natural_frequency}
    controller = CONTROLLERS[args.controller](model, ref, **kw)
    t0 = time.perf_counter()
    res = simulate(plant, ref.initial_state(), controller, args.duration, dt)
    elapsed = time.perf_counter() - t0
    print(f"{model.name}: {args.controller}, {len(res.t)} samples in {elapsed:.2f} s; {res.reason}: {res.message}")
    if len(res.t):
        err_p, err_r = tracking_error(res, ref)
        print(f"  max tracking error {err_p.max():.3g} m, {err_r.max():.3g} rad; "
              f"max |effort| {np.abs(res.actuator_efforts).max():.4g}")
    if args.out:
        command = shlex.join(["pkm-dynamics", "simulate", str(args.robot), "--controller", args.controller,
                              "--duration", f"{args.duration:g}", "--rate", f"{args.rate:g}", "--out", args.out])
        write_simulation_bag(args.out, model, res, ref, {"controller": args.controller, "command": command,
                                                         "mass_error": f"{args.mass_error:g}"})
        print(f"  -> {args.out}")
    if res.completed:
        return 0
    error_line(f"pkm-dynamics: {res.reason}: {res.message}")      # exit 3: stopped early, with the reason
    return 3


def write_simulation_bag(out, model, result, reference, extra):
    """The log of a run (module docstring): reference input, applied efforts, simulated state."""
    names = list(model.actuator_names)
    info = {"robot": model.name, "definition_sha256": model.structure_sha256, "values_sha256": model.values_sha256,
            "generator": "pkm_dynamics simulate", "generator_version": __version__, "kind": "simulation",
            "reason": result.reason, "message": result.message, "samples": str(len(result.t)),
            "epoch_ns": str(EPOCH_NS), "platform_dof": ",".join(model.platform_dof),
            "actuator_names": ",".join(names), "node_name": NODE_NAME, "base_frame": BASE_FRAME, **extra}
    effort_topic = f"/{NODE_NAME}/joint_efforts"
    with BagWriter(out, name=os.path.basename(out)) as w:
        w.add_metadata("pkm_dynamics", info)
        w.add_topic(STATE_TOPIC, STATE_TYPE, [INPUT_QOS])
        w.add_topic(SIM_STATE_TOPIC, STATE_TYPE, [OUTPUT_QOS])
        w.add_topic(effort_topic, "sensor_msgs/msg/JointState", [OUTPUT_QOS])
        for k, t in enumerate(result.t):
            stamp = EPOCH_NS + int(round(float(t) * 1e9))
            ref_state, _ = state_dicts(stamp, *reference(float(t)), frame=BASE_FRAME)
            sim_state, _ = state_dicts(stamp, result.position[k], result.quaternion[k], result.linear_velocity[k],
                                       result.angular_velocity[k], result.linear_acceleration[k],
                                       result.angular_acceleration[k], frame=BASE_FRAME)
            w.write(STATE_TOPIC, encode(STATE_TYPE, ref_state), stamp)
            w.write(SIM_STATE_TOPIC, encode(STATE_TYPE, sim_state), stamp)
            js = {"header": sim_state["header"], "name": names, "position": result.actuator_positions[k].tolist(),
                  "velocity": result.actuator_velocities[k].tolist(), "effort": result.actuator_efforts[k].tolist()}
            w.write(effort_topic, encode("sensor_msgs/msg/JointState", js), stamp)


def tracking_series(path):
    """(t, position error (N,), rotation error (N,), efforts (N, n), names, info) of a simulate log."""
    bag = read_bag(path)
    if bag.info.get("kind") != "simulation" or not bag.count(SIM_STATE_TOPIC):
        raise BagError(f"{path}: not a 'pkm-dynamics simulate' log (no {SIM_STATE_TOPIC})")
    ref, sim = input_states(bag), _sim_states(bag)
    if len(ref) != len(sim):
        raise BagError(f"{path}: {len(ref)} reference states but {len(sim)} simulated ones ({STATE_TOPIC})")
    err_p = np.linalg.norm(ref.position - sim.position, axis=1)
    tool_axis = dependent_torsion(tuple(bag.info.get("platform_dof", "").split(",")))    # 3T2R: the tool axes
    err_r = np.array([orientation_error_angle(a, b, tool_axis) for a, b in zip(ref.quaternion, sim.quaternion)])
    eff = efforts(bag)
    return (ref.stamp_ns - ref.stamp_ns[0]) * 1e-9, err_p, err_r, eff.effort, eff.names, bag.info


def _sim_states(bag):
    """The simulated states, read like the inputs (the same message type on another topic)."""
    return input_states(replace(bag, topics={STATE_TOPIC: bag.topics[SIM_STATE_TOPIC]},
                                messages={STATE_TOPIC: bag.messages[SIM_STATE_TOPIC]}))


def cmd_sim_plot(args):
    import matplotlib   # matplotlib: only when a picture is drawn

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt   # matplotlib: only when a picture is drawn

    t, err_p, err_r, eff, names, info = tracking_series(args.log)
    out = args.out or os.path.splitext(args.log)[0] + ".png"
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(11, 6), sharex=True)
    ax1.semilogy(t, np.maximum(err_p, 1e-16), label="|r_ref − r| [m]")
    if np.any(err_r):
        ax1.semilogy(t, np.maximum(err_r, 1e-16), label="|log(R_ref Rᵀ)| [rad]")
    ax1.set_ylabel("tracking error")
    ax1.grid(alpha=0.3, which="both")
    ax1.legend(fontsize=8)
    for i, n in enumerate(names):
        ax2.plot(t, eff[:, i], label=n, lw=1.0)
    ax2.set_ylabel("applied effort [N·m / N]")
    ax2.set_xlabel("time [s]")
    ax2.grid(alpha=0.3)
    ax2.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(f"{info.get('robot', '?')}: {info.get('controller', '?')} ({info.get('reason', '?')})")
    fig.tight_layout()
    try:
        fig.savefig(out, dpi=100, format="png")
    except OSError as exc:
        return _fail(f"--out {out}: cannot write ({exc.strerror})")
    finally:
        plt.close(fig)
    print(f"max tracking error {err_p.max():.3g} m, {err_r.max():.3g} rad -> {out}")
    return 0
