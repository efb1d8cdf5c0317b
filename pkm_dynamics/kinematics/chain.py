"""Numeric MDH forward kinematics of one leg chain: the one implementation of a row and of the
chain's frames, used by the runtime IK (branch signatures), the numeric leg IK of `show`, URDF,
MJCF and the node's coupling angles, and the full-frame leg IK.

A row is a dict with ``type`` ('R'/'P') and the floats gamma, b, alpha, d, theta, r:
T = Rz(gamma) Tz(b) Rx(alpha) Tx(d) Rz(theta) Tz(r), the joint variable q_j added to theta (R)
or r (P). Rz(theta) commutes with Tz(r) and Tz(q) with Tz(r), so the joint variable acts about /
along the row's end-frame z axis after the constant part (a URDF joint with axis (0, 0, 1)).
"""

import math

import numpy as np


def _matmul3(a, b):
    return [[a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j] for j in range(3)] for i in range(3)]


def chain_transforms(rows, q, sin=math.sin, cos=math.cos):
    """(rotation, origin) of MDH frames 1..len(q) in the chain's base frame, as nested lists.

    ``sin``/``cos`` act on the joint variables only (math.* for floats, numpy.* for a batch of
    joint values); the rows' constant angles are floats.
    """
    rot = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    org = [0.0, 0.0, 0.0]
    out = []
    for row, qj in zip(rows, q):
        cg, sg, ca, sa = math.cos(row["gamma"]), math.sin(row["gamma"]), math.cos(row["alpha"]), math.sin(row["alpha"])
        const = [[cg, -sg * ca, sg * sa], [sg, cg * ca, -cg * sa], [0.0, sa, ca]]    # Rz(gamma) Rx(alpha)
        org = [org[i] + rot[i][2] * row["b"] for i in range(3)]
        rot = _matmul3(rot, const)
        org = [org[i] + rot[i][0] * row["d"] for i in range(3)]
        theta, r = (row["theta"] + qj, row["r"]) if row["type"] == "R" else (row["theta"], row["r"] + qj)
        org = [org[i] + rot[i][2] * r for i in range(3)]
        ct, st = cos(theta), sin(theta)
        rot = [[rot[i][0] * ct + rot[i][1] * st, rot[i][1] * ct - rot[i][0] * st, rot[i][2]] for i in range(3)]
        out.append((rot, org))
    return out


def chain_frames(rows, q, sin=math.sin, cos=math.cos):
    """(z axes, origins) of MDH frames 1..len(q) in the chain's base frame at joints ``q``."""
    frames = chain_transforms(rows, q, sin, cos)
    return [[rot[i][2] for i in range(3)] for rot, _ in frames], [org for _, org in frames]


def row_transform(row, q=0.0):
    """(R, p) as arrays of one MDH row at joint variable ``q``."""
    ((rot, org),) = chain_transforms([row], [float(q)])
    return np.array(rot), np.array(org)


def mdh_offset(row):
    """4x4 of one MDH row with the joint variable at zero."""
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = row_transform(row, 0.0)
    return t


def joint_motion(joint_type, q):
    """4x4 of the joint variable: Rz(q) for 'R', Tz(q) for 'P'."""
    t = np.eye(4)
    if joint_type == "R":
        c, s = math.cos(q), math.sin(q)
        t[0, 0], t[0, 1], t[1, 0], t[1, 1] = c, -s, s, c
    else:
        t[2, 3] = q
    return t


def frame_jacobian(rows, q, point, frames=None):
    """6 x len(q) geometric Jacobian (linear velocity of ``point``; angular velocity) in the chain's
    base frame, and the frames (rotation, origin) it was formed from (``frames``: those of
    :func:`chain_transforms` at ``q`` when the caller has them already)."""
    frames = chain_transforms(rows, q) if frames is None else frames
    px, py, pz = (float(c) for c in point)
    cols = []
    for row, (rot, org) in zip(rows, frames):
        zx, zy, zz = rot[0][2], rot[1][2], rot[2][2]
        if row["type"] == "R":          # z × (point − origin), written out: np.cross costs ~10 times more here
            rx, ry, rz = px - org[0], py - org[1], pz - org[2]
            cols.append((zy * rz - zz * ry, zz * rx - zx * rz, zx * ry - zy * rx, zx, zy, zz))
        else:
            cols.append((zx, zy, zz, 0.0, 0.0, 0.0))
    return np.array(cols, dtype=float).T.reshape(6, len(q)), frames


def coupling_point_kinematics(rows):
    """The numeric stand-in of the generated ``leg_ik(sin, cos, sqrt, q, P)`` for a chain whose
    coupling point is the origin of frame len(rows) (rows 1 .. coupling_joint): [x_K; ∂x_K/∂q
    row-major] in the chain's base frame at the leg joints q (len(rows) - 1 of them, floats)."""
    rows = [dict(r) for r in rows]

    def leg_ik(sin, cos, sqrt, q, params):
        frames = chain_transforms(rows, list(q) + [0.0])
        point = frames[-1][1]
        jac, _ = frame_jacobian(rows[:-1], list(q), point)
        return list(point) + [float(v) for v in jac[:3].ravel()]
    return leg_ik
