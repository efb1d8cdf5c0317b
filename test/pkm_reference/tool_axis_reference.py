"""Independent reference of a 3T2R platform (dependent rotation about the tool axis): states from
a loop closure of its own and the inverse dynamics by Pinocchio, sharing no code with the runtime.

- States (:meth:`ToolAxisReference.closed_pose`, :meth:`state`): the pose p(t) and a tilt-only
  orientation R_in(t) = Rz(φ) Ry(θ) Rz(−φ) (tilt-and-torsion angles with zero torsion) are given;
  scipy's least_squares solves the rotation ψ about the tool axis and all chain joints of every
  leg together (R = R_in Rz(ψ), each leg's last frame at B_i with the coupling orientation; Pinocchio
  forward kinematics). ω and ω̇ come from central finite differences (8th order) of the closed R(t),
  the model's inputs ω_in = z × ż and ω̇_in = z × z̈ from those of the tool axis z(t) = R_in(t) e_z.
- Efforts (:meth:`inverse_dynamics`): per leg q̇ = J⁺ [v + ω×r; ω], q̈ from the classical
  acceleration, RNEA τ_j (pinocchio_reference.ReferenceModel's leg models); the platform by
  Newton–Euler; τ_s6 = w_P + Σ K_jᵀ τ_j. The actuators and the legs' common constraint wrench w_c
  (the leg's reaction that does no work on any motion the legs allow: G_1ᵀ n_1, n_1 spanning the
  left null space of leg 1's frame Jacobian) balance it: [J_a6ᵀ  w_c] [τ_a; f_c] = τ_s6. No
  projection onto free coordinates, no dependent-rate formula.
"""

import numpy as np
import pinocchio as pin
from scipy.optimize import least_squares

from pkm_reference.pinocchio_reference import ReferenceModel, _rz

# central differences of 8th order: first and second derivative weights for offsets -4 .. 4
D1 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])
D2 = np.array([-1 / 560, 8 / 315, -1 / 5, 8 / 5, -205 / 72, 8 / 5, -1 / 5, 8 / 315, -1 / 560])
STEP = 0.01


def _ry(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _vee(m):
    return np.array([m[2, 1] - m[1, 2], m[0, 2] - m[2, 0], m[1, 0] - m[0, 1]]) / 2.0


class ToolAxisReference(ReferenceModel):
    """The Pinocchio reference of a 3T2R definition, all six twist rows (full-frame legs)."""

    def __init__(self, definition, values=None):
        super().__init__(definition, values)
        self.cols = list(range(6))
        self.trows = [0, 1, 2]
        self.last = (0.0, [np.array(q) for q in self.q_home], self.home_position, self.home_rotation)
        self._closed = {}       # (trajectory, t) -> closed_pose: the finite differences share their poses

    # ---------------------------------------------------------------- loop closure
    def _residuals(self, x, position, rotation_in):
        rot = rotation_in @ _rz(x[0])
        out = []
        for i, leg in enumerate(self.legs):
            q = x[1 + i * self.n:1 + (i + 1) * self.n]
            pin.framesForwardKinematics(leg.model, leg.data, q)
            pose = leg.data.oMf[leg.frame]
            out.append(position + rot @ leg.coupling - pose.translation)
            out.append(pin.log3(rot @ leg.frame_rotation @ pose.rotation.T))
        return np.concatenate(out)

    def _solve(self, position, rotation_in):
        psi, q, _, _ = self.last
        x0 = np.concatenate([[psi]] + list(q))
        sol = least_squares(self._residuals, x0, args=(position, rotation_in), method="lm",
                            xtol=1e-15, ftol=1e-15, gtol=1e-15)
        res = np.max(np.abs(self._residuals(sol.x, position, rotation_in)))
        return sol.x, res

    def closed_pose(self, position, rotation_in, steps=8):
        """(ψ, R, q (n_legs, n)) of the loop closure, continued from the last closed pose (in
        ``steps`` steps of position and R_in when one least-squares run does not converge)."""
        position = np.asarray(position, float)
        x, res = self._solve(position, rotation_in)
        if not res < 1e-13:
            _, _, p0, r0 = self.last
            for k in range(1, steps + 1):
                t = k / steps
                r_t = r0 @ pin.exp3(t * pin.log3(r0.T @ rotation_in))
                p_t = p0 + t * (position - p0)
                x, res = self._solve(p_t, r_t)
                self.last = (x[0], list(x[1:].reshape(len(self.legs), self.n)), p_t, r_t)
        if not res < 1e-13:
            raise RuntimeError(f"reference loop closure failed (residual {res:.3g})")
        q = x[1:].reshape(len(self.legs), self.n)
        self.last = (x[0], list(q), position, rotation_in)
        return x[0], rotation_in @ _rz(x[0]), q

    def state(self, trajectory, t):
        """One closed state: dict of position, v, a (analytic), the tilt-only R_in, ψ, R, q, ω, ω̇
        (finite differences of R), and the model's inputs ω_in, ω̇_in (ω, ω̇ without the tool-axis part)."""
        rots = [self._closed_at(trajectory, t + k * STEP)[1] for k in range(-4, 5)]
        p, v, a, r_in = trajectory(t)
        psi, rot, q = self._closed_at(trajectory, t)
        r_dot = sum(c * r for c, r in zip(D1, rots)) / STEP
        r_ddot = sum(c * r for c, r in zip(D2, rots)) / STEP ** 2
        w = _vee(r_dot @ rot.T)
        dw = _vee(r_ddot @ rot.T + r_dot @ r_dot.T)
        axes = [trajectory(t + k * STEP)[3][:, 2] for k in range(-4, 5)]      # the tool path z(t)
        z = r_in[:, 2]
        z_dot, z_ddot = sum(c * a for c, a in zip(D1, axes)) / STEP, sum(c * a for c, a in zip(D2, axes)) / STEP ** 2
        return {"position": p, "v": v, "a": a, "rotation_in": r_in, "torsion": psi, "rotation": rot, "q": q,
                "w": w, "dw": dw, "w_in": np.cross(z, z_dot), "dw_in": np.cross(z, z_ddot)}

    def _closed_at(self, trajectory, t):
        key = (id(trajectory), round(t / STEP))
        if key not in self._closed or abs(key[1] * STEP - t) > 1e-12:
            p, _, _, r_in = trajectory(t)
            if abs(key[1] * STEP - t) > 1e-12:
                return self.closed_pose(p, r_in)
            self._closed[key] = self.closed_pose(p, r_in)
        return self._closed[key]

    # ---------------------------------------------------------------- dynamics
    def inverse_dynamics_closed(self, s):
        """Reference results of a closed state ``s`` (:meth:`state`)."""
        rot, v, w, a, dw = s["rotation"], s["v"], s["w"], s["a"], s["dw"]
        tau_s = self.platform_wrench_newton_euler(s["position"], rot, v, w, a, dw)
        jinv, qd_all, qdd_all = np.zeros((len(self.legs), 6)), np.zeros_like(s["q"]), np.zeros_like(s["q"])
        constraint = None
        for i, leg in enumerate(self.legs):
            q, r = s["q"][i], rot @ leg.coupling
            jr, kmat = self._leg_terms(i, q, r)
            qd, qdd = self._leg_motion(leg, q, jr, r, v, w, a, dw)
            tau_s = tau_s + kmat.T @ pin.rnea(leg.model, leg.data, q, qd, qdd)
            jinv[i], qd_all[i], qdd_all[i] = kmat[leg.active], qd, qdd
            if constraint is None:
                g = np.block([[np.eye(3), -np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])],
                              [np.zeros((3, 3)), np.eye(3)]])
                constraint = g.T @ np.linalg.svd(jr)[0][:, -1]
        x = np.linalg.solve(np.column_stack([jinv.T, constraint]), tau_s)
        sdot = np.concatenate([v, w])
        return {"actuator_efforts": x[:-1], "full_wrench": tau_s, "actuator_velocities": jinv @ sdot,
                "leg_joint_velocities": qd_all, "leg_joint_accelerations": qdd_all, "power": float(tau_s @ sdot)}


class TiltTrajectory:
    """p(t) = home + a sin(ω t + φ) per axis, tool axis from tilt-only R_in = Rz(φ(t)) Ry(θ(t)) Rz(−φ(t)),
    θ(t) between 0.2 and 1 times ``tilt``, the tilt direction φ(t) = ``direction`` ± ``spread``.

    The defaults keep the 5-RRRPR test robot (test/robots/t2r/5RRRPR.yaml) in the assembly mode of
    its home (det J_s^qa of home's sign, κ₁ ≤ 1e3 along t ∈ [0, 2.6] s for seed 4, tilt 0.15 and
    0.2): its parallel singularity det J_s^qa = 0 lies 0.06-0.1 rad of tilt from home for tilt
    directions near φ = 0 (tilts about y), beyond 0.25 rad near φ = π/2 (tilts about −x); between
    them (φ = 2.2 ± 0.6) the dependent torsion is far from zero (tilts about both axes at once)."""

    def __init__(self, home, amplitude=0.02, tilt=0.15, seed=0, direction=2.2, spread=0.6):
        rng = np.random.default_rng(seed)
        self.home = np.asarray(home, float)
        self.amp = amplitude * rng.uniform(0.5, 1.0, 3)
        self.freq = rng.uniform(0.8, 2.0, 5)
        self.phase = rng.uniform(0, 2 * np.pi, 5)
        self.tilt, self.direction, self.spread = tilt, direction, spread

    def __call__(self, t):
        f, ph = self.freq, self.phase
        arg = f[:3] * t + ph[:3]
        p = self.home + self.amp * np.sin(arg)
        v = self.amp * f[:3] * np.cos(arg)
        a = -self.amp * f[:3] ** 2 * np.sin(arg)
        theta = self.tilt * (0.6 + 0.4 * np.sin(f[3] * t + ph[3]))
        phi = self.direction + self.spread * np.sin(f[4] * t + ph[4])
        return p, v, a, _rz(phi) @ _ry(theta) @ _rz(-phi)
