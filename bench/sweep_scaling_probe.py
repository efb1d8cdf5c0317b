"""Where the 2-worker sweep loses its efficiency (docs/scaling.md): the same chunk of designs
evaluated (1) alone in this process, (2) by two plain processes at once (no Dask: do the cores
scale?), (3) as one task per worker of a 2-worker LocalCluster, timed inside the task (wall and
the task thread's CPU).

    .venv/bin/python bench/sweep_scaling_probe.py [--designs 2000]
"""
import argparse
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_sweep import random_designs  # noqa: E402
from pkm_dynamics import load_model  # noqa: E402
from pkm_dynamics.sweep import evaluate as sweep
from pkm_dynamics.cli.sweep import close_client, open_client  # noqa: E402
from pkm_dynamics.kinematics.trajectory import smooth_trajectory  # noqa: E402


def setup(n_designs):
    model = load_model('3RRR')
    tr = smooth_trajectory(model.definition, model.values, duration=2.0, rate=500.0)
    return model, tr, sweep.design_table(random_designs(model, n_designs)), sweep.metric_table(None)


def timed_chunk(model, table, trajectory, metrics):
    """(wall s, thread CPU s, minor page faults of the thread) of evaluate_chunk."""
    import resource
    f0 = resource.getrusage(resource.RUSAGE_THREAD).ru_minflt
    t0, c0 = time.perf_counter(), time.thread_time()
    sweep.evaluate_chunk(model, table, trajectory, metrics)
    return (time.perf_counter() - t0, time.thread_time() - c0,
            resource.getrusage(resource.RUSAGE_THREAD).ru_minflt - f0)


def timed_remote_chunk(package, table, trajectory, metrics, keep_heap):
    """timed_chunk on a worker, after sweep.keep_heap_memory() as evaluate_chunk_remote does it
    (``keep_heap``) or under the Nanny's malloc settings as they are."""
    if keep_heap:
        sweep.keep_heap_memory()
    return timed_chunk(sweep.package_model_load(package), table, sweep._owned_arrays(trajectory), metrics)


def alone(n_designs):
    model, tr, designs, metrics = setup(n_designs)
    timed_chunk(model, designs.iloc[:50], tr, metrics)               # warm-up
    wall, cpu, faults = timed_chunk(model, designs, tr, metrics)
    n = len(designs) * len(tr.t)
    return n / wall, n / cpu, faults


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--designs', type=int, default=2000)
    ap.add_argument('--child', action='store_true', help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child:
        print('%.0f %.0f %d' % alone(a.designs))
        return
    wall, cpu, faults = alone(a.designs)
    print(f'3RRR, {a.designs} designs x 1001 states per chunk')
    print(f'  alone, this process:            {wall:12,.0f} states/s  ({cpu:,.0f} per thread-CPU s; '
          f'{faults} minor page faults)')
    cmd = [sys.executable, os.path.abspath(__file__), '--child', '--designs', str(a.designs)]
    children = [subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True) for _ in range(2)]
    rates = [float(p.communicate()[0].split()[0]) for p in children]
    print(f'  two plain processes at once:    {sum(rates):12,.0f} states/s  (each {rates[0]:,.0f}, '
          f'{rates[1]:,.0f}; {sum(rates) / (2 * wall):.0%} of 2x alone)')
    model, tr, designs, metrics = setup(a.designs)
    client, cluster = open_client(2, None)
    try:
        package = client.scatter(sweep.package_model(model), broadcast=True)
        half = len(designs) // 2
        for keep_heap in (False, True):     # the second run of each worker keeps its heap
            t0 = time.perf_counter()
            futures = [client.submit(timed_remote_chunk, package, designs.iloc[s], tr, metrics, keep_heap,
                                     pure=False)
                       for s in (slice(0, half), slice(half, None))]
            inside = client.gather(futures)
            total = len(designs) * len(tr.t) / (time.perf_counter() - t0)
            per_task = [half * len(tr.t) / w for w, _, _ in inside]
            per_cpu = [half * len(tr.t) / c for _, c, _ in inside]
            print(f'  2 Dask workers, 1 task each{", heap kept" if keep_heap else ""}: {total:12,.0f} '
                  f'states/s  (in the tasks: {per_task[0]:,.0f}, {per_task[1]:,.0f}; per thread-CPU s '
                  f'{per_cpu[0]:,.0f}, {per_cpu[1]:,.0f}: {sum(per_cpu) / (2 * cpu):.0%} of alone; minor '
                  f'page faults {", ".join(str(f) for _, _, f in inside)})')
    finally:
        close_client(client, cluster)


if __name__ == '__main__':
    main()
