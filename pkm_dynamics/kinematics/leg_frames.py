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

import math

import numpy as np

from pkm_dynamics.core.errors import IKError, StateError
from pkm_dynamics.core.rotations import axis_rotation

TOL = 1e-11          # m and rad: the closure the solvers reach (float64 limit ~1e-15 relative)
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
        c, s = math.cos(q), math.sin(q)
        t[0, 0], t[0, 1], t[1, 0], t[1, 1] = c, -s, s, c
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


def _joint_columns(frames, types, point):
    """6 x k Jacobian (linear velocity of ``point``; angular velocity), frame 0, of the joints
    whose frames (after their motion) are ``frames``."""
    cols = []
    for kind, f in zip(types, frames):
        z = f[:3, 2]
        cols.append(np.concatenate([np.cross(z, point - f[:3, 3]), z]) if kind == "R"
                    else np.concatenate([z, np.zeros(3)]))
    return np.array(cols).T


def _newton(residual_and_jacobian, q, what):
    """Gauss-Newton (least squares steps) until the residual is below TOL."""
    for _ in range(MAX_ITER):
        err, jac = residual_and_jacobian(q)
        if np.linalg.norm(err) < TOL:
            return q
        q = q + np.linalg.lstsq(jac, err, rcond=None)[0]
    raise what(np.linalg.norm(err))


class LegChains:
    """The legs of one definition with one set of values, ready for repeated kinematics."""

    def __init__(self, definition, values):
        self.definition, self.values = definition, values
        self.offsets = [mdh_offset(row) for row in values.chain]
        self.types = [row["type"] for row in values.chain]
        self.bases = [leg_base(leg) for leg in values.legs]
        self.n_leg = definition.n_leg_joints
        self._attachments = None

    def frames(self, leg_index, q):
        """World 4x4 of frames A_i, 1, ..., len(q) of one leg for joint variables q (up to the
        number of chain rows)."""
        t = self.bases[leg_index]
        out = [t]
        for off, kind, qj in zip(self.offsets, self.types, q):
            t = t @ off @ joint_motion(kind, qj)
            out.append(t)
        return out

    def solve_leg(self, leg_index, coupling_world, seed):
        """Leg joints 1 .. coupling_joint-1 that put the coupling point (origin of frame
        coupling_joint) at ``coupling_world``, from ``seed``."""
        m = self.n_leg

        def residual(q):
            f = self.frames(leg_index, np.concatenate([q, [0.0]]))
            return coupling_world - f[-1][:3, 3], _joint_columns(f[1:m + 1], self.types, f[-1][:3, 3])[:3]

        def fail(res):
            return IKError(f"leg {leg_index + 1}: no leg joint positions reach the coupling point "
                           f"(residual {res:.3g} m): outside the workspace?")
        return _newton(residual, np.array(seed, dtype=float), fail)

    def solve_legs(self, position, rotation, seeds=None):
        """Leg joint positions (n_legs, coupling_joint-1) of a platform pose, each leg from its
        ``ik_seed`` (or from ``seeds``, e.g. the previous pose's solution)."""
        position, rotation = np.asarray(position, float), np.asarray(rotation, float)
        return np.array([self.solve_leg(i, position + rotation @ leg.coupling,
                                        leg.ik_seed if seeds is None else seeds[i])
                         for i, leg in enumerate(self.values.legs)])

    @property
    def attachments(self):
        """X_i: frame P in the last chain frame of leg i at `home` with zero coupling variables."""
        if self._attachments is None:
            v = self.values
            q_home = self.solve_legs(v.home_position, v.home_rotation)
            zeros = np.zeros(len(self.types) - self.n_leg)
            platform = pose_matrix(v.home_position, v.home_rotation)
            self._attachments = [np.linalg.solve(self.frames(i, np.concatenate([q, zeros]))[-1], platform)
                                 for i, q in enumerate(q_home)]
        return self._attachments

    def coupling_positions(self, leg_joint_positions, position, rotation, start=None):
        """Variables of the coupling rows (coupling_joint .. n) of every leg for which the leg's
        last frame carries the platform (the convention above); ``start``: e.g. the previous
        state's result. Raises StateError if a leg cannot close (too few coupling freedoms)."""
        target = pose_matrix(position, rotation)
        m, x = self.n_leg, self.attachments
        out = []
        for i, q_leg in enumerate(np.asarray(leg_joint_positions, float)):
            def residual(qc, i=i, q_leg=q_leg):
                f = self.frames(i, np.concatenate([q_leg, qc]))
                carried = f[-1] @ x[i]
                err = np.concatenate([target[:3, 3] - carried[:3, 3],
                                      rotation_error(target[:3, :3], carried[:3, :3])])
                return err, _joint_columns(f[m + 1:], self.types[m:], carried[:3, 3])

            def fail(res, i=i):
                return StateError(f"leg {i + 1}: the coupling joints cannot carry the platform at "
                                  f"this pose (residual {res:.3g})")
            qc0 = np.zeros(len(self.types) - m) if start is None else np.array(start[i], float)
            out.append(_newton(residual, qc0, fail))
        return np.array(out)
