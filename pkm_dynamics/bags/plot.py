"""``plot``: actuator efforts over time and the platform trajectory of a log, as a PNG.

Panels (time in s from the first sample):
1. efforts of the revolute actuators (N·m) and 2. of the prismatic ones (N), when present: one
   colour per actuator, the recorded effort (expected from the reference, or what the node
   published) as a solid line and the library's computed effort as a dashed line on top;
3. the platform trajectory: the free translational coordinates relative to home (mm, left axis) and
   the free rotations (deg, right axis, rotation vector of R·R_home⁻¹);
4. the replay error |computed − recorded| (log scale) per actuator, when both exist.
"""

import os

import numpy as np

from pkm_dynamics.bags.errors import BagError
from pkm_dynamics.bags.reader import efforts, input_states, read_bag
from pkm_dynamics.bags.replay import replay
from pkm_dynamics.core.rotations import quaternion_to_matrix


def _rotation_vectors(quat, home_quat):
    r = quaternion_to_matrix(np.asarray(quat, float)) @ quaternion_to_matrix(np.asarray(home_quat, float)).T
    cos = np.clip((np.trace(r, axis1=1, axis2=2) - 1) / 2, -1.0, 1.0)
    ang = np.arccos(cos)
    axis = np.stack([r[:, 2, 1] - r[:, 1, 2], r[:, 0, 2] - r[:, 2, 0], r[:, 1, 0] - r[:, 0, 1]], axis=1)
    s = np.sin(ang)
    fac = np.where(s > 1e-12, ang / np.where(s > 1e-12, 2 * s, 1.0), 0.5)
    return axis * fac[:, None]


def plot_bag(path, out, robot=None, model_dir=None, compute=True, dpi=110, allow_truncated=False,
             allow_unhashed=False):
    """Write the figure of ``path`` to ``out`` (PNG); returns a short summary dict."""
    import matplotlib   # matplotlib: only when a picture is drawn
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt   # matplotlib: only when a picture is drawn

    bag = read_bag(path, allow_truncated=allow_truncated)
    res = replay(path, robot=robot, model_dir=model_dir, bag=bag, allow_unhashed=allow_unhashed) if compute else None
    if res is None:
        states, rec = input_states(bag), efforts(bag)
        names, units = rec.names, ["" for _ in rec.names]
        t_rec, recorded, computed = (rec.stamp_ns - states.stamp_ns[0]) * 1e-9, rec.effort, None
        t_in = (states.stamp_ns - states.stamp_ns[0]) * 1e-9
        robot_name, dof = bag.info.get("robot", "?"), bag.info.get("platform_dof", "")
    else:
        states, names, units = res.inputs, res.names, res.units
        t_in = t_rec = (states.stamp_ns - states.stamp_ns[0]) * 1e-9
        recorded, computed = res.recorded, res.computed
        robot_name, dof = res.robot, bag.info.get("platform_dof", "")
    label_rec = "expected (Pinocchio reference)" if bag.info.get("kind") == "reference" else "recorded"
    groups = [(u, [i for i, x in enumerate(units) if x == u]) for u in dict.fromkeys(units)]
    n_panels = len(groups) + 1 + (computed is not None)
    fig, axes = plt.subplots(n_panels, 1, figsize=(12, 3.0 * n_panels), sharex=True, squeeze=False)
    axes = axes[:, 0]
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, (unit, idx) in zip(axes, groups):
        for i in idx:
            c = colours[i % len(colours)]
            ax.plot(t_rec, recorded[:, i], color=c, lw=2.2, alpha=0.55, label=names[i])
            if computed is not None:
                ax.plot(t_in, computed[:, i], color=c, lw=1.0, ls="--")
        kind = {"N·m": "revolute actuators", "N": "prismatic actuators"}.get(unit, "actuators")
        ax.set_ylabel(f"effort [{unit}]" if unit else "effort")
        ax.set_title(f"{kind}: solid = {label_rec}" + (", dashed = computed by the library" if computed is not None
                                                       else ""), fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax = axes[len(groups)]
    pos = states.position - states.position[0]
    free = [c for c in dof.split(",") if c] or ["x", "y", "z", "rx", "ry", "rz"]
    for k, c in enumerate("xyz"):
        if c in free:
            ax.plot(t_in, pos[:, k] * 1e3, label=f"{c} − x₀ [mm]" if c == "x" else f"{c} − {c}₀ [mm]")
    ax.set_ylabel("translation [mm]")
    ax.grid(alpha=0.3)
    rot = np.degrees(_rotation_vectors(states.quaternion, states.quaternion[0]))
    lines, labels = ax.get_legend_handles_labels()
    if any(c in free for c in ("rx", "ry", "rz")):
        ax2 = ax.twinx()
        for k, c in enumerate(("rx", "ry", "rz")):
            if c in free:
                (ln,) = ax2.plot(t_in, rot[:, k], ls=":", lw=1.6, color=colours[(3 + k) % len(colours)])
                lines.append(ln)
                labels.append(f"{c} [deg]")
        ax2.set_ylabel("rotation [deg]")
    ax.legend(lines, labels, fontsize=8, loc="upper left", bbox_to_anchor=(1.09, 1.0))
    ax.set_title("platform trajectory (relative to the first sample; dotted = rotation, right axis)", fontsize=9)
    if computed is not None:
        ax = axes[-1]
        for i, n in enumerate(names):
            ax.semilogy(t_in, np.maximum(res.abs_err[:, i], 1e-17), color=colours[i % len(colours)], lw=0.8, label=n)
        ax.set_ylabel("|computed − expected|")
        ax.set_title(f"replay error (max relative {res.max_rel:.1e})", fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"{robot_name}: actuator efforts along {os.path.basename(bag.path)} ({len(t_in)} samples)")
    fig.tight_layout()
    try:
        fig.savefig(out, dpi=dpi, format="png")
    except OSError as exc:
        raise BagError(f"--out {out}: cannot write ({exc.strerror})") from None
    finally:
        plt.close(fig)
    return {"out": os.fspath(out), "panels": n_panels, "samples": len(t_in), "max_rel": res and res.max_rel,
            "hash_checked": bool(res and res.hash_checked)}
