"""Per-state cost of the Python API: inverse_dynamics vs the lean inverse_dynamics_into (same run).

    python bench/bench_runtime.py [--robot 6UPS] [--states 2000] [--repeat 5] [--backend c]

Walks the built-in smooth trajectory (so every call does a warm-started IK), timing each call
with perf_counter_ns; prints the median and p90 in µs per state of both entry points and their
ratio. The machine may be shared: compare the ratio of one run, not absolute numbers across runs.
"""

import argparse
import statistics
import time

import numpy as np

from pkm_dynamics import load_model
from pkm_dynamics.kinematics.trajectory import smooth_trajectory


def states_of(model, n, rate=1000.0):
    tr = smooth_trajectory(model.definition, model.values, duration=n / rate, rate=rate)
    rows = np.concatenate([tr.position, tr.quaternion, tr.linear_velocity, tr.angular_velocity,
                           tr.linear_acceleration, tr.angular_acceleration], axis=1)[:n]
    cuts = ((0, 3), (3, 7), (7, 10), (10, 13), (13, 16), (16, 19))
    return [tuple(r[a:b].tolist() for a, b in cuts) for r in rows]


def time_calls(call, states):
    times = []
    clock = time.perf_counter_ns
    for s in states:
        t0 = clock()
        call(s)
        times.append(clock() - t0)
    return times


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default="6UPS")
    ap.add_argument("--states", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--backend", default="c", choices=("c", "python", "auto"))
    args = ap.parse_args()
    model = load_model(args.robot, backend=args.backend)
    states = states_of(model, args.states)
    d_api, d_into = model.create_data(), model.create_data()
    out = np.empty(model.out_size)
    calls = {
        "inverse_dynamics": lambda s: model.inverse_dynamics(*s, data=d_api),
        "inverse_dynamics_into": lambda s: model.inverse_dynamics_into(d_into, out, *s),
    }
    samples = {k: [] for k in calls}
    for _ in range(args.repeat):          # interleaved, so both see the same machine load
        for name, call in calls.items():
            samples[name] += time_calls(call, states)
    print(f"robot {model.name}, backend {model.backend}, {args.states} states x {args.repeat} rounds")
    med = {}
    for name, t in samples.items():
        med[name] = statistics.median(t) / 1e3
        p90 = sorted(t)[int(0.9 * len(t))] / 1e3
        print(f"  {name:24s} median {med[name]:7.2f} µs   p90 {p90:7.2f} µs")
    print(f"  ratio inverse_dynamics / inverse_dynamics_into: "
          f"{med['inverse_dynamics'] / med['inverse_dynamics_into']:.2f}")


if __name__ == "__main__":
    main()
