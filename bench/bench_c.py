#!/usr/bin/env python3
"""The exported C library against a C++ Pinocchio pipeline.

    .venv/bin/python bench/bench_c.py [--robots 6UPS 3RRR] [--passes 5] [--batch 20000] [--skip-peer]
                                      [--doc docs/benchmarks.md]

Per robot: `pkm-dynamics export ROBOT --lang c`, built with -O3 -fno-math-errno (the CMake Release
flags). Single state: every call timed on its own along the built-in trajectory at 1 kHz (so each
call does a warm-started IK with real Newton steps), median over all passes. Batch: one thread per
core, each with its own workspace, whole chunks of the stream, each chunk warm-started from home.
Peer in the same run: bench/pinocchio_peer (C++ -O3, Pinocchio from the `pin` wheel), same states;
its efforts must agree with ours to 1e-10 (checked here). The machine is shared: medians, and
ratios from the same run are the figures to quote. ``--doc`` writes the table into that Markdown
file (its section "c", see bench/benchmarks_doc.py).

Honest per-call cost: the weighted operations (± 1, × 1, / 4, sin/cos/sqrt 10) one call executes:
the generated functions (model.json operation counts) times how often they run — leg_ik once per
Newton evaluation (counted by the library) — plus the fixed kernel (Newton updates, the leg
inverses (adjugate) and the J_s^qa Gauss–Jordan inverse, the condition checks, the branch
signature of every leg solution, τ_a = J⁻ᵀ τ_s). Each leg's B⁻¹ is formed once per call (the
condition check after Newton) and passed to the generated τ_s and J_s^qa code, which therefore
holds no leg inverse of its own.
"""

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from benchmarks_doc import Run, table  # noqa: E402  (bench/, the script's own folder)
from pkm_dynamics import load_model  # noqa: E402
from pkm_dynamics.export import export  # noqa: E402
from pkm_dynamics.kinematics.chain import row_transform  # noqa: E402
from pkm_dynamics.kinematics.trajectory import smooth_trajectory  # noqa: E402

AXES = ("x", "y", "z", "rx", "ry", "rz")
PEER_TOLERANCE = 1e-10


def states_text(model, duration, rate=1000.0):
    tr = smooth_trajectory(model.definition, model.values, duration=duration, rate=rate)
    rows = np.column_stack([tr.position, tr.quaternion, tr.linear_velocity, tr.angular_velocity,
                            tr.linear_acceleration, tr.angular_acceleration])
    return f"{len(rows)}\n" + "".join(" ".join(f"{x:.17g}" for x in r) + "\n" for r in rows), len(rows)


def build_ours(robot, tmp):
    out = export(robot, "c", tmp / f"export_{robot}")
    p = f"pkm_{robot}"
    driver = tmp / f"driver_{robot}.c"
    driver.write_text((HERE / "bench_c_driver.c").read_text().replace("pkm_X", p).replace("PKM_X", p.upper()))
    exe = tmp / f"driver_{robot}"
    subprocess.run(["gcc", "-std=c99", "-O3", "-fno-math-errno", "-I", str(out / "include"), str(driver),
                    str(out / "src" / f"{p}.c"), "-lm", "-lpthread", "-o", str(exe)], check=True)
    return exe


def peer_robot_text(model):
    """The numbers of one dimensioning as bench/pinocchio_peer reads them (see read_robot there)."""
    import pinocchio as pin   # the peer's own library, only for this benchmark

    def mdh_transform(row):       # the row's constant offset (joint variable 0), as an SE3
        return pin.SE3(*row_transform(row, 0.0))

    d, v = model.definition, model.values
    n = d.n_leg_joints
    cols = [AXES.index(c) for c in d.platform_dof]
    trows = [c for c in cols if c < 3]

    def nums(a):
        return " ".join(f"{float(x):.17g}" for x in np.ravel(a))

    lines = [f"{len(v.legs)} {n} {d.dof}", " ".join(map(str, cols)), f"{len(trows)} " + " ".join(map(str, trows)),
             nums(v.gravity), f"{v.platform.mass!r} {nums(v.platform.com)} {nums(v.platform.inertia)}"]
    for leg, q_home in zip(v.legs, model.create_data().q):
        lines.append(f"{leg.active_joint - 1} {nums(leg.coupling)} {nums(q_home)}")
        for j in range(n):
            t = mdh_transform(v.chain[j])
            if j == 0:
                t = pin.SE3(leg.base_rotation, leg.base_position) * t
            body = v.links[j]
            lines.append(f"{0 if v.chain[j]['type'] == 'R' else 1} {nums(t.rotation)} {nums(t.translation)} "
                         f"{body.mass!r} {nums(body.com)} {nums(body.inertia)}")
        t = mdh_transform(v.chain[n])
        lines.append(f"{nums(t.rotation)} {nums(t.translation)}")
    return "\n".join(lines) + "\n"


def gauss_jordan_ops(n):
    """Weighted ops of the kernel's inverse of an n×n matrix (adjugate for 2×2/3×3, else Gauss–Jordan)."""
    if n == 2:
        return 3 + 2 + 4 + 4
    if n == 3:
        return 9 * 3 + 5 + 4 + 9
    return n * (4 + 2 * n + 4 * n * (n - 1))


def branch_signature_ops(model):
    """Weighted operations of c_kernel's pkm_core_branch_signature for one leg solution: det B, then
    the MDH frames up to the last universal pair (cos/sin of the constant angles come from G_TRIG;
    the joint angle's cos/sin are computed, except after the last pair)."""
    nt = model.definition.n_leg_joints
    pairs = model._solvers[0].pairs
    ops = 3 if nt == 2 else 17                                        # det B
    last = max(pairs) + 1 if pairs else -1
    for j in range(last + 1):
        ops += 6 + 45 + 6 + 6 + 2 + 6                                 # b, Rz(γ)Rx(α), d, θ/r, z·r
        if j > 0 and (j - 1) in pairs:
            ops += 17                                                 # (z_k × (x_K − o)) · z_k+1
        if j < last:
            ops += 20 + 18                                            # cos/sin θ, Rz(θ)
    return ops


def executed_ops(model, evaluations_per_call):
    """Weighted operations one inverse-dynamics call executes (generated code + kernel)."""
    oc = model.info["operation_counts"]
    n, nt, legs = model.dof, model.definition.n_leg_joints, len(model.definition.legs)
    per_eval = oc["leg_ik"] + 21 + 5 * nt * nt + 2 * nt + 10          # leg_ik, residual, B, |e|
    per_step = gauss_jordan_ops(nt) + 2 * nt * nt + 4 * nt + 14         # B⁻¹, Δq, |Δq|, update
    # target, B⁻¹ once more at the solution (for κ(B) and for the generated τ_s and J), κ(B), branch signature
    per_leg = 18 + gauss_jordan_ops(nt) + 2 * nt * nt + 1 + branch_signature_ops(model)
    once = oc["platform_wrench"] + oc["inverse_jacobian"] + gauss_jordan_ops(n) + 2 * n * n + 1 + 2 * n * n
    steps = max(0.0, evaluations_per_call - legs)
    return once + legs * per_leg + evaluations_per_call * per_eval + steps * per_step


def run(cmd, stdin):
    return subprocess.run(cmd, input=stdin, capture_output=True, text=True, check=True, timeout=1800).stdout


def bench_robot(robot, tmp, args, peer_exe):
    model = load_model(robot)
    exe = build_ours(robot, tmp)
    text, n_states = states_text(model, 2.0)
    out = run([str(exe), "single", str(args.passes)], text).splitlines()
    ours = np.array([[float(x) for x in line.split()] for line in out[:-1]])
    _, median_ns, mean_ns, evals = out[-1].split()
    batch_text, _ = states_text(model, args.batch / 1000.0)
    threads = os.cpu_count() or 1
    batch = run([str(exe), "batch", str(threads), "1000", "3"], batch_text).split()
    rate, per_cpu_s = float(batch[1]), float(batch[3])
    row = {"robot": robot, "ours_ns": float(median_ns), "ours_mean_ns": float(mean_ns), "ik_evals": float(evals),
           "batch_per_s": rate, "batch_per_cpu_s": per_cpu_s, "threads": threads, "ops_tau_s": model.info["operation_counts"]["platform_wrench"],
           "ops_J": model.info["operation_counts"]["inverse_jacobian"],
           "ops_call": executed_ops(model, float(evals)), "states": n_states}
    if peer_exe:
        peer_out = run([str(peer_exe), str(args.passes)], peer_robot_text(model) + text).splitlines()
        theirs = np.array([[float(x) for x in line.split()] for line in peer_out[:-1]])
        diff = float(np.max(np.abs(theirs - ours)) / max(1.0, float(np.max(np.abs(ours)))))
        if not diff <= PEER_TOLERANCE:
            raise SystemExit(f"{robot}: the Pinocchio peer and the C library differ by {diff:.3g} (> {PEER_TOLERANCE})")
        row.update(peer_ns=float(peer_out[-1].split()[1]), peer_mean_ns=float(peer_out[-1].split()[2]), diff=diff)
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=["6UPS", "3RRR"])
    ap.add_argument("--passes", type=int, default=5, help="passes over the 2 s, 1 kHz trajectory (single state)")
    ap.add_argument("--batch", type=int, default=20000, help="states of the batch stream")
    ap.add_argument("--skip-peer", action="store_true", help="do not build/run the Pinocchio peer")
    ap.add_argument("--doc", type=Path, help="write the table into this Markdown file's 'c' section")
    args = ap.parse_args()
    run = Run()
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        peer = None
        if not args.skip_peer:
            peer = tmp / "peer"
            subprocess.run([str(HERE / "pinocchio_peer" / "build.sh"), str(peer), sys.executable], check=True)
        rows = [bench_robot(r, tmp, args, peer) for r in args.robots]
    print(f"\n{'robot':>6} {'ours ns (median/mean)':>22} {'IK evals':>8} {'batch/s wall':>13} {'per CPU-s':>11} "
          f"{'ops tau_s':>9} "
          f"{'ops J':>6} {'ops/call':>8} {'peer ns (median/mean)':>22} {'peer/ours':>9} {'|diff|':>8}")
    for r in rows:
        peer = (f"{r['peer_ns']:>10.0f} / {r['peer_mean_ns']:<9.0f} {r['peer_ns'] / r['ours_ns']:>9.2f} "
                f"{r['diff']:>8.1e}") if "peer_ns" in r else "(peer skipped)"
        print(f"{r['robot']:>6} {r['ours_ns']:>10.0f} / {r['ours_mean_ns']:<9.0f} {r['ik_evals']:>8.2f} "
              f"{r['batch_per_s']:>13,.0f} {r['batch_per_cpu_s']:>11,.0f} {r['ops_tau_s']:>9} {r['ops_J']:>6} {r['ops_call']:>8.0f} {peer}")
    print(f"(single state: {rows[0]['states']} states x {args.passes} passes, each call timed; batch: "
          f"{rows[0]['threads']} threads, one workspace each, chunks of 1000 warm-started from home; per CPU-s = "
          "states per CPU-second of one thread, i.e. one unshared core)")
    if args.doc:
        write_doc(run, args, rows)


def write_doc(run, args, rows):
    def peer(r, key):
        return f"{r[key] / 1e3:.2f} µs" if key in r else "skipped"

    cells = [(r["robot"], f"{r['ours_ns'] / 1e3:.2f} µs", peer(r, "peer_ns"),
              f"{r['peer_ns'] / r['ours_ns']:.1f}×" if "peer_ns" in r else "—",
              f"{r['diff']:.1e}" if "diff" in r else "—",
              f"{r['batch_per_s'] / 1e3:.0f} k/s", f"{r['batch_per_cpu_s'] / 1e3:.0f} k/s",
              f"{r['ops_tau_s']} / {r['ops_J']} / {r['ops_call']:.0f} ({r['ik_evals']:.1f} leg-IK evaluations)")
             for r in rows]
    body = table(("robot", "C library, median", "Pinocchio peer, median", "peer / ours", "max rel. difference",
                  f"batch, {rows[0]['threads']} threads (wall)", "per CPU-second of one thread",
                  "weighted ops τ_s / J / one call"), cells)
    body += (f"\n\nSingle state: each of {rows[0]['states']} states × {args.passes} passes along the 1 kHz trajectory "
             "timed on its own (warm-started IK). Peer: bench/pinocchio_peer (C++ -O3, Newton IK with "
             f"forwardKinematics/computeJointJacobians, rnea per leg, platform Newton–Euler), same states, agreement "
             f"required ≤ {PEER_TOLERANCE:g}. One call's weighted ops: the generated functions times how often they "
             "run plus the fixed evaluator kernel.")
    cmd = "python bench/bench_c.py " + " ".join(["--robots", *args.robots, "--passes", str(args.passes), "--batch",
                                                 str(args.batch)] + (["--skip-peer"] if args.skip_peer else []))
    run.write(args.doc, "c", "C library against a C++ Pinocchio pipeline (bench_c.py)", cmd, body)


if __name__ == "__main__":
    main()
