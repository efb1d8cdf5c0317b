"""Numeric forward kinematics of the legs from a definition's values (no generated model needed).

What the URDF export and the viewer need: the MDH frames of every leg in frame 0, the leg joint
positions that put a coupling point where the platform needs it (a Newton solve from the
definition's ``ik_seed``, so `pkm-dynamics show` works before anything is generated), and the
angles of the passive coupling rows that close each leg's chain on the platform.

Convention that closes the loops (used by pkm_dynamics/urdf.py and by ``~/leg_joint_states``):
the last frame n of leg i carries the platform with the constant transform ``X_i`` it has at the
definition's ``home`` pose when all coupling-row variables (rows ``coupling_joint`` .. n) are zero.
At any other pose the coupling-row variables are the ones for which ``T_0n,i(q) X_i = T_0P``.
"""

import numpy as np

from .errors import IKError, StateError
from .rotations import axis_rotation

TOL = 1e-12          # m and rad: the closure the solvers reach
MAX_ITER = 60


def mdh_offset(row):
    """4x4 of one MDH row with the joint variable at zero: Rz(γ)·Tz(b)·Rx(α)·Tx(d)·Rz(θ)·Tz(r).

    The joint variable acts after it, about/along the new z axis (Rz(q) commutes with Tz(r),
    Tz(q) with Tz(r)), which is exactly a URDF joint with this origin and axis (0, 0, 1).
    """
    t = np.eye(4)
    for axis, rot, shift in (("z", row["gamma"], (0, 0, row["b"])), ("x", row["alpha"], (row["d"], 0, 0)),
                             ("z", row["theta"], (0, 0, row["r"]))):
        step = np.eye(4)
        step[:3, :3] = axis_rotation(axis, rot)
        t = t @ step
        step = np.eye(4)
        step[:3, 3] = shift
        t = t @ step
    return t


def joint_motion(joint_type, q):
    """4x4 of the joint variable: Rz(q) for 'R', Tz(q) for 'P'."""
    t = np.eye(4)
    if joint_type == "R":
        t[:3, :3] = axis_rotation("z", q)
    else:
        t[2, 3] = q
    return t


def pose_matrix(position, rotation):
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rotation, position
    return t


def leg_base(leg):
    """Frame A_i in frame 0 (a LegValues)."""
    return pose_matrix(leg.base_position, leg.base_rotation)


def chain_frames(values, leg_index, q):
    """World 4x4 of frames A_i, 1, ..., len(q) of one leg for joint variables q (any length up to
    the number of chain rows)."""
    t = leg_base(values.legs[leg_index])
    frames = [t]
    for row, qj in zip(values.chain, q):
        t = t @ mdh_offset(row) @ joint_motion(row["type"], qj)
        frames.append(t)
    return frames


def _joint_columns(frames, rows, point):
    """6 x k Jacobian (linear velocity of ``point``; angular velocity) of the joints whose frames
    are frames[1:], all in frame 0."""
    cols = []
    for row, before, after in zip(rows, frames[:-1], frames[1:]):
        z = after[:3, 2]
        if row["type"] == "R":
            cols.append(np.concatenate([np.cross(z, point - after[:3, 3]), z]))
        else:
            cols.append(np.concatenate([z, np.zeros(3)]))
    return np.array(cols).T


def rotation_error(target, current):
    """Axis-angle vector of target · currentᵀ (frame 0)."""
    r = target @ current.T
    c = np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0)
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    s = np.linalg.norm(v)
    if s < 1e-15:
        return np.zeros(3) if c > 0 else _half_turn_axis(r) * np.pi
    return v / s * np.arctan2(s, c)


def _half_turn_axis(r):
    b = (r + np.eye(3)) / 2.0
    i = int(np.argmax(np.diag(b)))
    return b[:, i] / np.linalg.norm(b[:, i])


def solve_leg(values, leg_index, coupling_world, seed, coupling_joint):
    """Leg joints 1 .. coupling_joint-1 that put the coupling point (origin of frame
    coupling_joint) at ``coupling_world``; Newton (least squares) from ``seed``."""
    rows = values.chain[:coupling_joint]
    q = np.array(seed, dtype=float)
    for _ in range(MAX_ITER):
        frames = chain_frames(values, leg_index, np.concatenate([q, [0.0]]))
        err = coupling_world - frames[-1][:3, 3]
        if np.linalg.norm(err) < TOL:
            return q
        jac = _joint_columns(frames[:-1], rows[:-1], frames[-1][:3, 3])[:3]
        q = q + np.linalg.lstsq(jac, err, rcond=None)[0]
    raise IKError(f"leg {leg_index + 1}: no leg joint positions reach the coupling point "
                  f"(residual {np.linalg.norm(err):.3g} m): outside the workspace?")


def solve_legs(definition, values, position, rotation, seeds=None):
    """Leg joint positions (n_legs, coupling_joint-1) of a platform pose, each leg from its
    ``ik_seed`` (or from ``seeds``, e.g. the previous pose's solution)."""
    c = definition.coupling_joint
    out = []
    for i, leg in enumerate(values.legs):
        b = np.asarray(position, float) + np.asarray(rotation, float) @ leg.coupling
        out.append(solve_leg(values, i, b, leg.ik_seed if seeds is None else seeds[i], c))
    return np.array(out)


def attachments(definition, values):
    """X_i: frame P in the last chain frame of leg i at `home` with zero coupling variables."""
    home_p, home_r = values.home_position, values.home_rotation
    q_home = solve_legs(definition, values, home_p, home_r)
    n_coupling = len(values.chain) - definition.n_leg_joints
    platform = pose_matrix(home_p, home_r)
    return [np.linalg.solve(chain_frames(values, i, np.concatenate([q, np.zeros(n_coupling)]))[-1], platform)
            for i, q in enumerate(q_home)]


def coupling_positions(definition, values, leg_joint_positions, position, rotation, x=None):
    """Variables of the coupling rows (coupling_joint .. n) of every leg for which the leg's last
    frame carries the platform (the convention above). Raises StateError if a leg cannot close
    (the coupling rows lack the freedom the pose needs)."""
    x = attachments(definition, values) if x is None else x
    target = pose_matrix(position, rotation)
    m = definition.n_leg_joints
    rows = values.chain[m:]
    out = []
    for i, q_leg in enumerate(np.asarray(leg_joint_positions, float)):
        qc = np.zeros(len(rows))
        for _ in range(MAX_ITER):
            frames = chain_frames(values, i, np.concatenate([q_leg, qc]))
            carried = frames[-1] @ x[i]
            err = np.concatenate([target[:3, 3] - carried[:3, 3], rotation_error(target[:3, :3], carried[:3, :3])])
            if np.linalg.norm(err) < TOL:
                break
            jac = _joint_columns(frames[m:], rows, carried[:3, 3])
            qc = qc + np.linalg.lstsq(jac, err, rcond=None)[0]
        else:
            raise StateError(f"leg {i + 1}: the coupling joints cannot carry the platform at this pose "
                             f"(residual {np.linalg.norm(err):.3g})")
        out.append(qc)
    return np.array(out)
