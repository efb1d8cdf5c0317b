#!/usr/bin/env python3
"""Sweep benchmark: state evaluations per second serial vs. a 2-worker Dask LocalCluster (one run),
the per-design overhead and where it goes, and the peak memory.

    .venv/bin/python bench/bench_sweep.py [--robot 3RRR] [--designs 1500] [--duration 2] [--rate 500]
                                          [--workers 2] [--repeat 3]

Designs: random dimensionings of every constant within ±5 % of the definition's values (all
feasible for the five robots), on the built-in smooth trajectory (2 s at 500 Hz = 1001 states per
design). ``--repeat`` rounds each time one serial run and then one cluster run of the same designs
(the cluster is started and warmed, model installed on every worker, before the first round);
rates are the medians over the rounds. The machine is shared: the parallel efficiency of a round
(rate_N / (N · rate_1), two runs seconds apart) is the stable figure, reported per round and as
their median.
"""

import argparse
import os
import resource
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from pkm_dynamics import load_model  # noqa: E402
from pkm_dynamics.cli.sweep import close_client, open_client  # noqa: E402
from pkm_dynamics.sweep.evaluate import (STANDARD_METRICS, metric_values, path_results,  # noqa: E402
                                         design_model, evaluate_designs, parse_column)
from pkm_dynamics.kinematics.trajectory import smooth_trajectory  # noqa: E402


def random_designs(model, n, spread=0.05, seed=0):
    rng = np.random.default_rng(seed)
    return pd.DataFrame({k: v * rng.uniform(1 - spread, 1 + spread, n) for k, v in model.values.constants.items()})


def median_time(fn, repeat, cpu=None):
    """Median wall time of ``fn()``; ``cpu`` (a list) receives the median CPU time of this process."""
    times, cpus = [], []
    for _ in range(repeat):
        c0, t0 = time.process_time(), time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    if cpu is not None:
        cpu.append(statistics.median(cpus))
    return statistics.median(times)


def overhead_breakdown(model, designs, tr, n=200):
    """Median µs per design of each step of one design's evaluation, as evaluate_chunk does it (the
    trajectory prepared once, Model.prepare_batch)."""
    columns = [parse_column(model, c) for c in designs.columns]
    rows = list(designs.head(n).itertuples(index=False, name=None))
    states = model.prepare_batch(*tr.arrays())
    steps = {"definition.values (in with_values)": [], "Model construction (with_values, rest: home IK, solvers)": [],
             "batch call on the prepared trajectory (C + result)": [], "  of which the C evaluator": [],
             "metrics (standard set)": []}
    for row in rows:
        t0 = time.perf_counter()
        model.definition.values(constants=dict(zip(designs.columns, row)))
        t1 = time.perf_counter()
        m = design_model(model, columns, row)
        t2 = time.perf_counter()
        r = m.inverse_dynamics_prepared(states, m.create_data())
        t3 = time.perf_counter()
        metric_values(STANDARD_METRICS, path_results(m, tr, r))
        t4 = time.perf_counter()
        m._native.evaluate_batch(np.concatenate([states.rotation.reshape(-1, 9)] + list(states.motion), axis=1),
                                 states.position, m.create_data().q)        # bench only: the bare C call
        t5 = time.perf_counter()
        for key, dt in zip(steps, (t1 - t0, (t2 - t1) - (t1 - t0), t3 - t2, t5 - t4, t4 - t3)):
            steps[key].append(dt)
    return {k: statistics.median(v) * 1e6 for k, v in steps.items()}


def alternating_rounds(model, designs, tr, client, a):
    """``a.repeat`` rounds of one serial run then one cluster run, so that each efficiency compares
    two runs a few seconds apart on this shared machine: [{serial, serial_cpu, parallel,
    client_cpu}], the last cluster result, the workers' CPU times before the first round."""
    parallel_res, rounds = {}, []
    cpu0 = client.run(time.process_time)
    for _ in range(a.repeat):
        serial_cpu, client_cpu = [], []
        serial = median_time(lambda: evaluate_designs(model, designs, tr, chunk_size=a.chunk_size,
                                                      progress=False), 1, serial_cpu)

        def run():
            parallel_res["r"] = evaluate_designs(model, designs, tr, client=client, chunk_size=a.chunk_size,
                                                 progress=False)
        parallel = median_time(run, 1, client_cpu)
        rounds.append(dict(serial=serial, serial_cpu=serial_cpu[0], parallel=parallel, client_cpu=client_cpu[0]))
    return rounds, parallel_res, cpu0


def peak_rss_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="3RRR")
    ap.add_argument("--designs", type=int, default=1500)
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--chunk-size", type=int, default=None,
                    help="designs per chunk (default: evaluate_designs' own, 64 serial, equal chunks of <= 128 on the cluster)")
    a = ap.parse_args()

    load0 = os.getloadavg()[0]
    model = load_model(a.robot)
    tr = smooth_trajectory(model.definition, model.values, duration=a.duration, rate=a.rate)
    designs = random_designs(model, a.designs)
    n_states = len(tr) * len(designs)
    print(f"{a.robot}: {len(designs)} designs x {len(tr)} states = {n_states:,} state evaluations per run, "
          f"backend {model.backend}, chunk size {a.chunk_size or 'default'}, median of {a.repeat} runs")

    bare = median_time(lambda: model.inverse_dynamics(*tr.arrays(), data=model.create_data()), 20)
    print(f"  one batch call, no per-design work:  {len(tr) / bare:12,.0f} states/s  ({bare * 1e3:.2f} ms per "
          "trajectory)")
    serial_res = evaluate_designs(model, designs.head(50), tr, progress=False)          # warm-up
    client, cluster = open_client(a.workers, None)
    try:
        evaluate_designs(model, designs.head(4 * a.workers), tr, client=client, chunk_size=1, progress=False)
        rounds, parallel_res, cpu0 = alternating_rounds(model, designs, tr, client, a)
        worker_cpu = sum(client.run(time.process_time).values()) - sum(cpu0.values())
        worker_peak = client.run(peak_rss_mib)
    finally:
        close_client(client, cluster)
    serial, serial_cpu = (statistics.median(r[k] for r in rounds) for k in ("serial", "serial_cpu"))
    par, client_cpu = (statistics.median(r[k] for r in rounds) for k in ("parallel", "client_cpu"))
    effs = [r["serial"] / (a.workers * r["parallel"]) for r in rounds]
    rate1, rate_n = n_states / serial, n_states / par
    print(f"  serial (1 process):                  {rate1:12,.0f} states/s  ({serial * 1e3 / len(designs):.2f} ms "
          f"per design; {n_states / serial_cpu:,.0f} states per CPU second)")
    print("  per-design cost, median µs:")
    for k, v in overhead_breakdown(model, designs, tr).items():
        print(f"    {k:<58} {v:8.0f}")
    same = parallel_res["r"].equals(evaluate_designs(model, designs, tr, chunk_size=a.chunk_size, progress=False))
    print(f"  {a.workers} workers (LocalCluster):          {rate_n:12,.0f} states/s  ({par * 1e3 / len(designs):.2f} ms "
          f"per design; {n_states * a.repeat / worker_cpu:,.0f} states per worker CPU second)")
    print(f"  parallel efficiency 1 -> {a.workers}:          {statistics.median(effs):12.0%}   (median of the rounds "
          f"{', '.join(f'{e:.0%}' for e in effs)}; speed-up {rate_n / rate1:.2f}x of the median rates; results "
          f"identical to serial: {same})")
    print(f"  CPU efficiency, workers vs serial:   {n_states * a.repeat / worker_cpu / (n_states / serial_cpu):12.0%}   "
          f"(states per CPU second; the client and scheduler used {client_cpu:.3f} CPU s per run)")
    peak_client = peak_rss_mib()
    print("  load average (1 min) at start and end: " + " / ".join(f"{x:.2f}" for x in (load0, os.getloadavg()[0]))
          + " (other processes on the 2 cores make every figure here lower and noisier)")
    print(f"  peak memory: client {peak_client:.0f} MiB, workers "
          + ", ".join(f"{v:.0f}" for v in worker_peak.values()) + " MiB")
    print(f"  feasible designs: {int(serial_res['feasible'].sum())} of 50 checked")


if __name__ == "__main__":
    main()
