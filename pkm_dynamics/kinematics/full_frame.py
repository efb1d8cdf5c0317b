"""Leg IK of a full-frame leg (robot-definition.md, ``coupling_euler``): all chain joints for the
position of B_i and the orientation of the last chain frame, which is fixed to the platform.

Six equations [x_B(q) − x_B*; log(R* R(q)ᵀ)] (frame 0) of rank n (the chain length) on the
platform's DOF manifold, solved by the Newton of leg_ik.py with least-squares steps and the same
tolerance, iteration count and step limit as the coupling-point IK. The model then uses
J_B⁺ (n × 6, frame 0), the left inverse of the frame Jacobian at the solution: q̇ = J_B⁺ t_B.

Assembly mode (fixed at home, checked on every solution, one retry from the home solution as
ik.LegSolver does), one bit per feature of the chain found from its geometry at q = 0:
- an elbow, two consecutive parallel revolute axes k, k+1 at a distance, B_i not on axis k+1:
  the sign of ((o_k+1 − o_k) × (x_B − o_k+1)) · z_k (which side of the plane of the two axes B_i
  is on; it changes only where B_i crosses that plane, a leg singularity);
- a universal joint whose axes meet away from B_i: ik.py's rule;
- three consecutive revolute rows whose axes meet at B_i (a spherical coupling): the sign of
  (z_k × z_k+1) · z_k+2, which vanishes only where the three axes are coplanar.
"""

import math

import numpy as np

from pkm_dynamics.core.checks import condition_1norm
from pkm_dynamics.core.errors import IKError, OutsideLimitsError, SingularityError
from pkm_dynamics.kinematics.chain import chain_frames, chain_transforms, frame_jacobian
from pkm_dynamics.kinematics.ik import LegSolver, universal_pairs
from pkm_dynamics.kinematics.leg_ik import IK_TOLERANCE, least_squares_step, newton

AT_POINT = 1e-9           # m (relative to the chain size): an axis intersection "at B_i"


def rotation_log(r):
    """Axis-angle vector of the rotation matrix ``r`` (for residuals near zero and up to π)."""
    c = min(1.0, max(-1.0, (r[0, 0] + r[1, 1] + r[2, 2] - 1.0) / 2.0))
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2.0
    s = float(np.linalg.norm(v))
    if s < 1e-300:
        return np.zeros(3)
    return v / s * math.atan2(s, c)


def _spherical_triples(rows, m, scale):
    """0-based k of three consecutive revolute rows k, k+1, k+2 whose axes all pass through B_i."""
    axes, origins = chain_frames(rows, [0.0] * len(rows))
    b = np.array(origins[m - 1])
    triples = []
    for k in range(len(rows) - 2):
        if all(rows[j]["type"] == "R" for j in (k, k + 1, k + 2)) and \
                all(_through(axes[j], origins[j], b, scale) for j in (k, k + 1, k + 2)):
            triples.append(k)
    return triples


def _elbows(rows, m, scale):
    """0-based k of consecutive parallel revolute rows k, k+1 at a distance, B_i not on axis k+1."""
    axes, origins = chain_frames(rows, [0.0] * len(rows))
    b = np.array(origins[m - 1])
    out = []
    for k in range(min(len(rows), m) - 1):
        offset = np.array(origins[k + 1]) - np.array(origins[k])
        if rows[k]["type"] == rows[k + 1]["type"] == "R" and np.linalg.norm(np.cross(axes[k], axes[k + 1])) < 1e-9 \
                and np.linalg.norm(np.cross(axes[k], offset)) > AT_POINT * scale \
                and not _through(axes[k + 1], origins[k + 1], b, scale):
            out.append(k)
    return out


def _through(axis, origin, point, scale):
    r = np.asarray(point) - np.asarray(origin)
    return np.linalg.norm(np.cross(axis, r)) < AT_POINT * scale


class FullFrameLegSolver:
    """IK of one full-frame leg from the definition's numbers; the interface of ik.LegSolver
    (``target``, ``solve``, ``solve_inverse``, ``with_home``, ``check_limits``), with
    ``solve_inverse`` returning J_B⁺ (n × 6, row-major) instead of B⁻¹."""

    def __init__(self, rows, m, base_rotation, base_position, coupling, coupling_rotation, leg_index,
                 max_condition, limits=None):
        self.chain = [dict(r) for r in rows]
        self.n_joints, self.m, self.leg = len(rows), m, leg_index
        self.base_rotation = np.array(base_rotation, float)
        self.base_position = np.array(base_position, float)
        self.coupling = np.array(coupling, float)
        self.rc = np.array(coupling_rotation, float)
        self.max_condition = max_condition
        self.limits = list(limits) if limits else [None] * m
        scale = 1.0 + sum(abs(r[k]) for r in self.chain for k in ("b", "d", "r"))
        _, origins = chain_frames(self.chain, [0.0] * self.n_joints)
        b0 = np.array(origins[m - 1])
        self.pairs = [k for k in universal_pairs(self.chain)
                      if np.linalg.norm(np.array(origins[k + 1]) - b0) > AT_POINT * scale]
        self.triples = _spherical_triples(self.chain, m, scale)
        self.elbows = _elbows(self.chain, m, scale)
        self.home, self.branch = None, None

    def target(self, position, rotation):
        """(B_i, orientation of the last frame) in frame 0 for a platform pose (one state, or N
        states as [x, y, z] arrays and a nested 3 x 3 list of arrays: then (3, N) and (3, 3, N))."""
        p, r = np.asarray(position, float), np.asarray(rotation, float)
        if r.ndim == 3:
            return p + np.einsum("ijk,j->ik", r, self.coupling), np.einsum("ijk,jl->ilk", r, self.rc)
        return p + r @ self.coupling, r @ self.rc

    def _linearise(self, target, q):
        frames = chain_transforms(self.chain, list(q))
        point_a = np.array(frames[self.m - 1][1])
        jac_a, _ = frame_jacobian(self.chain, list(q), point_a, frames)
        rot = self.base_rotation @ np.array(frames[-1][0])
        err = np.concatenate([target[0] - (self.base_position + self.base_rotation @ point_a),
                              rotation_log(target[1] @ rot.T)])
        jac = np.vstack([self.base_rotation @ jac_a[:3], self.base_rotation @ jac_a[3:]])
        return err, jac, (frames, point_a)

    def _newton(self, target, q0):
        q, res, _, jac, (frames, point) = newton(lambda q: self._linearise(target, q), [float(v) for v in q0],
                                                 self.leg, least_squares_step)
        return q, res, jac, frames, point

    def start(self, target, seed):
        """The full start from an ``ik_seed``: all chain joints, or the leg joints with the coupling
        rows from a least-squares orientation fit at the seed (its residual need not vanish)."""
        seed = [float(v) for v in seed]
        if len(seed) == self.n_joints:
            return seed

        def orientation(qc):
            err, jac, aux = self._linearise(target, seed + list(qc))
            return err[3:], jac[3:, self.m:], aux
        qc, _, _, _, _ = newton(orientation, [0.0] * (self.n_joints - self.m), self.leg, least_squares_step)
        return seed + [float(v) for v in qc]

    def _regular(self, jac):
        """(κ₁ = ‖J_B‖₁ ‖J_B⁺‖₁, J_B⁺) or a SingularityError."""
        pinv = np.linalg.pinv(jac)
        kappa = float(condition_1norm(jac, pinv))
        if not kappa <= self.max_condition or np.linalg.matrix_rank(jac) < self.n_joints:
            raise SingularityError(f"leg {self.leg + 1}: leg frame Jacobian is singular or ill-conditioned "
                                   f"(condition {kappa:.3g} > {self.max_condition:.3g})")
        return kappa, pinv

    def signature(self, q, jac, frames, point):
        """Branch signature of the solution ``q`` (see the module docstring)."""
        axes = [np.array([rot[0][2], rot[1][2], rot[2][2]]) for rot, _ in frames]
        origins = [np.array(org) for _, org in frames]
        bits = [np.dot(np.cross(origins[k + 1] - origins[k], point - origins[k + 1]), axes[k]) for k in self.elbows]
        bits += [np.dot(np.cross(axes[k], point - origins[k + 1]), axes[k + 1]) for k in self.pairs]
        bits += [np.dot(np.cross(axes[k], axes[k + 1]), axes[k + 2]) for k in self.triples]
        return sum(int(v > 0) << bit for bit, v in enumerate(bits))

    def with_home(self, home, branch=None):
        """This solver with the assembly mode of the home solution ``home`` (all chain joints)."""
        other = FullFrameLegSolver.__new__(FullFrameLegSolver)
        other.__dict__.update(self.__dict__)
        other.home = [float(v) for v in home]
        _, jac, aux = self._linearise((np.zeros(3), np.eye(3)), other.home)
        other.branch = other.signature(other.home, jac, *aux) if branch is None else int(branch)
        return other

    def solve(self, target, q0):
        q, kappa, _ = self.solve_inverse(target, q0)
        return q, kappa

    def solve_inverse(self, target, q0):
        """(q of all chain joints, κ₁, J_B⁺ row-major) from the start ``q0``; IKError (no convergence,
        another assembly mode) or SingularityError as ik.LegSolver."""
        q, res, jac, frames, point = self._newton(target, q0)
        if not res < IK_TOLERANCE:
            raise IKError(f"leg {self.leg + 1}: inverse kinematics did not converge (residual {res:.3g}): "
                          "pose outside the workspace or at a leg singularity")
        return self.accept(target, q, jac, frames, point)

    def accept(self, target, q, jac, frames, point):
        """:meth:`solve_inverse`'s checks of a solution ``q`` whose residual at ``target`` is below
        IK_TOLERANCE, from its linearisation (frame Jacobian ``jac``, the chain's ``frames`` and
        coupling ``point``): the condition, the assembly mode (with the retry from home)."""
        kappa, pinv = self._regular(jac)
        if self.branch is not None:
            diff = self.signature(q, jac, frames, point) ^ self.branch
            if diff:
                q2, res2, jac2, frames2, point2 = self._newton(target, self.home)
                if res2 < IK_TOLERANCE and self.signature(q2, jac2, frames2, point2) == self.branch:
                    kappa, pinv = self._regular(jac2)
                    return q2, kappa, [float(v) for v in pinv.ravel()]
                raise IKError(self.mode_message(diff))
        return q, kappa, [float(v) for v in pinv.ravel()]

    def branch_names(self, diff):
        names = ([f"the elbow {k + 1}-{k + 2}" for k in self.elbows] + [f"the universal joint {k + 1}-{k + 2} branch"
                 for k in self.pairs] + [f"the spherical coupling {k + 1}-{k + 3} branch" for k in self.triples])
        return " and ".join(name for bit, name in enumerate(names) if diff & (1 << bit)) or "the branch"

    # the messages of the coupling-point legs (the C evaluator's status codes name them too); the
    # limits cover joints 1 .. m of the chain
    mode_message = LegSolver.mode_message
    check_limits = LegSolver.check_limits
    limit_message = LegSolver.limit_message

    def solve_batch_inverse(self, target, q0):
        """:meth:`solve_inverse` for N states (arrays), each from its start; errors name the state."""
        points, rotations = np.asarray(target[0], float), np.asarray(target[1], float)
        n_states = points.shape[-1]
        starts = np.broadcast_to(np.asarray(q0, float), (self.n_joints, n_states))
        q, kappa, inv = [], [], []
        for k in range(n_states):
            try:
                qk, kk, ik = self.solve_inverse((points[:, k], rotations[:, :, k]), starts[:, k])
            except (IKError, SingularityError) as exc:
                raise type(exc)(f"state {k}: {exc}") from None
            q.append(qk)
            kappa.append(kk)
            inv.append(ik)
        return list(np.array(q).T), np.array(kappa), list(np.array(inv).T)

    def solve_batch(self, target, q0):
        return self.solve_batch_inverse(target, q0)[:2]

    def check_limits_batch(self, q):
        for k in range(np.shape(q[0])[0]):
            try:
                self.check_limits([float(v[k]) for v in q])
            except OutsideLimitsError as exc:
                raise OutsideLimitsError(f"state {k}: {exc}") from None


def full_frame_solvers(definition, values, max_condition):
    """One FullFrameLegSolver per leg of a full-frame definition (its assembly mode not yet fixed), on
    the leg's own chain and limits (asymmetric PKMs) or the shared ones."""
    m = definition.n_leg_joints
    return [FullFrameLegSolver(values.leg_chain(i), m, leg.base_rotation, leg.base_position, leg.coupling,
                               leg.coupling_rotation, i, max_condition, list(values.leg_limits(i) or ())[:m] or None)
            for i, leg in enumerate(values.legs)]
