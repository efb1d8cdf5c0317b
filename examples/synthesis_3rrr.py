#!/usr/bin/env python3
"""Dimensional synthesis of the planar 3-RRR: the link lengths l1, l2 and the base and platform
radii rb, rp (constants of config/robots/3RRR.yaml) that minimise the peak actuator torque on a
task trajectory of a vertically mounted machine (gravity in the plane of motion), subject to
feasibility (IK along the whole path, no singularity), κ₁(J_s^qa) ≤ 100 and the actuator speeds
within the drives' limit (1.5 rad/s). A coarse sweep, then a local refinement with
scipy.optimize (COBYLA) on top of evaluate_designs,
then a heat map (l1 × l2 at the optimal radii). See docs/dimensional_synthesis.md.

    .venv/bin/python examples/synthesis_3rrr.py [--out docs/synthesis_3rrr_map.png] [--workers 2]

The links are aluminium tubes of 3 kg/m (the definition's link model): per design, the mass, CoM
and transverse inertia of each link follow its length (design columns links[i].mass, com_x,
inertia_yy, inertia_zz), so shorter links are lighter.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from pkm_dynamics import load_model  # noqa: E402
from pkm_dynamics.sweep.evaluate import evaluate_designs  # noqa: E402
from pkm_dynamics.kinematics.trajectory import smooth_trajectory  # noqa: E402

LINEAR_DENSITY = 3.0          # kg/m, the definition's aluminium tubes
MAX_KAPPA = 100.0
MAX_SPEED = 1.5               # rad/s, the drives' speed limit (shorter links need faster joints)
# the base joints sit on a circle of at least 0.45 m (around a fixture), the platform carries a tool plate
# of 0.10 .. 0.25 m radius
BOUNDS = {"l1": (0.15, 0.60), "l2": (0.15, 0.60), "rb": (0.45, 0.80), "rp": (0.10, 0.25)}
GRAVITY = {"gravity_x": 0.0, "gravity_y": -9.81, "gravity_z": 0.0}    # mounted vertically: gravity in the plane
PENALTY = 1e3                 # N·m: objective of a design that violates a constraint


def with_link_bodies(designs):
    """Design columns of the link bodies of slender tubes of the designs' lengths."""
    out = designs.copy()
    for k, v in GRAVITY.items():
        out[k] = v
    for i, length in enumerate(("l1", "l2")):
        m = LINEAR_DENSITY * out[length]
        out[f"links[{i}].mass"] = m
        out[f"links[{i}].com_x"] = out[length] / 2
        out[f"links[{i}].inertia_yy"] = m * out[length] ** 2 / 12
        out[f"links[{i}].inertia_zz"] = m * out[length] ** 2 / 12
    return out


def peak_torque(results, names):
    return results[[f"peak_effort_{a}" for a in names]].max(axis=1)


def admissible(results):
    speed = results[[c for c in results.columns if c.startswith("peak_velocity_")]].max(axis=1)
    return results["feasible"] & (results["max_condition"] <= MAX_KAPPA) & (speed <= MAX_SPEED)


def coarse_sweep(model, task, client, n=6):
    axes = [np.linspace(*BOUNDS[k], n) for k in BOUNDS]
    mesh = np.meshgrid(*axes, indexing="ij")
    designs = pd.DataFrame({k: m.ravel() for k, m in zip(BOUNDS, mesh)})
    res = evaluate_designs(model, with_link_bodies(designs), task, client=client)
    res["peak_torque"] = peak_torque(res, model.actuator_names)
    return res


def refine(model, task, start):
    """COBYLA (derivative-free, bounds and inequality constraints) from the best sweep design."""
    from scipy.optimize import minimize

    keys = list(BOUNDS)
    cache = {}

    def evaluate(x):     # one evaluate_designs row per point; objective and constraints share it
        key = tuple(float(v) for v in x)
        if key not in cache:
            r = evaluate_designs(model, with_link_bodies(pd.DataFrame([dict(zip(keys, key))])), task, progress=False)
            row = r.iloc[0]
            cache[key] = None if not row["feasible"] else (
                float(peak_torque(r, model.actuator_names).iloc[0]), row["max_condition"],
                max(row[f"peak_velocity_{a}"] for a in model.actuator_names))
        return cache[key]

    def objective(x):
        e = evaluate(x)
        return PENALTY if e is None else e[0]

    def margin(k, limit):       # >= 0 when admissible; an infeasible design violates every constraint
        return lambda x: -1.0 if evaluate(x) is None else 1.0 - evaluate(x)[k] / limit

    opt = minimize(objective, start, method="COBYLA", bounds=[BOUNDS[k] for k in keys],
                   constraints=[{"type": "ineq", "fun": margin(1, MAX_KAPPA)}, {"type": "ineq", "fun": margin(2, MAX_SPEED)}],
                   options={"rhobeg": 0.02, "maxiter": 400, "tol": 1e-6})
    return dict(zip(keys, opt.x)), opt.fun, len(cache), opt.message


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/synthesis_3rrr_map.png", help="heat map PNG")
    ap.add_argument("--workers", type=int, default=1, help="Dask workers for the sweeps (1: serial)")
    a = ap.parse_args()
    model = load_model("3RRR")
    # the task: the built-in smooth motion at 3x amplitude (6 cm, 15 deg), 2 s at 250 Hz
    task = smooth_trajectory(model.definition, model.values, duration=2.0, rate=250.0, amplitude_scale=3.0)
    client = cluster = None
    if a.workers > 1:
        from pkm_dynamics.cli.sweep import close_client, open_client

        client, cluster = open_client(a.workers, None)
    try:
        t0 = time.perf_counter()
        sweep = coarse_sweep(model, task, client)
        t_sweep = time.perf_counter() - t0
        ok = sweep[admissible(sweep)]
        best = ok.loc[ok["peak_torque"].idxmin()]
        print(f"coarse sweep: {len(sweep)} designs x {len(task)} states in {t_sweep:.1f} s; {int(sweep['feasible'].sum())} "
              f"feasible, {len(ok)} admissible (kappa <= {MAX_KAPPA:g}, speed <= {MAX_SPEED:g} rad/s)")
        print("  best: " + ", ".join(f"{k} = {best[k]:.4f}" for k in BOUNDS) + f", peak torque {best['peak_torque']:.4f} N·m")
        nominal = evaluate_designs(model, with_link_bodies(pd.DataFrame([model.values.constants])), task, progress=False)
        print(f"  the definition's dimensioning: peak torque {peak_torque(nominal, model.actuator_names)[0]:.4f} N·m, "
              f"kappa {nominal['max_condition'][0]:.1f}")
        t0 = time.perf_counter()
        x, fun, calls, message = refine(model, task, [best[k] for k in BOUNDS])
        print(f"refined (COBYLA, {calls} designs, {time.perf_counter() - t0:.1f} s, {message.rstrip('.')}): "
              + ", ".join(f"{k} = {v:.4f}" for k, v in x.items()) + f", peak torque {fun:.4f} N·m")
        final = evaluate_designs(model, with_link_bodies(pd.DataFrame([x])), task, progress=False).iloc[0]
        speed = max(final[f"peak_velocity_{n}"] for n in model.actuator_names)
        print(f"  check: feasible {final['feasible']}, kappa {final['max_condition']:.2f}, peak speed {speed:.4f} rad/s, "
              f"energy {final['energy']:.4f} J")
        heat_map(model, task, x, client, a.out)
    finally:
        if client is not None:
            close_client(client, cluster)


def heat_map(model, task, x, client, out, n=25):
    from pkm_dynamics.cli.sweep import plot_sweep

    l1, l2 = np.meshgrid(np.linspace(*BOUNDS["l1"], n), np.linspace(*BOUNDS["l2"], n), indexing="ij")
    designs = pd.DataFrame({"l1": l1.ravel(), "l2": l2.ravel(), "rb": x["rb"], "rp": x["rp"]})
    res = evaluate_designs(model, with_link_bodies(designs), task, client=client, progress=False)
    res["peak_torque"] = peak_torque(res, model.actuator_names)
    res["feasible"] = admissible(res)          # a violated constraint is marked like an infeasible design
    plot_sweep(res, "l1", "l2", "peak_torque", out, mark=(x["l1"], x["l2"], "optimum"),
               title=f"3-RRR peak actuator torque [N·m] at rb = {x['rb']:.3f} m, rp = {x['rp']:.3f} m\n"
                     f"x: infeasible, kappa > {MAX_KAPPA:g} or speed > {MAX_SPEED:g} rad/s")
    print(f"heat map: {len(res)} designs, {int(res['feasible'].sum())} admissible -> {out}")


if __name__ == "__main__":
    main()
