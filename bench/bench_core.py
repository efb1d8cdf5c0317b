#!/usr/bin/env python3
"""Core benchmark: generation time, operation counts, single-state and batch evaluation.

    .venv/bin/python bench/bench_core.py [--robots 3RRR 6UPS] [--repeat 2000] [--batch 10000]

Generation runs into a fresh temporary model folder (so it is really measured). Evaluation walks
the built-in smooth trajectory, so every call does a warm-started IK with real Newton steps.
Medians of many calls; the machine is shared and noisy. The NumPy/Python backend is measured in
the same run as the baseline of the compiled C evaluator.
"""

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from pkm_dynamics import load_model  # noqa: E402
from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.generator.generate import generate_model  # noqa: E402
from pkm_dynamics.kinematics.trajectory import smooth_trajectory  # noqa: E402

ROBOTS = ["3RRR", "3RPR", "delta", "4PRRR", "6UPS"]
SEED = {"3RPR": (684, 711, 1009), "3RRR": (955, 1103, 1288), "delta": (1905, 2072, 4634),
        "4PRRR": (1132, 1385, 2418), "6UPS": (4476, 5229, 5059)}   # ParaDyn, Abdellatif, OpenSYMORO
SEED_J_6UPS = 1060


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
    args = ap.parse_args()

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
            model_c = load_model(name, model_dir=tmp, generate=False, backend="auto")
            model_py = load_model(name, model_dir=tmp, generate=False, backend="python")
            info = model_c.info
            ops = info["operation_counts"]
            traj = smooth_trajectory(definition, model_c.values, duration=2.0, rate=500.0)
            c_us = single_state_us(model_c, traj, args.repeat) if model_c.backend == "c" else float("nan")
            py_us = single_state_us(model_py, traj, max(200, args.repeat // 10))
            c_rate = batch_rate(model_c, traj, args.batch) if model_c.backend == "c" else float("nan")
            np_rate = batch_rate(model_py, traj, args.batch)
            seed = min(SEED.get(name, (float("nan"),)))
            print(f"{name:7} {gen:6.2f} {info.get('compile_seconds', float('nan')):6.2f} "
                  f"{ops['platform_wrench']:9d} {ops['inverse_jacobian']:6d} {seed:13} "
                  f"{c_us:12.1f} {py_us:13.1f} {c_rate:11,.0f} {np_rate:14,.0f}")
            del path
    print(f"all robots generated in {total_gen:.1f} s (incl. C compile); Job 2018's 6UPS J: {SEED_J_6UPS} ops")
    print("targets: 6UPS generation <= 120 s, all <= 300 s; 6UPS single state incl. IK <= 300 us; "
          "batch >= 50,000/s (3RRR), >= 10,000/s (6UPS)")


if __name__ == "__main__":
    main()
