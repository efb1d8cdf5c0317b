#!/usr/bin/env python3
"""Core benchmark: generation time, operation counts, single-state and batch evaluation.

    .venv/bin/python bench/bench_core.py [--robots 3RRR 6UPS] [--repeat 2000] [--batch 10000]
                                         [--doc docs/benchmarks.md]

Generation runs into a fresh temporary model folder (so it is really measured). Evaluation walks
the built-in smooth trajectory, so every call does a warm-started IK with real Newton steps.
Medians of many calls; the machine is shared and noisy. The NumPy/Python backend is measured in
the same run as the baseline of the compiled C evaluator. The generation and C compile seconds
come from the artifact's provenance.json; the Job 2018 column is the best τ of Table 5.7
(pkm_dynamics/generator/data/job2018_table_5_7.yaml). ``--doc`` writes the table into that
Markdown file (its section "core", see bench/benchmarks_doc.py).
"""

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks_doc import Run, table  # noqa: E402  (bench/, the script's own folder)
from pkm_dynamics import load_model  # noqa: E402
from pkm_dynamics.artifact.format import read_provenance  # noqa: E402
from pkm_dynamics.definition.load import load_definition, resolve_robot  # noqa: E402
from pkm_dynamics.generator.generate import generate_model  # noqa: E402
from pkm_dynamics.generator.job2018 import table_5_7  # noqa: E402
from pkm_dynamics.kinematics.trajectory import smooth_trajectory  # noqa: E402

ROBOTS = ["3RRR", "3RPR", "delta", "4PRRR", "6UPS"]


def single_state_us(model, traj, repeat):
    """Median µs per inverse_dynamics call over a trajectory (one state per call)."""
    n = len(traj.t)
    args = [traj.position, traj.quaternion, traj.linear_velocity, traj.angular_velocity,
            traj.linear_acceleration, traj.angular_acceleration]
    rows = [[a[k].tolist() for a in args] for k in range(n)]
    model.data.reset()
    times = []
    for k in range(repeat):
        state = rows[k % n]
        t0 = time.perf_counter()
        model.inverse_dynamics(*state)
        times.append(time.perf_counter() - t0)
    return statistics.median(times) * 1e6


def batch_rate(model, traj, n_states, runs=5):
    reps = int(np.ceil(n_states / len(traj.t)))
    args = [np.tile(a, (reps, 1))[:n_states] for a in (traj.position, traj.quaternion, traj.linear_velocity,
                                                         traj.angular_velocity, traj.linear_acceleration,
                                                         traj.angular_acceleration)]
    rates = []
    for _ in range(runs):
        model.data.reset()
        t0 = time.perf_counter()
        model.inverse_dynamics(*args)
        rates.append(n_states / (time.perf_counter() - t0))
    return statistics.median(rates)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--robots", nargs="+", default=ROBOTS)
    ap.add_argument("--repeat", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=10000)
    ap.add_argument("--doc", type=Path, help="write the table into this Markdown file's 'core' section")
    args = ap.parse_args()
    run, job2018, rows = Run(), table_5_7(), []

    print(f"{'robot':7} {'gen s':>6} {'(cc s)':>6} {'ops tau_s':>9} {'ops J':>6} {'Job 2018 best tau':>13} "
          f"{'1 state C us':>12} {'1 state Py us':>13} {'batch C /s':>11} {'batch NumPy /s':>14}")
    total_gen = 0.0
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.robots:
            definition = load_definition(resolve_robot(name))
            t0 = time.perf_counter()
            path = generate_model(definition, model_dir=tmp)
            gen = time.perf_counter() - t0
            total_gen += gen
            compile_s = read_provenance(path).get("compile_seconds", float("nan"))
            model_c = load_model(name, model_dir=tmp, generate=False, backend="auto")
            model_py = load_model(name, model_dir=tmp, generate=False, backend="python")
            ops = model_c.info["operation_counts"]
            traj = smooth_trajectory(definition, model_c.values, duration=2.0, rate=500.0)
            c_us = single_state_us(model_c, traj, args.repeat) if model_c.backend == "c" else float("nan")
            py_us = single_state_us(model_py, traj, max(200, args.repeat // 10))
            c_rate = batch_rate(model_c, traj, args.batch) if model_c.backend == "c" else float("nan")
            np_rate = batch_rate(model_py, traj, args.batch)
            seed = job2018[name].best_tau() if name in job2018 else "—"
            print(f"{name:7} {gen:6.2f} {compile_s:6.2f} "
                  f"{ops['platform_wrench']:9d} {ops['inverse_jacobian']:6d} {seed:>13} "
                  f"{c_us:12.1f} {py_us:13.1f} {c_rate:11,.0f} {np_rate:14,.0f}")
            rows.append((name, f"{gen:.1f}", f"{compile_s:.2f}", ops["platform_wrench"], ops["inverse_jacobian"], seed,
                         f"{c_us:.1f} µs", f"{py_us:.1f} µs", f"{c_rate / 1e3:.0f} k/s", f"{np_rate / 1e3:.0f} k/s",
                         f"{py_us / c_us:.1f}×"))
    print(f"all robots generated in {total_gen:.1f} s (incl. C compile)")
    print("targets: 6UPS generation <= 120 s, all <= 300 s; 6UPS single state incl. IK <= 300 us; "
          "batch >= 50,000/s (3RRR), >= 10,000/s (6UPS)")
    if args.doc:
        body = table(("robot", "generation s", "of it C compile s", "ops τ_s", "ops J",
                      "Job 2018 best τ (Table 5.7)", "1 state incl. IK, C", "1 state, NumPy module", "batch C",
                      "batch NumPy", "NumPy / C, 1 state"), rows)
        body += (f"\n\nMedians of {args.repeat} single-state calls along the built-in trajectory (each a "
                 f"warm-started IK; NumPy module: {max(200, args.repeat // 10)} calls) and of 5 batches of "
                 f"{args.batch} states; DynPar 2 models generated into a fresh folder. Operation counts: the "
                 "artifact's own functions (τ_s and J_s^qa take the IK's numeric leg inverses), weights "
                 "± 1, × 1, / 4, sin/cos/sqrt 10, assignment 1; `pkm-dynamics report` "
                 "([operation_counts.md](operation_counts.md)) counts the form Job 2018 counts.")
        cmd = "python bench/bench_core.py " + " ".join(
            ["--robots", *args.robots, "--repeat", str(args.repeat), "--batch", str(args.batch)])
        run.write(args.doc, "core", "Core: generation, operation counts, single state and batch (bench_core.py)",
                  cmd, body)


if __name__ == "__main__":
    main()
