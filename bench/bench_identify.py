"""Identification time for 60 s of 1 kHz encoder/effort data on 6UPS (median of repeats).

The log: an excitation (Fourier series, random coefficients scaled to the default bounds) with the
model's own efforts plus Coulomb and viscous friction and 1 % noise, written as a JointState bag.
Timed: `identify` from the bag (read, filter, forward kinematics, regressor, weighted least squares).
Usage: python bench/bench_identify.py [--repeats 3] [--seconds 60]
"""

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from pkm_dynamics import load_model
from pkm_dynamics.identification.excitation import Bounds, Fourier, bound_scale
from pkm_dynamics.identification.logs import write_actuator_log
from pkm_dynamics.identification.pipeline import Options, identify

EPOCH = 1_700_000_000_000_000_000


def make_log(model, path, seconds, rate=1000.0, period=10.0, harmonics=5, seed=0):
    rng = np.random.default_rng(seed)
    fourier = Fourier.from_vector(model.definition, model.values, period,
                                  rng.normal(size=2 * model.dof * (harmonics - 1)), harmonics)
    grid = np.arange(200) * period / 200
    fourier = fourier.scaled(bound_scale(fourier, Bounds(), grid))
    t = np.arange(int(seconds * rate) + 1) / rate
    r = model.inverse_dynamics(*fourier.states(t))
    qd = np.asarray(r.actuator_velocities)
    tau = np.asarray(r.actuator_efforts) + 0.5 * np.sign(qd) + 2.0 * qd
    tau += 0.01 * np.sqrt(np.mean(tau ** 2, axis=0)) * rng.normal(size=tau.shape)
    q = np.asarray(r.actuator_positions) + 1e-6 * rng.normal(size=tau.shape)
    write_actuator_log(path, model, EPOCH + np.round(t * 1e9).astype(np.int64), q, tau)
    return len(t)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=60.0)
    args = ap.parse_args()
    model = load_model("6UPS", parameters=3)
    with tempfile.TemporaryDirectory() as tmp:
        path = str(Path(tmp) / "6UPS.mcap")
        n = make_log(model, path, args.seconds)
        times = []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            result = identify(model, [path], (), Options(friction=("coulomb", "viscous")))
            times.append(time.perf_counter() - t0)
    rms = result.residuals[path][0]
    print(f"bench_identify 6UPS: {n} samples ({args.seconds:g} s at 1 kHz), {len(result.estimate.names)} parameters: "
          f"identify median {statistics.median(times):.2f} s over {args.repeats} repeats "
          f"(min {min(times):.2f} s); residual rel. RMS max {100 * rms.max():.2f} %")


if __name__ == "__main__":
    main()
