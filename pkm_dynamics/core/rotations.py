"""Rotation helpers (NumPy): Euler angles in any of the 12 conventions, quaternions (x, y, z, w)."""

import numpy as np

from pkm_dynamics.core.checks import QUATERNION_TOLERANCE  # noqa: F401  (the rule lives in core.checks)

EULER_CONVENTIONS = ("xyz", "xzy", "yxz", "yzx", "zxy", "zyx", "xyx", "xzx", "yxy", "yzy", "zxz", "zyz")


def axis_rotation(axis, angle):
    """Elementary rotation about 'x', 'y' or 'z'; ``angle`` may be an array (..., 3, 3 result)."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    one, zero = np.ones_like(a), np.zeros_like(a)
    rows = {
        "x": ((one, zero, zero), (zero, c, -s), (zero, s, c)),
        "y": ((c, zero, s), (zero, one, zero), (-s, zero, c)),
        "z": ((c, -s, zero), (s, c, zero), (zero, zero, one)),
    }[axis]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def euler_to_matrix(angles, convention="xyz"):
    """R = R_a1(angles[0]) · R_a2(angles[1]) · R_a3(angles[2]) about the moving axes."""
    if convention not in EULER_CONVENTIONS:
        raise ValueError(f"unknown Euler convention '{convention}'")
    angles = np.asarray(angles, dtype=float)
    r = axis_rotation(convention[0], angles[..., 0])
    r = r @ axis_rotation(convention[1], angles[..., 1])
    return r @ axis_rotation(convention[2], angles[..., 2])


def quaternion_rows(x, y, z, w):
    """Rows of the rotation matrix of the unit quaternion (x, y, z, w); floats or arrays alike."""
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)),
            (2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)),
            (2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)))


def quaternion_to_matrix(q):
    """Rotation matrix of unit quaternions (x, y, z, w); works on (4,) and (N, 4)."""
    q = np.asarray(q, dtype=float)
    rows = quaternion_rows(q[..., 0], q[..., 1], q[..., 2], q[..., 3])
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def matrix_to_quaternion(r):
    """Unit quaternion (x, y, z, w) with w >= 0 of a single rotation matrix."""
    r = np.asarray(r, dtype=float)
    t = np.trace(r)
    if t > 0:
        s = 2.0 * np.sqrt(1.0 + t)
        q = [(r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s, 0.25 * s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        q = [0.0, 0.0, 0.0, (r[k, j] - r[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (r[j, i] + r[i, j]) / s
        q[k] = (r[k, i] + r[i, k]) / s
    q = np.array(q)
    return q if q[3] >= 0 else -q


def skew(v):
    """Cross-product matrix of a 3-vector."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rotation_vector_to_matrix(v):
    """exp(skew(v)): the rotation by the angle |v| about the unit axis v/|v| (Rodrigues)."""
    v = np.asarray(v, dtype=float)
    angle = float(np.linalg.norm(v))
    if angle == 0.0:
        return np.eye(3)
    k = skew(v / angle)
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)
