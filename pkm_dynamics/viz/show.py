"""A 3-D drawing of a PKM at a pose, or a GIF along the built-in trajectory (`pkm-dynamics show`).

Made for checking a new definition by looking, before anything is generated: the legs come from
the definition's values and a numeric leg IK (pkm_dynamics/leg_frames.py, from each leg's
``ik_seed``), not from a generated model. Drawn: the base (frame 0 axes, the base polygon through
the leg base frames A_i), each leg's links through its MDH frame origins, passive joints (black
dots), actuated joints (red, larger; a prismatic one also as its red stroke), coupling
points B_i, the platform polygon and the platform frame P (x red, y green, z blue).
"""

import math
from pathlib import Path

import numpy as np

from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.core.rotations import quaternion_to_matrix
from pkm_dynamics.kinematics import leg_frames
from pkm_dynamics.kinematics.trajectory import smooth_trajectory


class ShowError(PkmDynamicsError):
    """Bad arguments of `pkm-dynamics show` / `urdf` (output file, pose)."""

    reason = "show"


GIF_FRAMES = 40


def robot_geometry(definition, values, position, rotation, seeds=None):
    """Points to draw at one pose: {'legs': [(n_frames, 3) origins A_i .. B_i], 'joints': [(origin,
    previous frame's origin, type, actuated)],
    'coupling': (n_legs, 3), 'q': leg joint positions}. ``seeds``: a previous pose's solution."""
    chains = leg_frames.LegChains(definition, values)
    q = chains.solve_legs(position, rotation, seeds)
    c = definition.coupling_joint
    legs, joints = [], []
    for i, leg in enumerate(values.legs):
        frames = chains.frames(i, np.concatenate([q[i], [0.0]]))[:c + 1]
        legs.append(np.array([f[:3, 3] for f in frames]))
        for j in range(1, c):                     # frame j carries joint j's axis (z)
            joints.append((frames[j][:3, 3], frames[j - 1][:3, 3], values.leg_chain(i)[j - 1]["type"],
                           j in definition.legs[i].active_joints))
    coupling = np.array([position + rotation @ leg.coupling for leg in values.legs])
    return {"legs": legs, "joints": joints, "coupling": coupling, "q": q}


def _scale(definition, values):
    pts = [leg.base_position for leg in values.legs] + [values.home_position]
    span = np.ptp(np.array(pts), axis=0).max()
    return max(span, 0.1)


def _axes(ax, origin, rotation, length, width):
    for k, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
        end = origin + length * rotation[:, k]
        ax.plot(*zip(origin, end), color=colour, linewidth=width)


def draw(ax, definition, values, position, rotation, geometry):
    """Draw one pose into a 3-D matplotlib axis."""
    scale = _scale(definition, values)
    base = np.array([leg.base_position for leg in values.legs])
    ax.plot(*np.vstack([base, base[:1]]).T, color="0.5", linewidth=1, linestyle="--")
    _axes(ax, np.zeros(3), np.eye(3), 0.25 * scale, 1.5)
    for pts in geometry["legs"]:
        ax.plot(*pts.T, color="tab:gray", linewidth=2.5)
    for origin, previous, kind, active in geometry["joints"]:
        if active and kind == "P":              # the stroke: from the previous frame to this one
            ax.plot(*np.array([previous, origin]).T, color="tab:red", linewidth=5, alpha=0.8)
        ax.scatter(*origin, color="tab:red" if active else "black", s=60 if active else 14,
                   depthshade=False, zorder=5)
    cp = geometry["coupling"]
    ax.plot(*np.vstack([cp, cp[:1]]).T, color="tab:blue", linewidth=2)
    ax.scatter(*cp.T, color="tab:blue", s=18, depthshade=False)
    _axes(ax, np.asarray(position, float), rotation, 0.15 * scale, 2.5)
    centre = np.vstack([base, cp]).mean(axis=0)
    half = 0.6 * max(np.ptp(np.vstack([base, cp] + geometry["legs"]), axis=0).max(), 0.1)
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")


def _title(definition, position):
    names = definition.actuator_names
    active = ", ".join(names) if len(names) <= 3 else f"{names[0]} ... {names[-1]}"
    return (f"{definition.name}: platform at ({', '.join(f'{v:.3f}' for v in position)}) m; "
            f"actuated (red): {active}")


def _figure():
    import matplotlib   # matplotlib: only when a picture is drawn
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt   # matplotlib: only when a picture is drawn
    fig = plt.figure(figsize=(7, 6.5), dpi=100)
    return plt, fig, fig.add_subplot(projection="3d")


def show_pose(definition, values, position, quaternion, out):
    """Write a PNG of the robot at one pose."""
    rotation = _rotation(quaternion)
    position = np.asarray(position, dtype=float)
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        raise ShowError("--pose: the position must be 3 finite numbers (m)")
    geometry = robot_geometry(definition, values, np.asarray(position, float), rotation)
    plt, fig, ax = _figure()
    draw(ax, definition, values, np.asarray(position, float), rotation, geometry)
    ax.set_title(_title(definition, position), fontsize=9)
    fig.savefig(out)
    plt.close(fig)
    return geometry


def show_trajectory(definition, values, out, frames=GIF_FRAMES, duration=2.0):
    """Write a GIF along the built-in smooth trajectory (pkm_dynamics/trajectory.py)."""
    from matplotlib.animation import FuncAnimation, PillowWriter   # matplotlib: only when a picture is drawn
    traj = smooth_trajectory(definition, values, duration=duration, rate=(frames - 1) / duration)
    poses, seeds = [], None
    for p, r in zip(traj.position, traj.rotation):
        g = robot_geometry(definition, values, p, r, seeds)
        seeds = g["q"]
        poses.append((p, r, g))
    plt, fig, ax = _figure()

    def frame(k):
        ax.cla()
        p, r, g = poses[k]
        draw(ax, definition, values, p, r, g)
        ax.set_title(f"t = {traj.t[k]:.2f} s  " + _title(definition, p), fontsize=8)
    anim = FuncAnimation(fig, frame, frames=len(poses))
    anim.save(out, writer=PillowWriter(fps=max(1, round(len(poses) / duration))))
    plt.close(fig)
    return len(poses)


def _rotation(quaternion):
    q = np.asarray(quaternion, dtype=float)
    n = float(np.linalg.norm(q)) if q.shape == (4,) else math.nan
    if not math.isfinite(n) or abs(n - 1.0) > 1e-6:
        raise ShowError(f"--pose: the quaternion must have unit norm (got norm {n:.6g})")
    return quaternion_to_matrix(q / n)


def check_folder(out):
    """The folder of an output file must exist (checked before any work)."""
    parent = Path(out).resolve().parent
    if not parent.is_dir():
        raise ShowError(f"--out: folder {parent.name} does not exist")


def check_output(out, trajectory):
    suffix = Path(out).suffix.lower()
    if trajectory and suffix != ".gif":
        raise ShowError(f"--out {Path(out).name}: an animation (--trajectory) is written as .gif")
    if not trajectory and suffix != ".png":
        raise ShowError(f"--out {Path(out).name}: a single pose is written as .png (use --trajectory for .gif)")
    if trajectory:
        try:
            import PIL  # noqa: F401 - PillowWriter needs pillow
        except ImportError:
            raise ShowError("--trajectory needs pillow (pip install pillow)") from None
    check_folder(out)
