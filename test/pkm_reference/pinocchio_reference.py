r"""Independent numeric inverse dynamics of a PKM with Pinocchio (validation reference).

Built from the robot definition's *numbers* only (``RobotDefinition.values()``); it shares no
code with the symbolic generator or the runtime. Each leg is a serial Pinocchio model made from the
MDH rows (Khalil–Kleinfinger: ``T = Rz(gamma) Tz(b) Rx(alpha) Tx(d) Rz(theta) Tz(r)``, the joint
variable added to theta (R) or r (P); since Rz(theta) and Tz(r) commute with the joint motion, the
fixed placement is the whole row and the joint is a Pinocchio RZ/PZ joint), the first placement
premultiplied by the leg base frame A_i. Leg joint rates and accelerations come from the platform
motion through the coupling point (numeric IK, leg Jacobian, classical acceleration), leg joint
torques from RNEA, the platform from Newton–Euler, and everything is combined by virtual power:

    q_j' = K_j s',   tau_s = w_P + sum_j K_j^T tau_j,   q_a' = J^-1 s',   tau_a = J^-T \ tau_s

with one row of J^-1 per actuator (a leg's active joints, in their order); with more actuators
than DOF (actuation redundancy) tau_a is the minimum-norm solution of J^-T tau_a = tau_s (lstsq)

with s' the free components of [v; omega] (frame 0, moment about the origin of P). A full-frame
leg (``coupling_euler``) is the whole chain, massless after the coupling joint, whose last frame is
fixed to the platform: its IK solves position and orientation of that frame, and
K_j = J⁺ [I, -skew(r); 0, I] from its 6 x n frame Jacobian J (results: all chain joints). A leg
of an asymmetric PKM is built from its own MDH rows and link bodies when it has them.

Never imported by the library itself (Pinocchio is a test dependency).
"""

import numpy as np
import pinocchio as pin

AXES = ("x", "y", "z", "rx", "ry", "rz")
IK_TOL = 1e-13          # m, coupling-point position residual
IK_MAX_ITER = 60
HOMOTOPY_STEPS = 4


class ReferenceError_(RuntimeError):
    """The reference could not evaluate a state (IK failure, singular Jacobian, bad input)."""


def _skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _rz(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _rx(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def mdh_transform(row):
    """SE3 of one MDH row with the joint variable at zero."""
    ez = np.array([0.0, 0.0, 1.0])
    ex = np.array([1.0, 0.0, 0.0])
    t = (pin.SE3(_rz(row["gamma"]), np.zeros(3)) * pin.SE3(np.eye(3), row["b"] * ez)
         * pin.SE3(_rx(row["alpha"]), np.zeros(3)) * pin.SE3(np.eye(3), row["d"] * ex)
         * pin.SE3(_rz(row["theta"]), np.zeros(3)) * pin.SE3(np.eye(3), row["r"] * ez))
    return t


def quat_xyzw_to_matrix(q):
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q)
    if not np.isfinite(n) or abs(n - 1.0) > 1e-6:
        raise ReferenceError_(f"quaternion is not unit (norm {n})")
    x, y, z, w = q / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _slerp_rotation(r0, r1, t):
    """r0 · exp(t · log(r0ᵀ r1))."""
    return r0 @ pin.exp3(t * pin.log3(r0.T @ r1))


class _Leg:
    def __init__(self, chain, n, links, leg, gravity, full_frame=False):
        """``n`` joints (the leg joints, or all chain rows of a full-frame leg, whose rows from
        ``len(links)`` on are massless and whose frame "coupling" is then the last frame)."""
        self.model = pin.Model()
        parent = 0
        for j in range(n):
            row = chain[j]
            placement = mdh_transform(row)
            if j == 0:
                placement = pin.SE3(leg.base_rotation, leg.base_position) * placement
            jm = pin.JointModelRZ() if row["type"] == "R" else pin.JointModelPZ()
            jid = self.model.addJoint(parent, jm, placement, f"q{j + 1}")
            if j < len(links):
                body = links[j]
                self.model.appendBodyToJoint(jid, pin.Inertia(body.mass, np.array(body.com),
                                                              np.array(body.inertia)), pin.SE3.Identity())
            parent = jid
        # coupling point: origin of frame coupling_joint (independent of its joint variable); for a
        # full-frame leg the last frame itself, which is fixed to the platform
        placement = pin.SE3.Identity() if full_frame else mdh_transform(chain[n])
        self.frame = self.model.addFrame(pin.Frame("coupling", parent, placement, pin.FrameType.OP_FRAME))
        self.full_frame = full_frame
        self.frame_rotation = None if leg.coupling_rotation is None else np.asarray(leg.coupling_rotation, float)
        self.model.gravity = pin.Motion(np.asarray(gravity, dtype=float), np.zeros(3))
        self.data = self.model.createData()
        self.n = n
        self.active = None if leg.active_joint is None else leg.active_joint - 1     # None: a passive leg
        self.coupling = np.asarray(leg.coupling, dtype=float)
        self.seed = np.asarray(leg.ik_seed, dtype=float)

    def point(self, q):
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[self.frame].translation.copy()

    def jacobian(self, q):
        """3 x n linear Jacobian of the coupling point, frame 0."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, self.frame, pin.LOCAL_WORLD_ALIGNED)[:3].copy()

    def frame_jacobian(self, q):
        """6 x n Jacobian of the coupling frame (linear velocity of its origin; angular), frame 0."""
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, self.frame, pin.LOCAL_WORLD_ALIGNED).copy()

    def frame_newton(self, q, target, rotation):
        """Gauss-Newton on position and orientation of the coupling frame (full-frame legs)."""
        q = np.array(q, dtype=float)
        err = np.inf
        for _ in range(IK_MAX_ITER):
            pin.framesForwardKinematics(self.model, self.data, q)
            pose = self.data.oMf[self.frame]
            e = np.concatenate([target - pose.translation, pin.log3(rotation @ pose.rotation.T)])
            err = np.linalg.norm(e)
            if err < IK_TOL:
                return q, err, e
            q = q + np.linalg.lstsq(self.frame_jacobian(q), e, rcond=None)[0]
        return q, err, e

    def newton(self, q, target, rows):
        q = np.array(q, dtype=float)
        err = np.inf
        for _ in range(IK_MAX_ITER):
            e = target - self.point(q)
            err = np.linalg.norm(e[rows])
            if err < IK_TOL:
                return q, err, e
            j = self.jacobian(q)[rows]
            q = q + np.linalg.solve(j, e[rows])
        e = target - self.point(q)
        return q, np.linalg.norm(e[rows]), e


class ReferenceModel:
    """Pinocchio-based inverse dynamics of one dimensioning (``values``) of a robot definition."""

    def __init__(self, definition, values=None):
        self.definition = definition
        self.values = values if values is not None else definition.values()
        v = self.values
        self.dof = tuple(definition.platform_dof)
        self.cols = [AXES.index(c) for c in self.dof]
        self.trows = [i for i in self.cols if i < 3]
        self.full_frame = v.legs[0].coupling_rotation is not None
        self.n = len(v.chain) if self.full_frame else definition.coupling_joint - 1
        # asymmetric PKMs: a leg's own chain rows and links (its LegValues) replace the shared ones
        self.legs = [_Leg(v.chain if leg.chain is None else leg.chain, self.n,
                          v.links if leg.links is None else leg.links, leg, v.gravity, self.full_frame)
                     for leg in v.legs]
        self.actives = [[j - 1 for j in leg.active_joints] for leg in definition.legs]   # per leg, 0-based
        self.home_position = np.asarray(v.home_position, dtype=float)
        self.home_rotation = np.asarray(v.home_rotation, dtype=float)
        self.q_home = []
        for i, leg in enumerate(self.legs):
            target = self.home_position + self.home_rotation @ leg.coupling
            if self.full_frame and len(leg.seed) != self.n:
                raise ReferenceError_(f"leg {i + 1}: the reference needs an ik_seed of all {self.n} chain joints")
            q, err, _ = (leg.frame_newton(leg.seed, target, self.home_rotation @ leg.frame_rotation)
                         if self.full_frame else leg.newton(leg.seed, target, self.trows))
            if not err < IK_TOL:
                raise ReferenceError_(f"leg {i + 1}: IK does not converge at home from ik_seed (residual {err:.3g} m)")
            self.q_home.append(q)

    # ------------------------------------------------------------------ kinematics
    def check_pose(self, position, rotation, tol=1e-9):
        fixed = [i for i in range(3) if i not in self.cols]
        if fixed and np.max(np.abs(np.asarray(position)[fixed] - self.home_position[fixed])) > tol:
            raise ReferenceError_("position violates the reduced DOF (non-free coordinates differ from home)")
        rfree = [i - 3 for i in self.cols if i >= 3]
        if len(rfree) < 3:
            rel = pin.log3(self.home_rotation.T @ rotation) if len(rfree) == 0 else \
                pin.log3(rotation @ self.home_rotation.T)
            mask = np.ones(3, bool)
            mask[rfree] = False
            if np.max(np.abs(rel[mask]), initial=0.0) > tol:
                raise ReferenceError_("orientation violates the reduced DOF")

    def leg_ik(self, position, rotation, steps=HOMOTOPY_STEPS):
        """Leg joint positions (n_legs, n) by Newton, continued from the home solution."""
        position = np.asarray(position, dtype=float)
        rotation = np.asarray(rotation, dtype=float)
        out = np.zeros((len(self.legs), self.n))
        for i, leg in enumerate(self.legs):
            q = self.q_home[i]
            for k in range(1, steps + 1):
                t = k / steps
                p_t = self.home_position + t * (position - self.home_position)
                r_t = _slerp_rotation(self.home_rotation, rotation, t)
                if self.full_frame:
                    q, err, e = leg.frame_newton(q, p_t + r_t @ leg.coupling, r_t @ leg.frame_rotation)
                else:
                    q, err, e = leg.newton(q, p_t + r_t @ leg.coupling, self.trows)
                if not err < IK_TOL:
                    raise ReferenceError_(f"leg {i + 1}: IK failed (residual {err:.3g} m)")
            if np.max(np.abs(e)) > 1e-9:
                raise ReferenceError_(f"leg {i + 1}: coupling point off the leg's motion space ({e})")
            out[i] = q
        return out

    def _leg_terms(self, i, q, r):
        """Leg Jacobian rows and K_j = dq_j/ds (n x dof) for coupling vector r = R c_i (frame 0);
        full-frame legs: the 6 x n frame Jacobian and K_j = J⁺ G (G the rigid-body transfer)."""
        leg = self.legs[i]
        if self.full_frame:
            jr = leg.frame_jacobian(q)
            g = np.block([[np.eye(3), -_skew(r)], [np.zeros((3, 3)), np.eye(3)]])[:, self.cols]
            return jr, np.linalg.lstsq(jr, g, rcond=None)[0]
        jr = leg.jacobian(q)[self.trows]
        js = np.hstack([np.eye(3), -_skew(r)])[np.ix_(self.trows, self.cols)]
        return jr, np.linalg.solve(jr, js)

    def _sdot(self, v, w):
        return np.concatenate([np.asarray(v, float), np.asarray(w, float)])[self.cols]

    # ------------------------------------------------------------------ dynamics
    def platform_wrench_newton_euler(self, position, rotation, v, w, a, dw):
        """Full 6-vector [F; M about P origin] (frame 0) the platform needs, gravity included."""
        p = self.values.platform
        rc = rotation @ p.com
        ic = rotation @ p.inertia @ rotation.T
        a_c = a + np.cross(dw, rc) + np.cross(w, np.cross(w, rc))
        f = p.mass * (a_c - self.values.gravity)
        m = ic @ dw + np.cross(w, ic @ w) + np.cross(rc, f)
        return np.concatenate([f, m])

    def inverse_dynamics(self, position, quat_xyzw, v, w, a, dw):
        position = np.asarray(position, dtype=float)
        rotation = quat_xyzw_to_matrix(quat_xyzw)
        v, w, a, dw = (np.asarray(x, dtype=float) for x in (v, w, a, dw))
        for name, x in (("linear velocity", v), ("angular velocity", w),
                        ("linear acceleration", a), ("angular acceleration", dw)):
            full = np.zeros(6)
            off = 0 if name.startswith("linear") else 3
            full[off:off + 3] = x
            mask = np.ones(6, bool)
            mask[self.cols] = False
            if np.max(np.abs(full[mask]), initial=0.0) > 1e-9:
                raise ReferenceError_(f"{name} has components in non-free directions")
        self.check_pose(position, rotation)
        q_all = self.leg_ik(position, rotation)
        sdot = self._sdot(v, w)
        tau_s = self.platform_wrench_newton_euler(position, rotation, v, w, a, dw)[self.cols]
        w_platform = tau_s.copy()
        jinv = np.zeros((sum(len(a) for a in self.actives), len(self.cols)))
        rows = np.cumsum([0] + [len(a) for a in self.actives])
        qd_all = np.zeros_like(q_all)
        qdd_all = np.zeros_like(q_all)
        tau_legs = np.zeros_like(q_all)
        for i, leg in enumerate(self.legs):
            q = q_all[i]
            r = rotation @ leg.coupling
            jr, kmat = self._leg_terms(i, q, r)
            qd, qdd = self._leg_motion(leg, q, jr, r, v, w, a, dw)
            tau = pin.rnea(leg.model, leg.data, q, qd, qdd).copy()
            tau_s += kmat.T @ tau
            jinv[rows[i]:rows[i + 1]] = kmat[self.actives[i]]
            qd_all[i], qdd_all[i], tau_legs[i] = qd, qdd, tau
        tau_a = (np.linalg.solve(jinv.T, tau_s) if jinv.shape[0] == jinv.shape[1] else
                 np.linalg.lstsq(jinv.T, tau_s, rcond=None)[0])
        return {
            "actuator_efforts": tau_a,
            "platform_wrench": tau_s,
            "platform_wrench_platform_only": w_platform,
            "leg_joint_positions": q_all,
            "leg_joint_velocities": qd_all,
            "leg_joint_accelerations": qdd_all,
            "leg_joint_torques": tau_legs,
            "actuator_positions": np.array([q_all[i, j] for i, a in enumerate(self.actives) for j in a]),
            "actuator_velocities": jinv @ sdot,
            "inverse_jacobian": jinv,
        }

    def _leg_motion(self, leg, q, jr, r, v, w, a, dw):
        """Leg joint rates and accelerations from the platform motion (classical acceleration of the
        coupling point, or of the coupling frame for full-frame legs)."""
        v_k = v + np.cross(w, r)
        a_k = a + np.cross(dw, r) + np.cross(w, np.cross(w, r))
        if self.full_frame:
            qd = np.linalg.lstsq(jr, np.concatenate([v_k, w]), rcond=None)[0]
        else:
            qd = np.linalg.solve(jr, v_k[self.trows])
        pin.forwardKinematics(leg.model, leg.data, q, qd, np.zeros(self.n))
        pin.updateFramePlacements(leg.model, leg.data)
        a0 = pin.getFrameClassicalAcceleration(leg.model, leg.data, leg.frame, pin.LOCAL_WORLD_ALIGNED)
        if self.full_frame:
            return qd, np.linalg.lstsq(jr, np.concatenate([a_k - a0.linear, dw - a0.angular]), rcond=None)[0]
        return qd, np.linalg.solve(jr, (a_k - a0.linear)[self.trows])

    def energy(self, q_legs, qd_legs, position, rotation, v, w):
        """(T, U): kinetic and potential energy of all leg bodies and the platform."""
        t_kin = 0.0
        u_pot = 0.0
        for i, leg in enumerate(self.legs):
            t_kin += pin.computeKineticEnergy(leg.model, leg.data, np.asarray(q_legs[i], float),
                                              np.asarray(qd_legs[i], float))
            u_pot += pin.computePotentialEnergy(leg.model, leg.data, np.asarray(q_legs[i], float))
        p = self.values.platform
        rotation = np.asarray(rotation, float)
        rc = rotation @ p.com
        v_c = np.asarray(v, float) + np.cross(w, rc)
        ic = rotation @ p.inertia @ rotation.T
        t_kin += 0.5 * p.mass * v_c @ v_c + 0.5 * np.asarray(w) @ ic @ np.asarray(w)
        u_pot += -p.mass * self.values.gravity @ (np.asarray(position, float) + rc)
        return t_kin, u_pot

    # ------------------------------------------------------------------ diagnostics
    def conditioning(self, position=None, rotation=None):
        """Condition numbers (per-leg Jacobians, overall inverse Jacobian) at a pose (default home)."""
        position = self.home_position if position is None else np.asarray(position, float)
        rotation = self.home_rotation if rotation is None else np.asarray(rotation, float)
        q_all = self.leg_ik(position, rotation)
        conds, jinv = [], []
        for i, leg in enumerate(self.legs):
            jr, kmat = self._leg_terms(i, q_all[i], rotation @ leg.coupling)
            conds.append(np.linalg.cond(jr))
            jinv += list(kmat[self.actives[i]])
        return np.array(conds), float(np.linalg.cond(np.array(jinv))), q_all
