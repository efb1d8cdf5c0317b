"""Numeric leg inverse kinematics (Newton on the generated coupling-point kinematics).

Each leg solves S_t (R_A x_K(q) + a) = S_t (r_P + R_P p) for its joints q (S_t: the free
translational rows), with the generated Jacobian. Works on Python floats (one state, fast) and
on NumPy arrays (a batch, vectorised across states). The same small explicit 2x2/3x3 solve is
used for both, so there is one code path.

Assembly mode. A leg's IK has several discrete solutions (elbow up/down, the two branches
(q_k, q_k+1) and (q_k + pi, pi - q_k+1) of a universal joint, ...). The mode chosen by ``ik_seed``
at home is fixed by a *branch signature*, a bit mask that is constant along every regular motion
of one branch and differs between branches:

- bit 0: det B > 0, B = S_t R_A dx_K/dq the square free-row leg Jacobian (changes sign only
  where B is singular, so across elbow-type branches);
- bit 1 + m: for the m-th pair of consecutive revolute leg joints (k, k+1) whose axes intersect
  at a point I and are not parallel (a universal joint, found from the chain values, never from
  the robot's name): (z_k x (x_K - I)) . z_k+1 > 0. A universal-joint flip reverses z_k+1 and
  keeps x_K and I, so it flips this bit; the triple product vanishes only when x_K - I lies in
  the plane of the two axes, where the columns z_k x r and z_k+1 x r of the Jacobian are
  parallel (a leg singularity).

A solution whose signature differs from home's is another assembly mode: the solver retries
once from the home solution and otherwise raises an IKError saying so. Optional joint limits
(robot-definition.md ``limits``) are checked on every solution.
"""

import functools
import math

import numpy as np

from pkm_dynamics.core.checks import condition_1norm
from pkm_dynamics.core.errors import IKError, OutsideLimitsError, SingularityError
from pkm_dynamics.definition.parameters import leg_function_suffix, leg_offset
from pkm_dynamics.kinematics.chain import chain_frames
from pkm_dynamics.kinematics.leg_ik import (IK_TOLERANCE, MAX_ITERATIONS, MAX_STEP, newton,  # noqa: F401
                                            PLANE_TOLERANCE, solve_small)


def det_small(b):
    """det of a 2x2 or 3x3 nested list (floats or arrays)."""
    if len(b) == 2:
        return b[0][0] * b[1][1] - b[0][1] * b[1][0]
    (a, bb, c), (d, e, f), (g, h, i) = b
    return a * (e * i - f * h) - bb * (d * i - f * g) + c * (d * h - e * g)


def universal_pairs(rows, tolerance=1e-9):
    """0-based k of the consecutive revolute leg joints (k, k+1) whose axes intersect and are not
    parallel (universal joints): their relative geometry is constant, so q = 0 decides."""
    axes, origins = chain_frames(rows, [0.0] * len(rows))
    scale = 1.0 + sum(abs(row[k]) for row in rows for k in ("b", "d", "r"))
    pairs = []
    for k in range(len(rows) - 1):
        if rows[k]["type"] != "R" or rows[k + 1]["type"] != "R":
            continue
        n = _cross(axes[k], axes[k + 1])
        sin_angle = math.sqrt(_dot(n, n))
        gap = abs(_dot([o1 - o0 for o0, o1 in zip(origins[k], origins[k + 1])], n)) / max(sin_angle, 1e-300)
        if sin_angle > 1e-6 and gap < tolerance * scale:
            pairs.append(k)
    return pairs


@functools.lru_cache(maxsize=16)
def _shared_pairs(rows):
    """universal_pairs of a chain given as hashable rows: every leg of a model has the same chain."""
    return tuple(universal_pairs([dict(row) for row in rows]))


def _cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def leg_ik_binding(definition, leg_index):
    """(name, offset) of the generated ``leg_ik`` of leg ``leg_index``'s structure: the first
    structure's ``leg_ik``, another's ``leg_ik_s<k>`` (asymmetric PKMs); offset the leg's parameter
    offset, its last argument, when its own chain has values (they follow its block), else None."""
    name = "leg_ik" + leg_function_suffix(definition.leg_structure_groups()[leg_index])
    return name, leg_offset(definition, leg_index) if definition.leg_chain_value_entries(leg_index) else None


def leg_ik_function(module, definition, leg_index):
    """The generated ``leg_ik`` of leg ``leg_index``'s structure (:func:`leg_ik_binding`) as
    ``fn(sin, cos, sqrt, q, P)``."""
    name, offset = leg_ik_binding(definition, leg_index)
    fn = getattr(module, name)
    if offset is None:
        return fn
    return lambda sin, cos, sqrt, q, params: fn(sin, cos, sqrt, q, params, offset)


class LegSolver:
    """IK of one leg; ``fn`` is the generated ``leg_ik`` (coupling point and Jacobian in frame A).

    Immutable once the model is built (shared by threads): every call works on its arguments.
    ``chain`` (the leg joints' MDH rows), ``limits`` ((lo, hi) or None per leg joint), ``home``
    (the home solution) and ``branch`` (its signature) are set by :meth:`with_home`.
    """

    def __init__(self, fn, params, base_rotation, base_position, coupling, free_rows, n_joints,
                 leg_index, max_condition, chain=(), limits=None):
        self.fn, self.params = fn, params
        self.base_rotation = [[float(x) for x in row] for row in base_rotation]
        self.base_position = [float(x) for x in base_position]
        self.coupling = [float(x) for x in coupling]
        self.free_rows = list(free_rows)
        self.fixed_rows = [i for i in range(3) if i not in self.free_rows]
        self.n_joints = n_joints
        self.leg = leg_index
        self.max_condition = max_condition
        self.chain = [dict(row) for row in chain]
        self.pairs = list(_shared_pairs(tuple(tuple(sorted(row.items())) for row in self.chain))) if self.chain else []
        self.limits = list(limits) if limits else [None] * n_joints
        self.home, self.branch = None, None

    def with_home(self, home, branch=None):
        """This solver with the assembly mode of the solution ``home`` fixed (checked on every solve).
        ``branch``: its signature as the C kernel's pkm_home computed it (None: computed here)."""
        other = LegSolver.__new__(LegSolver)
        other.__dict__.update(self.__dict__)
        other.home = [float(v) for v in home]
        if branch is None:
            e0, b, x = self._linearise(other.home, [0.0, 0.0, 0.0], math.sin, math.cos, math.sqrt)
            branch = self.signature(other.home, x, b)
        other.branch = int(branch)
        return other

    def start(self, target, seed):
        """The Newton start from an ``ik_seed`` (the leg joints themselves)."""
        return list(seed)

    def target(self, position, rotation):
        """Coupling point in frame 0 for a platform pose (lists of floats or arrays)."""
        p = self.coupling
        return [position[i] + rotation[i][0] * p[0] + rotation[i][1] * p[1] + rotation[i][2] * p[2] for i in range(3)]

    def _linearise(self, q, target, sin, cos, sqrt):
        out = self.fn(sin, cos, sqrt, q, self.params)
        n, ra = self.n_joints, self.base_rotation
        x, jac = out[:3], out[3:]
        e0 = [target[i] - self.base_position[i] - (ra[i][0] * x[0] + ra[i][1] * x[1] + ra[i][2] * x[2])
              for i in range(3)]
        b = [[ra[i][0] * jac[c] + ra[i][1] * jac[n + c] + ra[i][2] * jac[2 * n + c] for c in range(n)]
             for i in self.free_rows]
        return e0, b, x

    def signature(self, q, x, b, sin=math.sin, cos=math.cos):
        """Branch signature of the solution ``q`` with coupling point ``x`` in frame A (see the module docstring)."""
        sig = (det_small(b) > 0) * 1
        if self.pairs:
            axes, origins = chain_frames(self.chain, q, sin, cos)
            for m, k in enumerate(self.pairs):
                r = [x[i] - origins[k + 1][i] for i in range(3)]
                sig = sig + (_dot(_cross(axes[k], r), axes[k + 1]) > 0) * (2 << m)
        return sig

    def branch_names(self, diff):
        """What the bits of ``diff`` (signature XOR home's) mean, for a message."""
        names = ["the sign of det of the leg Jacobian (elbow)"] if diff & 1 else []
        names += [f"the universal joint {k + 1}-{k + 2} branch" for m, k in enumerate(self.pairs) if diff & (2 << m)]
        return " and ".join(names)

    def _linearised_rows(self, target, sin, cos, sqrt):
        """linearise(q) for leg_ik.newton: the free rows of the coupling-point residual, B, (e0, x)."""
        def linearise(q):
            e0, b, x = self._linearise(q, target, sin, cos, sqrt)
            return [e0[i] for i in self.free_rows], b, (e0, x)
        return linearise

    def _newton(self, target, q0):
        """Newton from ``q0`` for one state; (q, residual, e0, b, x) at the last linearisation."""
        q, res, _, b, (e0, x) = newton(self._linearised_rows(target, math.sin, math.cos, math.sqrt), q0, self.leg)
        return q, res, e0, b, x

    def solve(self, target, q0):
        """Newton from ``q0`` for one state (floats); returns (q, κ₁ of B).

        Raises IKError (no convergence, off the motion plane, another assembly mode; the joint
        limits are checked by :meth:`check_limits`), SingularityError (κ₁ of B above max_condition) or
        StateError (overflow).
        """
        q, kappa, _ = self.solve_inverse(target, q0)
        return q, kappa

    def solve_inverse(self, target, q0):
        """:meth:`solve`, returning (q, κ₁ of B, B⁻¹ row-major): the inverse formed for the condition
        check, which the generated platform_wrench and inverse_jacobian take (argument B)."""
        q, res, e0, b, x = self._newton(target, q0)
        if not res < IK_TOLERANCE:
            raise IKError(f"leg {self.leg + 1}: inverse kinematics did not converge (residual {res:.3g} m): "
                          "pose outside the workspace or at a leg singularity")
        off = max((abs(e0[i]) for i in self.fixed_rows), default=0.0)
        if off > PLANE_TOLERANCE:
            raise IKError(f"leg {self.leg + 1}: the coupling point cannot reach the pose "
                          f"(residual {off:.3g} m in a direction the leg cannot move)")
        _, inv = solve_small(b, [0.0] * self.n_joints)
        kappa = condition_1norm(b, inv)
        if not kappa <= self.max_condition:
            raise SingularityError(f"leg {self.leg + 1}: leg Jacobian is singular or ill-conditioned "
                                   f"(condition {kappa:.3g} > {self.max_condition:.3g})")
        if self.branch is not None:
            diff = self.signature(q, x, b) ^ self.branch
            if diff:      # Newton jumped to another branch: try once from the home solution
                q2, res2, _, b2, x2 = self._newton(target, self.home)
                if res2 < IK_TOLERANCE and self.signature(q2, x2, b2) == self.branch:
                    _, inv = solve_small(b2, [0.0] * self.n_joints)
                    kappa2 = condition_1norm(b2, inv)
                    if kappa2 <= self.max_condition:
                        return q2, kappa2, [v for row in inv for v in row]
                raise IKError(self.mode_message(diff))
        return q, kappa, [v for row in inv for v in row]

    def mode_message(self, diff, state=None):
        where = "" if state is None else f", state {state}"
        return (f"leg {self.leg + 1}{where}: the pose is reachable only in another assembly mode "
                f"({self.branch_names(diff)} differs from the mode of ik_seed at home)")

    def check_limits(self, q):
        """OutsideLimitsError (an IKError) if ``q`` (floats) violates a joint limit. Called by the model after
        the whole state is known to be regular, in the same order as the C evaluator."""
        for j, (lim, v) in enumerate(zip(self.limits, q)):
            if lim is not None and not lim[0] <= v <= lim[1]:
                raise OutsideLimitsError(self.limit_message(j, v))

    def limit_message(self, j, v, state=None):
        lo, hi = self.limits[j]
        what, unit = ("stroke", "m") if self.chain and self.chain[j]["type"] == "P" else ("angle", "rad")
        rel = f"> {hi:.3g}" if v > hi else f"< {lo:.3g}"
        where = "" if state is None else f"state {state}: "
        return (f"{where}outside the workspace: leg {self.leg + 1} joint {j + 1} {what} {v:.3g} {rel} "
                f"(limits [{lo:.6g}, {hi:.6g}] {unit})")

    def _newton_batch(self, target, q0):
        q, res, err, b, (e0, x) = newton(self._linearised_rows(target, np.sin, np.cos, np.sqrt), q0, self.leg,
                                         batch=True)
        with np.errstate(all="ignore"):
            _, inv = solve_small(b, err)
            kappa = condition_1norm(b, inv)
        return q, res, e0, b, x, kappa, [v for row in inv for v in row]

    def _signature_batch(self, q, x, b):
        with np.errstate(all="ignore"):
            return np.asarray(self.signature(q, x, b, np.sin, np.cos)) * np.ones(np.shape(q[0]), dtype=int)

    def solve_batch(self, target, q0):
        """Newton for N states at once (arrays); states that fail raise with the first index.
        Returns (q, κ₁); :meth:`solve_batch_inverse` also B⁻¹."""
        return self.solve_batch_inverse(target, q0)[:2]

    def solve_batch_inverse(self, target, q0):
        """:meth:`solve_batch` returning (q, κ₁, B⁻¹ row-major), arrays over the N states."""
        q, res, e0, b, x, kappa, inv = self._newton_batch(target, q0)
        n_states = np.shape(res)[0] if np.ndim(res) else 1
        if self.branch is not None:
            wrong = (self._signature_batch(q, x, b) != self.branch) & (res < IK_TOLERANCE)
            if np.any(wrong):      # as for one state: those states once more from the home solution
                redo = self._newton_batch(target, [np.full(n_states, v) for v in self.home])
                good = wrong & (redo[1] < IK_TOLERANCE) & (self._signature_batch(redo[0], redo[4], redo[3])
                                                           == self.branch)
                q = [np.where(good, a, c) for a, c in zip(redo[0], q)]
                e0 = [np.where(good, a, c) for a, c in zip(redo[2], e0)]
                b = [[np.where(good, a, c) for a, c in zip(ra, rc)] for ra, rc in zip(redo[3], b)]
                x = [np.where(good, a, c) for a, c in zip(redo[4], x)]
                kappa = np.where(good, redo[5], kappa)
                inv = [np.where(good, a, c) for a, c in zip(redo[6], inv)]
        bad = ~(res < IK_TOLERANCE)
        if np.any(bad):
            k = int(np.argmax(bad))
            raise IKError(f"leg {self.leg + 1}, state {k}: inverse kinematics did not converge (residual "
                          f"{float(res[k]):.3g} m): pose outside the workspace or at a leg singularity")
        off = np.max([np.abs(e0[i]) for i in self.fixed_rows], axis=0) if self.fixed_rows else np.zeros_like(res)
        if np.any(off > PLANE_TOLERANCE):
            k = int(np.argmax(off))
            raise IKError(f"leg {self.leg + 1}, state {k}: the coupling point cannot reach the pose "
                          f"(residual {float(off[k]):.3g} m in a direction the leg cannot move)")
        if np.any(~(kappa <= self.max_condition)):
            k = int(np.argmax(~(kappa <= self.max_condition)))
            raise SingularityError(f"leg {self.leg + 1}, state {k}: leg Jacobian is singular or ill-conditioned "
                                   f"(condition {float(kappa[k]):.3g} > {self.max_condition:.3g})")
        if self.branch is not None:
            diff = self._signature_batch(q, x, b) ^ self.branch
            if np.any(diff):
                k = int(np.argmax(diff != 0))
                raise IKError(self.mode_message(int(diff[k]), state=k))
        return q, kappa, inv

    def check_limits_batch(self, q):
        """check_limits for N solutions (arrays); the error names the first state."""
        for j, lim in enumerate(self.limits):
            if lim is not None:
                out = ~((q[j] >= lim[0]) & (q[j] <= lim[1]))
                if np.any(out):
                    k = int(np.argmax(out))
                    raise OutsideLimitsError(self.limit_message(j, float(q[j][k]), state=k))
