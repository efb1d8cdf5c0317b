"""Command line: ``pkm-dynamics generate|info|eval|trajectory ROBOT ...``.

Bad input (definition, state, IK, singularity, arguments) exits with code 2 and one line on
stderr, never a traceback.
"""

import argparse
import importlib
import json
import math
import sys
import time

import numpy as np

from pkm_dynamics.artifact.format import read_manifest, read_provenance
from pkm_dynamics.core.checks import dependent_torsion
from pkm_dynamics.core.errors import excerpt, MAX_MESSAGE, one_line, PkmDynamicsError
from pkm_dynamics.core.frozen import thaw
from pkm_dynamics.core.rotations import euler_to_matrix, matrix_to_quaternion
from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.kinematics.trajectory import smooth_trajectory
from pkm_dynamics.loading import load_model


def error_line(text):
    """Write one bounded, printable line to stderr (why: callers parse it; no file text, no escapes)."""
    sys.stderr.write(one_line(text, MAX_MESSAGE) + "\n")


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        error_line(f"pkm-dynamics: error: {message} (see pkm-dynamics --help)")
        raise SystemExit(2)


def _parser():
    p = _Parser(prog="pkm-dynamics", description="Symbolic inverse dynamics of parallel kinematic machines.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    def robot_args(s, evaluating=False):
        s.add_argument("robot", help="robot name in config/robots (e.g. 6UPS) or a definition YAML path")
        s.add_argument("--model-dir", help="folder of precompiled models (default: $PKM_DYNAMICS_CACHE or "
                                           "~/.cache/pkm_dynamics/models)")
        s.add_argument("--fold-values", action="store_true", help="bake the definition's values into the code "
                                                                  "(fastest; values cannot change afterwards)")
        s.add_argument("--parameters", type=int, choices=(1, 2, 3), default=None,
                       help="dynamics parameters: 1 mass/CoM/inertia about the CoM, 2 first moments and inertia "
                            "about the frame origin (default; with --values: the file's form), 3 base (minimal) "
                            "parameters")
        if evaluating:
            s.add_argument("--values", metavar="FILE", help="a values file (pkm_dynamics.values/1, e.g. from "
                                                            "pkm-dynamics identify): its dynamics parameters and "
                                                            "friction instead of the definition's")

    g = sub.add_parser("generate", help="generate (or regenerate) the precompiled model")
    robot_args(g)
    g.add_argument("--json", action="store_true", help="print a JSON summary")
    i = sub.add_parser("info", help="DOF, actuators, operation counts, provenance")
    robot_args(i, evaluating=True)
    i.add_argument("--json", action="store_true")
    e = sub.add_parser("eval", help="inverse dynamics of one platform state")
    robot_args(e, evaluating=True)
    pose = e.add_mutually_exclusive_group()
    pose.add_argument("--pose", nargs=7, type=float, metavar=("X", "Y", "Z", "QX", "QY", "QZ", "QW"),
                      help="position (m) and unit quaternion (default: home)")
    pose.add_argument("--pose-euler", nargs=6, type=float, metavar=("X", "Y", "Z", "A", "B", "C"),
                      help="position (m) and Euler angles (rad) in the robot's convention")
    e.add_argument("--twist", nargs=6, type=float, default=[0.0] * 6, metavar=("VX", "VY", "VZ", "WX", "WY", "WZ"),
                   help="linear velocity (m/s) and angular velocity (rad/s), frame 0")
    e.add_argument("--accel", nargs=6, type=float, default=[0.0] * 6,
                   metavar=("AX", "AY", "AZ", "DWX", "DWY", "DWZ"),
                   help="linear (m/s²) and angular (rad/s²) acceleration, frame 0")
    e.add_argument("--json", action="store_true")
    t = sub.add_parser("trajectory", help="efforts along a built-in smooth trajectory around home")
    robot_args(t, evaluating=True)
    t.add_argument("--duration", type=float, default=2.0, help="s (default 2)")
    t.add_argument("--rate", type=float, default=500.0, help="Hz (default 500)")
    t.add_argument("--out", help="CSV file (default: print a short table)")
    for module in _EXTENSIONS:       # further commands live next to their implementation
        importlib.import_module(module).add_commands(sub, _COMMANDS)
    return p


def main(argv=None):
    args = _parser().parse_args(argv)
    try:
        return _COMMANDS[args.command](args)
    except PkmDynamicsError as exc:
        error_line(f"pkm-dynamics: {exc.reason}: {exc}")
        return 2
    except BrokenPipeError:      # the reader closed the pipe (| head): not an error
        return 0
    except OSError as exc:       # unwritable --out / --model-dir, missing folder, full disk
        error_line(f"pkm-dynamics: error: {exc.strerror or type(exc).__name__}: {excerpt(exc.filename or '', 120)}")
        return 2


def _load(args):
    values = getattr(args, "values", None)
    if values is not None and args.fold_values:
        raise SystemExit(_fail("--values cannot be combined with --fold-values (its values are in the code)"))
    return load_model(args.robot, model_dir=args.model_dir, fold_values=args.fold_values, parameters=args.parameters,
                      values=values)


def cmd_generate(args):
    from pkm_dynamics.generator.generate import generate_model   # SymPy: only when a model is generated

    definition = load_definition(resolve_robot(args.robot))
    t0 = time.perf_counter()
    if args.parameters == 3 and args.fold_values:
        raise SystemExit(_fail("--fold-values cannot be combined with --parameters 3"))
    path = generate_model(definition, args.model_dir, fold_values=args.fold_values, parameters=args.parameters or 2)

    info = read_manifest(path)
    summary = {"model_path": str(path), "definition_sha256": info["structure_sha256"],
               "values_sha256": info["values_sha256"],
               "generation_seconds": read_provenance(path).get("generation_seconds", 0.0),
               "weighted_operations": info["operation_counts"]["platform_wrench"]
               + info["operation_counts"]["inverse_jacobian"]}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"generated {definition.name} in {time.perf_counter() - t0:.2f} s -> {path}\n"
              f"  weighted ops: platform wrench {info['operation_counts']['platform_wrench']}, "
              f"inverse Jacobian {info['operation_counts']['inverse_jacobian']}")
    return 0


def _asymmetric_summary(d):
    """'asymmetric (k leg structures): leg 1 RRR (shared chain), leg 2 PRR (own chain, own links), ...'"""
    groups = d.leg_structure_groups()
    legs = []
    for i, leg in enumerate(d.legs):
        own = [f"own {k}" for k in ("chain", "coupling_joint", "links") if getattr(leg, k) is not None]
        types = "".join(j.type for j in d.leg_chain(i)[:d.leg_coupling_joint(i)])
        legs.append(f"leg {i + 1} {types} ({', '.join(own) or 'shared chain and links'})")
    return f"asymmetric ({len(set(groups))} leg structures): " + "; ".join(legs)


def cmd_info(args):
    model = _load(args)
    info = thaw(model.info)          # plain dicts and lists for json
    made_with = info.get("values_sha256")
    info["values_sha256"] = model.values_sha256      # the loaded definition's values, as evaluated
    other = made_with != model.values_sha256
    if other:
        info["artifact_values_sha256"] = made_with
    if model.values_file is not None:
        info["values_file"] = {"path": model.values_file.path, "sha256": model.values_file.sha256,
                               "parameter_form": model.values_file.parameter_form}
    if model.redundant:
        info["redundant"] = {"actuators": model.n_actuators, "dof": model.dof,
                             "actuator_weights": [float(v) for v in model.actuator_weights]}
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    oc = info["operation_counts"]
    print(f"robot        {info['robot']}  ({info['description']})\n"
          f"DOF          {info['dof']}  {info['platform_dof']}\n"
          f"actuators    {', '.join(f'{n} ({t})' for n, t in zip(info['actuator_names'], info['actuator_types']))}\n"
          f"structure    sha256 {info['structure_sha256']}\n"
          f"values       sha256 {info['values_sha256']}{' (folded into the code)' if info['folded_values'] else ''}"
          f"{f' (the model folder was generated with values sha256 {made_with})' if other else ''}\n"
          f"generated    {info.get('created', '?')} by pkm_dynamics {info['generator_version']}, SymPy "
          f"{info['sympy_version']}, in {info.get('generation_seconds', '?')} s\n"
          f"model        {model.model_path}\n"
          f"weighted ops ({oc['weights']}):\n"
          f"  platform wrench tau_s   {oc['platform_wrench']}\n"
          f"  inverse Jacobian J      {oc['inverse_jacobian']}\n"
          f"  M, c, g                 {oc['dynamics_terms']}\n"
          f"  leg IK step             {oc['leg_ik']}")
    if model.definition.full_frame:
        d = model.definition
        print(f"legs         full frame, beyond Job 2018's restriction (coupling_euler): {d.n_leg_joints} joints with "
              f"mass before the coupling joint for {d.n_translational} translational DOF, the IK solves all "
              f"{d.n_chain_joints} chain joints")
    if dependent_torsion(model.platform_dof):
        print("platform     3T2R (dependent rotation about the tool axis): x, y, z and the two tilts of the tool "
              "axis z_P are free, the legs fix the rotation about it (solved per state, returned with the results)")
    if model.definition.asymmetric:
        print(f"legs         {_asymmetric_summary(model.definition)}")
    passive = [str(i + 1) for i, leg in enumerate(model.definition.legs) if not leg.active_joints]
    if passive:
        print(f"legs         passive (active_joint: [], no actuator): leg {', '.join(passive)}")
    if model.redundant:
        w = ", ".join(f"{v:g}" for v in model.actuator_weights)
        print(f"actuation    redundant ({model.n_actuators} actuators for {model.dof} DOF): tau_a is the weighted "
              f"minimum-norm solution of J^T tau_a = tau_s (weights {w})")
    form = info.get("parameter_form", 2)
    if model.values_file is not None:
        print(f"values file  {excerpt(model.values_file.path, 120)} (sha256 {model.values_file.sha256[:16]}...): its "
              "dynamics parameters and friction replace the definition's")
    print(f"parameters   DynPar {form}"
          + {1: " (mass, CoM, inertia about the CoM)", 2: " (mass, first moment, inertia about the frame origin)",
             3: ""}[form])
    base = info.get("base_parameters")
    if base:
        print(f"base params  {base['count']} of {base['of']} (rank of the full regressor {base['rank_full']}), "
              "regrouped DynPar 2 parameters:")
        for g in base.get("groupings", base["groupings_at_definition_values"]):
            print(f"  {g}")
    return 0


def cmd_eval(args):
    model = _load(args)
    if args.pose:
        pos, quat = args.pose[:3], args.pose[3:]
    elif args.pose_euler:
        pos = args.pose_euler[:3]
        quat = matrix_to_quaternion(euler_to_matrix(args.pose_euler[3:], model.definition.euler))
    else:
        pos, quat = model.home_position, model.home_quaternion
    r = model.inverse_dynamics(pos, quat, args.twist[:3], args.twist[3:], args.accel[:3], args.accel[3:])
    if args.json:
        print(json.dumps({"actuator_names": model.actuator_names, "effort": r.actuator_efforts.tolist(),
                          "platform_wrench": r.platform_wrench.tolist(), "leg_joints": r.leg_joint_positions.tolist(),
                          "actuator_position": r.actuator_positions.tolist(),
                          "actuator_velocity": r.actuator_velocities.tolist()}))
        return 0
    unit = {"R": "N·m", "P": "N"}
    for name, t, e, q in zip(model.actuator_names, model.actuator_types, r.actuator_efforts, r.actuator_positions):
        print(f"{name:>14}  {e:+12.6f} {unit[t]:<4} at q = {q:+.6f} {'rad' if t == 'R' else 'm'}")
    if r.dependent_rotation is not None:       # 3T2R: the rotation the legs fix about the tool axis
        dr = r.dependent_rotation
        print(f"{'torsion':>14}  {float(dr.torsion):+12.9f} rad  (about the tool axis; orientation x y z w "
              f"{' '.join(f'{c:+.9f}' for c in dr.quaternion_xyzw)})")
    return 0


def cmd_trajectory(args):
    model = _load(args)
    if not (0 < args.duration < math.inf and 0 < args.rate < math.inf) or args.duration * args.rate > 1e7:
        return _fail("--duration and --rate must be finite, > 0, and give at most 10 million samples")
    try:
        tr = smooth_trajectory(model.definition, model.values, duration=args.duration, rate=args.rate)
    except (ValueError, OverflowError, MemoryError) as exc:
        return _fail(f"cannot sample the trajectory: {exc}")
    t0 = time.perf_counter()
    r = model.inverse_dynamics(tr.position, tr.quaternion, tr.linear_velocity, tr.angular_velocity,
                               tr.linear_acceleration, tr.angular_acceleration)
    elapsed = time.perf_counter() - t0
    if args.out:
        header = "t," + ",".join(f"{n}_effort" for n in model.actuator_names) + "," + \
                 ",".join(f"{n}_position" for n in model.actuator_names)
        np.savetxt(args.out, np.column_stack([tr.t, r.actuator_efforts, r.actuator_positions]), delimiter=",",
                   header=header, comments="", fmt="%.10g")
        print(f"{len(tr.t)} states in {elapsed * 1e3:.1f} ms -> {args.out}")
        return 0
    print_effort_table(model, tr.t, r.actuator_efforts)
    print(f"{len(tr.t)} states evaluated in {elapsed * 1e3:.1f} ms ({len(tr.t) / elapsed:,.0f} states/s)")
    return 0


def print_effort_table(model, t, efforts, rows=11):
    unit = {"R": "N·m", "P": "N"}
    heads = [f"{n} [{unit[k]}]" for n, k in zip(model.actuator_names, model.actuator_types)]
    width = max(12, max(len(h) for h in heads) + 1)
    print(f"{'t [s]':>7} " + "".join(f"{h:>{width}}" for h in heads))
    for k in np.linspace(0, len(t) - 1, min(rows, len(t))).astype(int):
        print(f"{t[k]:7.3f} " + "".join(f"{e:>{width}.4f}" for e in efforts[k]))


def _fail(msg):
    error_line(f"pkm-dynamics: error: {msg}")
    return 2


# modules with add_commands(subparsers, commands): each registers its subcommands
_EXTENSIONS = ["pkm_dynamics.cli.bags", "pkm_dynamics.cli.report", "pkm_dynamics.cli.export",
               "pkm_dynamics.cli.simulate", "pkm_dynamics.cli.viz", "pkm_dynamics.cli.sweep",
               "pkm_dynamics.cli.identify"]
_COMMANDS = {"generate": cmd_generate, "info": cmd_info, "eval": cmd_eval, "trajectory": cmd_trajectory}

if __name__ == "__main__":
    sys.exit(main())
