"""CLI commands for MCAP logs: ``make-bag``, ``replay``, ``plot`` (registered by cli.py).

    pkm-dynamics make-bag ROBOT --out bags/ROBOT.mcap [--duration 2 --rate 500 --trajectory smooth]
    pkm-dynamics replay BAG [--robot ROBOT] [--tol 1e-8]       # exit 1 above tol (or NaN)
    pkm-dynamics plot BAG --out efforts.png [--robot ROBOT] [--no-compute]   # exit 1 on a NaN error

Bad input (file, robot, topics, hash mismatch) raises BagError: one line on stderr, exit 2.
"""

import json
import math
import time

import numpy as np

from pkm_dynamics.bags.errors import BagError
from pkm_dynamics.bags.make import command_line, make_bag
from pkm_dynamics.bags.plot import plot_bag
from pkm_dynamics.bags.replay import replay


def add_commands(subparsers, commands):
    m = subparsers.add_parser("make-bag", help="write an MCAP log of a trajectory with the efforts the "
                                               "generated model expects")
    m.add_argument("robot", help="robot name in config/robots or a definition YAML path")
    m.add_argument("--out", required=True, help="MCAP file to write (e.g. bags/6UPS.mcap)")
    m.add_argument("--duration", type=float, default=2.0, help="s (default 2)")
    m.add_argument("--rate", type=float, default=500.0, help="Hz (default 500)")
    m.add_argument("--trajectory", default="smooth", choices=("smooth",),
                   help="built-in motion exercising every free DOF (default smooth: at rest at both ends)")
    m.add_argument("--compression", default="zstd", choices=("zstd", "lz4", "none"), help="chunk compression")
    m.add_argument("--json", action="store_true", help="print a JSON summary")
    commands["make-bag"] = cmd_make_bag

    r = subparsers.add_parser("replay", help="replay a log offline through the library and compare the efforts")
    r.add_argument("bag", help="MCAP file")
    r.add_argument("--robot", help="robot name or definition YAML (default: the one recorded in the log)")
    r.add_argument("--model-dir", help="folder of precompiled models")
    r.add_argument("--tol", type=float, default=1e-8, help="max relative error (default 1e-8); exit 1 above")
    r.add_argument("--inputs", default="auto", choices=("auto", "state", "parts"),
                   help="platform/state or the three stamped topics (default: state if present)")
    r.add_argument("--allow-truncated", action="store_true",
                   help="read a crashed recording up to its last complete chunk")
    r.add_argument("--allow-unhashed", action="store_true",
                   help="compare a log that records no definition/values hash (the result says UNCHECKED)")
    r.add_argument("--json", action="store_true")
    commands["replay"] = cmd_replay

    p = subparsers.add_parser("plot", help="PNG of the actuator efforts over time and the platform trajectory")
    p.add_argument("bag", help="MCAP file")
    p.add_argument("--out", required=True, help="PNG file to write")
    p.add_argument("--robot", help="robot name or definition YAML (default: the one recorded in the log)")
    p.add_argument("--model-dir", help="folder of precompiled models")
    p.add_argument("--no-compute", action="store_true", help="plot the recorded efforts only (no library run)")
    p.add_argument("--allow-truncated", action="store_true",
                   help="read a crashed recording up to its last complete chunk")
    p.add_argument("--allow-unhashed", action="store_true",
                   help="compare a log that records no definition/values hash (the summary says UNCHECKED)")
    commands["plot"] = cmd_plot


def _positive(x, name):
    if not (math.isfinite(x) and x > 0):
        raise BagError(f"{name} must be a finite number > 0, got {x}")


def cmd_make_bag(args):
    _positive(args.duration, "--duration")
    _positive(args.rate, "--rate")
    t0 = time.perf_counter()
    s = make_bag(args.robot, args.out, duration=args.duration, rate=args.rate, trajectory_name=args.trajectory,
                 compression=args.compression,
                 command=command_line(args.robot, args.out, args.duration, args.rate, args.trajectory))
    if args.json:
        print(json.dumps(s))
    else:
        print(f"{s['robot']}: {s['samples']} samples x 5 topics -> {s['path']} ({s['bytes'] / 1024:.0f} KiB, "
              f"{s['compression']}) in {time.perf_counter() - t0:.1f} s; definition sha256 {s['definition_sha256']}")
    return 0


def cmd_replay(args):
    _positive(args.tol, "--tol")
    t0 = time.perf_counter()
    r = replay(args.bag, robot=args.robot, tol=args.tol, model_dir=args.model_dir, source=args.inputs,
               allow_truncated=args.allow_truncated, allow_unhashed=args.allow_unhashed)
    elapsed = time.perf_counter() - t0
    if args.json:
        actuators = {n: {"max_abs": float(r.abs_err[:, i].max()), "median_abs": float(_median(r.abs_err[:, i])),
                         "max_rel": float(r.rel_err[:, i].max()), "median_rel": float(_median(r.rel_err[:, i]))}
                     for i, n in enumerate(r.names)}
        print(json.dumps({"robot": r.robot, "bag": r.bag, "samples": r.samples, "skipped": r.skipped, "ok": r.ok,
                          "tol": r.tol, "hash_checked": r.hash_checked, "max_rel": r.max_rel,
                          "actuators": actuators}))
    else:
        print(f"{r.bag}: {r.robot}, {r.samples} samples ({r.inputs.topic}) replayed through the library in "
              f"{elapsed:.2f} s, compared with the {'expected' if r.kind == 'reference' else 'recorded'} efforts"
              + (f" ({r.skipped} input(s) without a recorded effort skipped)" if r.skipped else "")
              + ("" if r.hash_checked else "; UNCHECKED: the log records no definition/values hash"))
        print(r.table())
        print(f"{'OK' if r.ok else 'FAIL'}: max relative error {r.max_rel:.2e} {'<=' if r.ok else '>'} tol {r.tol:g}")
    return 0 if r.ok else 1


def _median(a):
    return np.median(a)


def cmd_plot(args):
    s = plot_bag(args.bag, args.out, robot=args.robot, model_dir=args.model_dir, compute=not args.no_compute,
                 allow_truncated=args.allow_truncated, allow_unhashed=args.allow_unhashed)
    extra = f", max relative error {s['max_rel']:.1e}" if s["max_rel"] is not None else ""
    unchecked = "; UNCHECKED: the log records no definition/values hash" if s["max_rel"] is not None and \
        not s["hash_checked"] else ""
    failed = s["max_rel"] is not None and not math.isfinite(s["max_rel"])
    print(f"{'FAIL: ' if failed else ''}{s['samples']} samples, {s['panels']} panels -> {s['out']}{extra}{unchecked}")
    return 1 if failed else 0      # a NaN error is a failed comparison (as in replay), never a pass
