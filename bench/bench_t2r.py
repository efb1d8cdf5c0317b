"""Per-state cost of a 3T2R platform in the NumPy evaluator, and where it goes.

    python bench/bench_t2r.py [--robot test/robots/t2r/5RRRPR.yaml] [--states 300] [--repeat 3]

Walks the built-in smooth trajectory at 1 kHz (every call warm-started from the state before, as
a stream is) and prints the median and p90 in ms per state of the inverse dynamics, the M/c/g
terms, the forward dynamics and of their parts: the closed state's kinematics (runtime/
dependent_torsion.close_state: the loop closure, the legs' checks, the dependent rates), of it the
legs' loop closure for the rotation about the tool axis (kinematics/tool_axis.close_loop), and one
leg linearisation (frame residual and Jacobian); also the leg linearisations per state. The rest of
a call is the generated code and the reduction to the five coordinates. The
machine may be shared: compare the shares of one run, not absolute numbers across runs.
"""

import argparse
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from pkm_dynamics import ArtifactError, load_model
from pkm_dynamics.core.rotations import quaternion_to_matrix
from pkm_dynamics.kinematics import tool_axis
from pkm_dynamics.kinematics.trajectory import smooth_trajectory
from pkm_dynamics.runtime import dependent_torsion

ROBOT = Path(__file__).resolve().parent.parent / "test" / "robots" / "t2r" / "5RRRPR.yaml"


def median_p90(times_ns):
    ms = sorted(t / 1e6 for t in times_ns)
    return statistics.median(ms), ms[int(0.9 * (len(ms) - 1))]


def timed(call, states):
    out = []
    for s in states:
        t0 = time.perf_counter_ns()
        call(s)
        out.append(time.perf_counter_ns() - t0)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robot", default=str(ROBOT))
    ap.add_argument("--states", type=int, default=300)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")           # the NumPy fallback warning: this is its benchmark
        model = load_model(args.robot)
    if not model._dependent:
        sys.exit(f"{model.name} is not a 3T2R robot")
    tr = smooth_trajectory(model.definition, model.values, duration=args.states / 1000.0, rate=1000.0)
    states = list(zip(*(x[:args.states] for x in tr.arrays())))
    solvers = model._solvers
    counter = {"iterations": 0, "calls": 0}
    linearise = type(solvers[0])._linearise

    def counting(self, target, q):
        counter["iterations"] += 1
        return linearise(self, target, q)

    d_id, d_terms, d_fd, d_close = (model.create_data() for _ in range(4))
    tau = model.inverse_dynamics(*states[0], data=model.create_data()).actuator_efforts
    closed = {"q": d_close.q, "rot": d_close.closed_rotation}

    def close_only(s):
        rot_in = quaternion_to_matrix(s[1])
        psi0 = tool_axis.torsion_start(rot_in, closed["rot"])
        _, closed["rot"], closed["q"] = tool_axis.close_loop(solvers, s[0], rot_in, psi0, closed["q"])

    def closed_state(s):
        c = dependent_torsion.close_state(model, closed["q"], closed["rot"], np.asarray(s[0]),
                                          quaternion_to_matrix(s[1]), s[2:])
        closed["q"], closed["rot"] = c.q_legs, np.array(c.x[:9]).reshape(3, 3)

    leg_state = (solvers[0].target(model.home_position, model.closed_home_rotation), d_close.q[0])
    calls = {
        "inverse_dynamics": lambda s: model.inverse_dynamics(*s, data=d_id),
        "dynamics_terms": lambda s: model.dynamics_terms(*s[:4], data=d_terms),
        "forward_dynamics": lambda s: model.forward_dynamics(*s[:4], tau, data=d_fd),
        "  closed state (kinematics)": closed_state,
        "    of it the loop closure": close_only,
        "  one leg linearisation": lambda s: solvers[0]._linearise(*leg_state),
    }
    try:
        model.forward_dynamics(*states[0][:4], tau, data=model.create_data())
    except ArtifactError as exc:        # a version without 3T2R forward dynamics: time the rest
        print(f"forward_dynamics: not timed ({exc})")
        del calls["forward_dynamics"]
    samples = {k: [] for k in calls}
    for _ in range(args.repeat):             # interleaved: every call sees the same machine load
        for name, call in calls.items():
            samples[name] += timed(call, states)
    closure = model.create_data()
    for sv in solvers:
        sv._linearise = counting.__get__(sv)
    for s in states:
        counter["calls"] += 1
        dependent_torsion.close_state(model, closure.q, closure.closed_rotation, np.asarray(s[0]),
                                      quaternion_to_matrix(s[1]), s[2:])
    for sv in solvers:
        del sv._linearise
    print(f"robot {model.name} (3T2R, NumPy evaluator), {len(states)} states of the 1 kHz trajectory x "
          f"{args.repeat} rounds")
    for name, t in samples.items():
        med, p90 = median_p90(t)
        print(f"  {name:28s} median {med:8.3f} ms   p90 {p90:8.3f} ms")
    print(f"  leg linearisations per closed state: {counter['iterations'] / counter['calls']:.1f} "
          f"({len(solvers)} legs)")


if __name__ == "__main__":
    main()
