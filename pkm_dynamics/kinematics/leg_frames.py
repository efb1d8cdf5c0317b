"""Numeric forward kinematics of the legs from a definition's values (no generated model needed).

What the URDF export and the viewer need: the MDH frames of every leg in frame 0, the leg joint
positions that put a coupling point where the platform needs it (ik.LegSolver, the runtime's
Newton with its assembly-mode check, on the numeric MDH kinematics of chain.py, from the
definition's ``ik_seed``, so `pkm-dynamics show` works before anything is generated), and the
angles of the passive coupling rows that close each leg's chain on the platform.

Convention that closes the loops (used by pkm_dynamics/urdf.py and by ``~/leg_joint_states``):
the last frame n of leg i carries the platform with the constant transform ``X_i`` it has at the
definition's ``home`` pose when all coupling-row variables (rows ``coupling_joint`` .. n) are zero.
At any other pose the coupling-row variables are the ones for which ``T_0n,i(q) X_i = T_0P``.
"""

import math

import numpy as np

from pkm_dynamics.core.errors import StateError
from pkm_dynamics.kinematics.chain import coupling_point_kinematics, joint_motion, mdh_offset  # noqa: F401 (URDF)
from pkm_dynamics.kinematics.full_frame import full_frame_solvers
from pkm_dynamics.kinematics.ik import LegSolver
from pkm_dynamics.kinematics.leg_ik import least_squares_step, newton

CLOSURE_TOLERANCE = 1e-11    # m and rad: the closure the coupling-angle solve reaches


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


def joint_columns(frames, types, point):
    """6 x k Jacobian (linear velocity of ``point``; angular velocity), frame 0, of the joints
    whose frames (after their motion) are ``frames``."""
    cols = []
    for kind, f in zip(types, frames):
        z = f[:3, 2]
        cols.append(np.concatenate([np.cross(z, point - f[:3, 3]), z]) if kind == "R"
                    else np.concatenate([z, np.zeros(3)]))
    return np.array(cols).T


class LegChains:
    """The legs of one definition with one set of values, ready for repeated kinematics."""

    def __init__(self, definition, values):
        self.definition, self.values = definition, values
        # per leg (asymmetric PKMs: a leg's own chain rows)
        self.offsets = [[mdh_offset(row) for row in values.leg_chain(i)] for i in range(len(values.legs))]
        self.types = [[row["type"] for row in values.leg_chain(i)] for i in range(len(values.legs))]
        self.bases = [leg_base(leg) for leg in values.legs]
        self.n_leg = definition.n_leg_joints
        self._attachments = None
        self._solvers = None

    def frames(self, leg_index, q):
        """World 4x4 of frames A_i, 1, ..., len(q) of one leg for joint variables q (up to the
        number of chain rows)."""
        t = self.bases[leg_index]
        out = [t]
        for off, kind, qj in zip(self.offsets[leg_index], self.types[leg_index], q):
            t = t @ off @ joint_motion(kind, qj)
            out.append(t)
        return out

    @property
    def solvers(self):
        """ik.LegSolver per leg on the numeric coupling-point kinematics, its assembly mode that of
        ``ik_seed`` at home (an IKError if Newton does not converge there); no condition limit."""
        if self._solvers is None:
            d, v = self.definition, self.values
            free = [i for i, c in enumerate("xyz") if c in d.platform_dof]
            home_p = np.asarray(v.home_position, float)
            home_r = np.asarray(v.home_rotation, float)
            if d.full_frame:
                cold = full_frame_solvers(d, v, math.inf)
            else:
                cold = [LegSolver(coupling_point_kinematics(v.leg_chain(i)[:d.leg_coupling_joint(i)]), None,
                                  leg.base_rotation, leg.base_position, leg.coupling, free, self.n_leg, i, math.inf,
                                  v.leg_chain(i)[:self.n_leg]) for i, leg in enumerate(v.legs)]
            solvers = []
            for s, leg in zip(cold, v.legs):
                target = s.target(home_p, home_r)
                q_home, _ = s.solve(target, s.start(target, [float(x) for x in leg.ik_seed]))
                solvers.append(s.with_home(q_home))
            self._solvers = solvers
        return self._solvers

    def solve_leg(self, leg_index, coupling_world, seed):
        """Leg joints 1 .. coupling_joint-1 that put the coupling point (origin of frame
        coupling_joint) at ``coupling_world``, from ``seed``, in the assembly mode of ``ik_seed``."""
        q, _ = self.solvers[leg_index].solve([float(x) for x in coupling_world], [float(x) for x in seed])
        return np.array(q, dtype=float)

    def solve_legs(self, position, rotation, seeds=None):
        """Leg joint positions (n_legs, coupling_joint-1) of a platform pose, each leg from its
        ``ik_seed`` (or from ``seeds``, e.g. the previous pose's solution; full-frame legs solve all
        chain joints for the last frame and return the leg joints)."""
        position, rotation = np.asarray(position, float), np.asarray(rotation, float)
        out = []
        seeds = [None] * len(self.bases) if seeds is None else seeds
        for s, leg, seed in zip(self.solvers, self.values.legs, seeds):
            target = s.target(position, rotation)
            start = s.start(target, [float(x) for x in (leg.ik_seed if seed is None else seed)])
            out.append(np.array(s.solve(target, start)[0][:self.n_leg], dtype=float))
        return np.array(out)

    @property
    def attachments(self):
        """X_i: frame P in the last chain frame of leg i at `home` with zero coupling variables."""
        if self._attachments is None:
            v = self.values
            q_home = self.solve_legs(v.home_position, v.home_rotation)
            platform = pose_matrix(v.home_position, v.home_rotation)
            zeros = [np.zeros(len(types) - self.n_leg) for types in self.types]     # coupling rows per leg
            self._attachments = [np.linalg.solve(self.frames(i, np.concatenate([q, zeros[i]]))[-1], platform)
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
            def linearise(qc, i=i, q_leg=q_leg):
                f = self.frames(i, np.concatenate([q_leg, qc]))
                carried = f[-1] @ x[i]
                err = np.concatenate([target[:3, 3] - carried[:3, 3],
                                      rotation_error(target[:3, :3], carried[:3, :3])])
                return err, joint_columns(f[m + 1:], self.types[i][m:], carried[:3, 3]), None

            qc0 = np.zeros(len(self.types[i]) - m) if start is None else np.array(start[i], float)
            qc, res, _, _, _ = newton(linearise, list(qc0), i, least_squares_step, tolerance=CLOSURE_TOLERANCE)
            if not res < CLOSURE_TOLERANCE:
                raise StateError(f"leg {i + 1}: the coupling joints cannot carry the platform at "
                                 f"this pose (residual {res:.3g})")
            out.append(qc)
        return np.array(out)
