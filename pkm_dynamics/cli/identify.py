"""``pkm-dynamics excite ROBOT`` (an optimised excitation trajectory as a bag) and
``pkm-dynamics identify ROBOT --bag LOG ...`` (base parameters and friction from encoder/effort
logs, written as a values file). Bad input: one line on stderr, exit 2."""

import datetime
import os
import shlex
import sys

from pkm_dynamics.artifact.values_file import write_values_file
from pkm_dynamics.bags.make import make_bag
from pkm_dynamics.cli.main import error_line
from pkm_dynamics.identification import excitation as exc
from pkm_dynamics.identification import pipeline, report
from pkm_dynamics.identification.logs import POSITION_TOPIC
from pkm_dynamics.identification.regression import FRICTION_KINDS
from pkm_dynamics.loading import load_model


def add_commands(sub, commands):
    e = sub.add_parser("excite", help="optimised periodic excitation trajectory for identification, as a bag")
    e.add_argument("robot", help="robot name in config/robots or a definition YAML path")
    e.add_argument("--model-dir", help="folder of precompiled models")
    e.add_argument("--duration", type=float, default=10.0, help="period of the trajectory, s (default 10)")
    e.add_argument("--harmonics", type=int, default=5, help="harmonics per coordinate (default 5)")
    e.add_argument("--rate", type=float, default=1000.0, help="bag rate, Hz (default 1000)")
    e.add_argument("--iterations", type=int, default=400, help="optimiser evaluations (default 400)")
    e.add_argument("--amplitude", type=float, nargs=2, default=exc.Bounds.position, metavar=("M", "RAD"),
                   help="bound on |translation| and |angle| from home")
    e.add_argument("--max-velocity", type=float, nargs=2, default=exc.Bounds.velocity, metavar=("M/S", "RAD/S"))
    e.add_argument("--max-acceleration", type=float, nargs=2, default=exc.Bounds.acceleration,
                   metavar=("M/S2", "RAD/S2"))
    e.add_argument("--singularity-margin", type=float, default=exc.Bounds.singularity_margin,
                   help="κ(J_s^qa) at most this times its value at home (default 10)")
    e.add_argument("--friction", default="", help="friction columns to excite too: coulomb,viscous,offset")
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--out", required=True, help="MCAP bag to write")
    i = sub.add_parser("identify", help="base parameters and friction from encoder/effort logs -> values file")
    i.add_argument("robot", help="robot name in config/robots or a definition YAML path")
    i.add_argument("--model-dir", help="folder of precompiled models")
    i.add_argument("--bag", action="append", required=True, help="identification log (repeatable)")
    i.add_argument("--validate", action="append", default=[], help="validation log (repeatable)")
    i.add_argument("--position-topic", default=POSITION_TOPIC, help=f"JointState positions (default {POSITION_TOPIC})")
    i.add_argument("--effort-topic", help="JointState efforts (default: the position topic)")
    i.add_argument("--friction", default="", help="friction columns: coulomb,viscous,offset (plus the legs' keys)")
    i.add_argument("--cutoff", type=float, help="low-pass cut-off, Hz (default 2%% of the sample rate)")
    i.add_argument("--decimate", type=int, help="keep every k-th filtered sample (default from the cut-off)")
    i.add_argument("--effort-delay", type=float, default=pipeline.HELD_EFFORT_DELAY,
                   help="samples the logged efforts lag the positions (default 0.5: commanded efforts held "
                        "over a control period; 0: efforts measured with the positions)")
    i.add_argument("--essential", type=float, nargs="?", const=10.0,
                   help="keep only essential parameters (relative σ below this %%, default 10)")
    i.add_argument("--consistent", action="store_true", help="physically consistent solution (SDP, needs cvxpy)")
    i.add_argument("--plot", help="PNG of measured vs predicted efforts (needs matplotlib)")
    i.add_argument("--out", required=True, help="values file to write (identified.yaml)")
    commands["excite"] = cmd_excite
    commands["identify"] = cmd_identify


def _fail(msg):
    error_line(f"pkm-dynamics: error: {msg}")
    return 2


def _kinds(text):
    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in kinds if k not in FRICTION_KINDS]
    if bad:
        raise ValueError(f"--friction: unknown kind {', '.join(bad)} (one of {', '.join(FRICTION_KINDS)})")
    return kinds


def _out_folder(out):
    folder = os.path.dirname(os.path.abspath(out))
    return None if os.path.isdir(folder) else f"--out {out}: the folder does not exist"


def cmd_excite(args):
    try:
        kinds = _kinds(args.friction)
    except ValueError as err:
        return _fail(str(err))
    if not (0 < args.duration <= 3600 and 2 <= args.harmonics <= 50 and 0 < args.rate <= 1e4
            and 1 <= args.iterations <= 100_000):
        return _fail("--duration in (0, 3600] s, --harmonics in [2, 50], --rate in (0, 1e4] Hz, --iterations >= 1")
    if _out_folder(args.out):
        return _fail(_out_folder(args.out))
    model = load_model(args.robot, model_dir=args.model_dir, parameters=3)
    bounds = exc.Bounds(tuple(args.amplitude), tuple(args.max_velocity), tuple(args.max_acceleration),
                        args.singularity_margin)
    result = exc.optimise_excitation(model, args.duration, args.harmonics, kinds, bounds, args.iterations,
                                     seed=args.seed)
    print(f"{model.name}: condition number of the stacked base regressor {result.condition:.4g} "
          f"(a plain random trajectory: {result.random_condition:.4g}), {result.evaluations} evaluations")
    command = shlex.join(["pkm-dynamics", "excite", *sys.argv[2:]]) if sys.argv[1:2] == ["excite"] else "excite"
    summary = make_bag(args.robot, args.out, args.duration, args.rate, "excitation", command=command,
                       motions={"excitation": result.fourier.motion})
    print(f"  {summary['samples']} samples, period {args.duration:g} s, max |effort| "
          f"{summary['max_abs_effort']:.4g} -> {args.out}")
    return 0


def cmd_identify(args):
    try:
        kinds = _kinds(args.friction)
    except ValueError as err:
        return _fail(str(err))
    if _out_folder(args.out):
        return _fail(_out_folder(args.out))
    model = load_model(args.robot, model_dir=args.model_dir, parameters=3)
    options = pipeline.Options(friction=kinds, cutoff=args.cutoff, decimate=args.decimate,
                               position_topic=args.position_topic, effort_topic=args.effort_topic,
                               essential=args.essential, consistent=args.consistent,
                               effort_delay=args.effort_delay)
    result = pipeline.identify(model, args.bag, args.validate, options)     # errors: one line (cli.main)
    print(f"{model.name}: {len(result.estimate.names)} parameters from {len(args.bag)} log(s), cut-off "
          f"{result.cutoff:.3g} Hz, condition number {result.estimate.condition:.4g}")
    for line in report.parameter_table(result, dict(model.base_parameters)):
        print("  " + line)
    if result.consistent:
        print(f"  physically consistent solution (masses > 0, pseudo-inertias positive definite): "
              f"{result.consistent_status}; the values file gets it")
    for line in report.residual_lines(result, model.actuator_names):
        print("  " + line)
    source = {"command": shlex.join(["pkm-dynamics", "identify", str(args.robot)]),
              "bags": [os.path.basename(b) for b in args.bag], "validate": [os.path.basename(b) for b in args.validate],
              "date": datetime.date.today().isoformat()}
    write_values_file(args.out, model.definition, 3, result.base_parameters(model.base_parameters),
                      friction=result.friction(model.actuator_names) or None, sigma=result.sigma(), source=source)
    print(f"  -> {args.out}")
    if args.plot:
        try:
            print(f"  plot -> {report.plot_report(result, args.plot)}")
        except ImportError:
            print("  (no plot: matplotlib is not installed)")
    return 0
