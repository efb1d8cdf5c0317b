"""Simulation: integrate the forward dynamics under a controller (a plant to tune controllers on).

State: position r_P and orientation q (unit quaternion x, y, z, w) of P in frame 0, twist [v; ω]
in frame 0 (robot-definition.md). One step of length dt is the classical RK4 on (r_P, v, ω) and
its Lie-group form (Runge–Kutta–Munthe-Kaas) on the orientation: the stages live in the rotation
vector θ of R = exp([θ]×) R_n around the step's start, θ̇ = dexp⁻¹(θ) ω, and the step ends with
q_{n+1} = exp_q(θ_{n+1}) ⊗ q_n, renormalised. So the orientation never leaves SO(3), and for
reduced-DOF robots the non-free coordinates stay exactly where they are (their rates are zero).

3T2R platforms (robot-definition.md, "3T2R platforms"): the state is the closed one, the
orientation R = R_in Rz(ψ) with the dependent torsion ψ and the full ω = ω_in + λ z; each stage
hands the model its tool-axis inputs (R, ω − (ω·z) z), integrates the full ω̇ it gets back, and each
step starts from its state put back on the legs' loop closure (R and ω as the closure gives them:
a projection that removes the integrator's drift off the constraint). The initial state may give ω
with or without its dependent part λ z along the tool axis; any other component along z is refused.

The leg joints come from the IK of every stage, warm-started from the previous one (one
:class:`~pkm_dynamics.runtime.model.Data` for the whole run). The run stops cleanly, with the time and the
reason, when the model refuses a state (IK failure or another assembly mode: ``ik_failure``;
singular leg or inverse Jacobian: ``singular``; a state outside the DOF or the joint limits:
the model's reason), the controller returns unusable efforts (``invalid_effort``) or the platform
leaves the robot's reach (``outside_workspace``, :func:`workspace_radius`).

``effort_fn(t, state) -> τ_a`` is the controller; it sees a :class:`SimState` (the platform state
plus the actuator and leg joint positions and velocities of the current stage). By default it is
evaluated at every RK4 stage (a continuous-time controller); ``zero_order_hold=True`` samples it
once per step and holds the efforts, as a digital controller running at 1/dt would.
Built-in controllers: :func:`feedforward`, :func:`pd` (actuator space, with or without the
feedforward), :func:`computed_torque` (task space).
"""

from dataclasses import dataclass
import math
import sys
import types

import numpy as np

from pkm_dynamics.core.checks import dependent_torsion, free_masks, unit_quaternion
from pkm_dynamics.core.errors import PkmDynamicsError, StateError
from pkm_dynamics.core.rotations import quaternion_to_matrix
from pkm_dynamics.kinematics.trajectory import trajectory_at
from pkm_dynamics.runtime.forward import (accelerations, kinetic_energy, on_closure, prepare, solve_accelerations,
                                          tool_axis_velocity, wrench_rows)

TOOL_AXIS_RATE_TOLERANCE = 1e-9    # rad/s: an initial ω·z neither 0 nor the dependent rate λ is refused

MAX_STEPS = 10_000_000


@dataclass
class SimState:
    """What a controller sees at time t (frame 0, SI units)."""

    t: float
    position: np.ndarray
    quaternion: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray
    actuator_positions: np.ndarray = None
    actuator_velocities: np.ndarray = None
    leg_joint_positions: np.ndarray = None
    leg_joint_velocities: np.ndarray = None


@dataclass
class SimulationResult:
    """Samples at t_k = k dt up to the last good state; ``reason`` is 'completed' or why it stopped."""

    t: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray
    linear_acceleration: np.ndarray
    angular_acceleration: np.ndarray
    actuator_efforts: np.ndarray       # the efforts at the start of each step
    actuator_positions: np.ndarray
    actuator_velocities: np.ndarray
    leg_joint_positions: np.ndarray
    kinetic_energy: np.ndarray         # ½ ṡᵀ M ṡ
    reason: str
    message: str

    @property
    def completed(self):
        return self.reason == "completed"

    @property
    def stop_time(self):
        return float(self.t[-1])


# ---- quaternions (x, y, z, w) on the Lie group; matrices are rotations.py's ------------------------


def quaternion_multiply(a, b):
    """a ⊗ b (the rotation b, then a) for xyzw quaternions."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def quaternion_exp(theta):
    """Unit quaternion of the rotation vector θ (rad)."""
    angle = math.sqrt(float(theta @ theta))
    half = 0.5 * angle
    k = 0.5 - angle * angle / 48.0 if angle < 1e-4 else math.sin(half) / angle   # sin(|θ|/2)/|θ|
    return np.array([k * theta[0], k * theta[1], k * theta[2], math.cos(half)])


def quaternion_log(q):
    """Rotation vector of a unit quaternion (the short way, |θ| <= π)."""
    q = q if q[3] >= 0 else -q
    s = math.sqrt(float(q[:3] @ q[:3]))
    if s < 1e-12:
        return 2.0 * q[:3]
    return 2.0 * math.atan2(s, q[3]) / s * q[:3]


def rotation_error(q_ref, q):
    """θ with R_ref = exp([θ]×) R (frame 0): the rotation still to go from q to q_ref."""
    conj = np.array([-q[0], -q[1], -q[2], q[3]])
    return quaternion_log(quaternion_multiply(q_ref, conj))


def _dexp_inv(theta, w):
    """dexp⁻¹(θ) ω = ω − ½ θ×ω + (1/|θ|²)(1 − (|θ|/2) cot(|θ|/2)) θ×(θ×ω)."""
    a2 = float(theta @ theta)
    if a2 < 1e-8:
        k = 1.0 / 12.0 + a2 / 720.0
    else:
        a = math.sqrt(a2)
        k = (1.0 - 0.5 * a / math.tan(0.5 * a)) / a2
    tw = _cross(theta, w)
    return w - 0.5 * tw + k * _cross(theta, tw)


def _cross(a, b):
    """a × b of two 3-vectors (np.cross costs more than the dynamics of a small robot)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


# ---- the integrator --------------------------------------------------------------------------------


def _as_state(state):
    if isinstance(state, dict):
        vals = [state[k] for k in ("position", "quaternion", "linear_velocity", "angular_velocity")]
    elif isinstance(state, (tuple, list)):
        vals = list(state)[:4]
    else:
        vals = [getattr(state, k) for k in ("position", "quaternion", "linear_velocity", "angular_velocity")]
    try:
        out = [np.array(v, dtype=float) for v in vals]
    except (TypeError, ValueError):
        out = []
    if [v.shape for v in out] != [(3,), (4,), (3,), (3,)] or not all(np.all(np.isfinite(v)) for v in out):
        raise StateError("initial_state: expected finite position (3,), quaternion (4,), linear_velocity (3,), "
                         "angular_velocity (3,)")
    unit, problem = unit_quaternion(out[1].tolist())       # the library's one quaternion rule
    if problem:
        raise StateError(f"initial_state: quaternion is {problem}")
    out[1] = np.array(unit)
    return out


class Integrator:
    """One RK4/RKMK step of the platform state under ``effort_fn`` (simulate() and the sim node).

    ``wrench``: the constant external wrench [F; M about P] (6,) in frame 0, or its generalised
    forces on the free coordinates (model.dof numbers; forward.wrench_rows)."""

    def __init__(self, model, effort_fn, wrench, data, zero_order_hold):
        self.model, self.effort_fn, self.wrench, self.data = model, effort_fn, wrench, data
        self.hold = zero_order_hold
        self.held = None

    def efforts(self, t, p, q, v, w, prep):
        state = SimState(t, p, q, v, w, prep.actuator_positions, prep.actuator_velocities,
                         prep.leg_joint_positions, prep.leg_joint_velocities)
        try:
            tau = np.asarray(self.effort_fn(t, state), dtype=float)
        except (TypeError, ValueError):
            tau = np.full(1, np.nan)
        if tau.shape != (self.model.n_actuators,) or not np.all(np.isfinite(tau)):
            raise _ControllerError(f"t = {t:.6g} s: the controller returned {tau.shape} efforts "
                                   f"{'with NaN/inf ' if tau.size and not np.all(np.isfinite(tau)) else ''}"
                                   f"(expected {self.model.n_actuators} finite numbers)")
        return tau

    def derivative(self, t, p, q, v, w, first=False):
        prep = prepare(self.model, p, q, v, tool_axis_velocity(self.model, q, w), self.data)
        if self.hold and not first:
            tau = self.held
        else:
            tau = self.efforts(t, p, q, v, w, prep)
            if first:
                self.held = tau
        s_dd = solve_accelerations(prep, tau, wrench_rows(self.model, prep, self.wrench))
        lin, ang = accelerations(self.model, prep, s_dd)
        return lin, ang, prep, tau

    def step(self, t, dt, p, q, v, w):
        """(p, q, v, w) at t + dt, and the accelerations, efforts and prepared state at t (3T2R:
        the step starts from (q, ω) put on the loop closure, :func:`on_closure` of that state)."""
        a1, b1, prep0, tau0 = self.derivative(t, p, q, v, w, first=True)
        if prep0.dependent is not None:
            q, w = on_closure(q, prep0)
        k = [(v, a1, w, b1)]
        for c in (0.5, 0.5, 1.0):
            dp, dv, th, dw = k[-1][0], k[-1][1], self._theta(k, c, dt), k[-1][3]
            ps, vs, ws = p + c * dt * dp, v + c * dt * dv, w + c * dt * dw
            qs = quaternion_multiply(quaternion_exp(th), q)
            a, b, _, _ = self.derivative(t + c * dt, ps, qs / np.linalg.norm(qs), vs, ws)
            k.append((vs, a, ws, b, th))

        def comb(i):
            return (k[0][i] + 2 * k[1][i] + 2 * k[2][i] + k[3][i]) * (dt / 6.0)
        theta = ((_dexp_inv(np.zeros(3), k[0][2]) + 2 * _dexp_inv(k[1][4], k[1][2])
                  + 2 * _dexp_inv(k[2][4], k[2][2]) + _dexp_inv(k[3][4], k[3][2])) * (dt / 6.0))
        q_new = quaternion_multiply(quaternion_exp(theta), q)
        return (p + comb(0), q_new / np.linalg.norm(q_new), v + comb(1), w + comb(3)), (a1, b1, tau0, prep0)

    @staticmethod
    def _theta(k, c, dt):
        """θ of the next stage: c·dt·dexp⁻¹(θ_prev) ω_prev (θ = 0 at the first stage)."""
        prev = k[-1]
        theta_prev = prev[4] if len(prev) > 4 else np.zeros(3)
        return c * dt * _dexp_inv(theta_prev, prev[2])


class _ControllerError(PkmDynamicsError):
    reason = "invalid_effort"


class _WorkspaceError(PkmDynamicsError):
    reason = "outside_workspace"


def workspace_radius(model):
    """m: the robot's reach, a bound on the distance of the platform origin P from the origin of
    frame 0: the largest base distance plus the largest coupling distance plus the leg's lengths
    (|b| + |d| + |r| of every MDH row, and the stroke limit of a limited prismatic joint), by the
    triangle inequality P = A_i + (B_i - A_i) - R c_i. A prismatic joint without ``limits`` has no
    stroke bound, so there it is the robot's size, not a proof; why a bound at all: without one, a
    run that drifts off (an open loop on a wrong model) is 'completed' kilometres away."""
    v = model.values
    legs = max(float(np.linalg.norm(leg.base_position)) for leg in v.legs) + \
        max(float(np.linalg.norm(leg.coupling)) for leg in v.legs)
    return legs + max(_chain_reach(v.leg_chain(i), v.leg_limits(i)) for i in range(len(v.legs)))


def _chain_reach(chain, limits):
    """|b| + |d| + |r| of every MDH row of a leg chain, plus the stroke limit of a limited prismatic joint."""
    rows = 0.0
    for k, row in enumerate(chain):
        rows += abs(row.get("b", 0.0)) + abs(row.get("d", 0.0)) + abs(row.get("r", 0.0))
        limit = limits[k] if k < len(limits or ()) else None
        if row.get("type") == "P" and limit is not None:
            rows += max(abs(limit[0]), abs(limit[1]))
    return rows


def check_workspace(p, bound):
    """Raise ``outside_workspace`` if the platform origin ``p`` is farther than ``bound`` m from the
    origin of frame 0 (simulate() and the sim node stop there)."""
    distance = float(np.linalg.norm(p))
    if not distance <= bound:
        raise _WorkspaceError(f"the platform is {distance:.3g} m from the base origin, beyond the robot's reach "
                              f"{bound:.3g} m (max_distance)")


def simulate(model, initial_state, effort_fn, duration, dt, external_wrench=None, data=None,
             zero_order_hold=False, max_distance=None):
    """Integrate from ``initial_state`` for ``duration`` s with fixed steps ``dt``; see the module text.

    ``initial_state``: an object or dict with position, quaternion (xyzw; the package's quaternion
    rule: a norm off unit by more than QUATERNION_TOLERANCE is a StateError), linear_velocity,
    angular_velocity, or a tuple in that order. ``external_wrench``: constant [F; M about P] in
    frame 0 (6 numbers). ``data``: the IK warm start (default: a new one from the model).
    ``max_distance``: m from the origin of frame 0 beyond which the run stops with
    ``outside_workspace`` (default: the robot's reach, :func:`workspace_radius`). Returns a
    :class:`SimulationResult`; never raises for a state the model refuses.
    """
    duration, dt = float(duration), float(dt)
    if not (math.isfinite(duration) and duration > 0 and math.isfinite(dt) and dt > 0):
        raise StateError(f"duration and dt must be finite and > 0, got {duration}, {dt}")
    bound = workspace_radius(model) if max_distance is None else float(max_distance)
    if not (math.isfinite(bound) and bound > 0):
        raise StateError(f"max_distance must be finite and > 0, got {max_distance}")
    n_steps = int(math.floor(duration / dt + 1e-9))
    if n_steps > MAX_STEPS:
        raise StateError(f"duration / dt gives {n_steps} steps (at most {MAX_STEPS})")
    wrench = np.zeros(6) if external_wrench is None else np.asarray(external_wrench, dtype=float)
    if wrench.shape != (6,) or not np.all(np.isfinite(wrench)):
        raise StateError("external_wrench: expected 6 finite numbers [Fx, Fy, Fz, Mx, My, Mz]")
    p, q, v, w = _as_state(initial_state)
    stepper = Integrator(model, effort_fn, wrench, data if data is not None else model.create_data(),
                         zero_order_hold)
    rec = {k: [] for k in ("t", "p", "q", "v", "w", "a", "dw", "tau", "qa", "qad", "legs", "T")}
    reason, message = "completed", f"{n_steps} steps of {dt:g} s"
    for i in range(n_steps + 1):
        t = i * dt
        try:
            check_workspace(p, bound)
            if i < n_steps:
                new, (a, dw, tau, prep) = stepper.step(t, dt, p, q, v, w)
            else:             # the last sample: its accelerations and efforts, no step beyond duration
                a, dw, prep, tau = stepper.derivative(t, p, q, v, w, first=True)
            if prep.dependent is not None:
                q, w = _closed_start(q, w, prep, i == 0)
        except PkmDynamicsError as exc:
            reason, message = exc.reason, f"stopped at t = {t:.6g} s: {' '.join(str(exc).split())}"[:500]
            break
        for key, val in (("t", t), ("p", p), ("q", q), ("v", v), ("w", w), ("a", a), ("dw", dw), ("tau", tau),
                         ("qa", prep.actuator_positions), ("qad", prep.actuator_velocities),
                         ("legs", prep.leg_joint_positions),
                         ("T", kinetic_energy(prep, v, w, model.platform_dof))):
            rec[key].append(val)
        if i < n_steps:
            p, q, v, w = new
    return _result(rec, reason, message, model)


def _closed_start(q, w, prep, initial):
    """(q, ω) of a sample on the loop closure (3T2R); the initial ω must have along the tool axis
    either nothing or the dependent rate (else a StateError: an inconsistent initial state)."""
    q_closed, w_closed = on_closure(q, prep)
    z = prep.dependent.rotation[:, 2]
    along, dependent_rate = float(w @ z), float(w_closed @ z)
    if initial and min(abs(along), abs(along - dependent_rate)) > TOOL_AXIS_RATE_TOLERANCE:
        raise StateError(f"initial_state: angular_velocity has {along:.3g} rad/s along the tool axis z; for platform "
                         f"DOF [x, y, z, rx, ry] (3T2R) that component is dependent (the legs give "
                         f"{dependent_rate:.3g} rad/s here): give 0 or that rate")
    return q_closed, w_closed


def _result(rec, reason, message, model):
    def arr(key, shape):
        return np.array(rec[key], dtype=float).reshape((len(rec["t"]),) + shape)

    nl, nt = len(model.definition.legs), model.definition.n_leg_joints
    return SimulationResult(
        t=arr("t", ()), position=arr("p", (3,)), quaternion=arr("q", (4,)), linear_velocity=arr("v", (3,)),
        angular_velocity=arr("w", (3,)), linear_acceleration=arr("a", (3,)), angular_acceleration=arr("dw", (3,)),
        actuator_efforts=arr("tau", (model.n_actuators,)), actuator_positions=arr("qa", (model.n_actuators,)),
        actuator_velocities=arr("qad", (model.n_actuators,)), leg_joint_positions=arr("legs", (nl, nt)),
        kinetic_energy=arr("T", ()), reason=reason, message=message)


# ---- built-in controllers ----------------------------------------------------------------------------


class Reference:
    """The built-in smooth trajectory (pkm_dynamics.kinematics.trajectory) as a function of time."""

    def __init__(self, model, duration, amplitude_scale=1.0, dt=None):
        """``dt``: the simulation step; the samples at every half step (the RK4 stage times) are
        then computed at once and looked up (the same numbers, sampled once)."""
        self.definition, self.values = model.definition, model.values
        self.duration, self.amplitude_scale = float(duration), float(amplitude_scale)
        self._grid, self._h = None, None
        if dt is not None:
            self._h = 0.5 * float(dt)
            n = int(math.ceil(self.duration / self._h)) + 3
            self._grid = trajectory_at(self.definition, self.values, np.arange(n) * self._h, self.duration,
                                       self.amplitude_scale).arrays()

    def __call__(self, t):
        """(position, quaternion, v, ω, a, dω/dt) at time t (at rest outside [0, duration])."""
        if self._grid is not None:
            k = int(round(t / self._h))
            if 0 <= k < len(self._grid[0]) and abs(k * self._h - t) <= 1e-12 * max(1.0, abs(t)):
                return tuple(x[k] for x in self._grid)
        tr = trajectory_at(self.definition, self.values, [t], self.duration, self.amplitude_scale)
        return tuple(x[0] for x in tr.arrays())

    def initial_state(self):
        p, q, v, w, _, _ = self(0.0)
        return SimState(0.0, p, q, v, w)


def actuator_inertia(model, data=None):
    """M_a = J⁻ᵀ M J⁻¹ at home: the inertia the actuators see (scales the default PD gains); with
    actuation redundancy J⁻¹ is the pseudo-inverse of the tall J_s^qa (M_a has rank n)."""
    prep = prepare(model, model.home_position, model.home_quaternion, np.zeros(3), np.zeros(3),
                   data if data is not None else model.create_data())
    jac = prep.inverse_jacobian
    j_inv = np.linalg.inv(jac) if jac.shape[0] == jac.shape[1] else np.linalg.pinv(jac)
    m_a = j_inv.T @ prep.mass_matrix @ j_inv
    return 0.5 * (m_a + m_a.T)


def _gain(value, default, dof, name):
    g = default if value is None else np.asarray(value, dtype=float)
    g = g * np.eye(dof) if np.ndim(g) == 0 else (np.diag(g) if np.ndim(g) == 1 else g)
    if g.shape != (dof, dof) or not np.all(np.isfinite(g)):
        raise StateError(f"{name}: expected a number, {dof} numbers or a {dof}x{dof} matrix")
    return g


def feedforward(model, reference):
    """τ_a = inverse dynamics of the reference state at t (open loop)."""
    data = model.create_data()

    def effort(t, state):
        return model.inverse_dynamics(*reference(t), data=data).actuator_efforts

    return effort


def pd(model, reference, feedforward=True, natural_frequency=20.0, damping=1.0, kp=None, kd=None):
    """Actuator-space PD, τ_a = [τ_ff] + K_p (q_a,ref − q_a) + K_d (q̇_a,ref − q̇_a).

    Default gains K_p = ω_n² M_a, K_d = 2 ζ ω_n M_a with M_a the actuator-space inertia at home
    (so one ω_n [rad/s] means the same bandwidth on every robot); ``kp``/``kd`` override them.
    """
    m_a = actuator_inertia(model)
    kp = _gain(kp, natural_frequency ** 2 * m_a, model.n_actuators, "kp")
    kd = _gain(kd, 2.0 * damping * natural_frequency * m_a, model.n_actuators, "kd")
    data = model.create_data()
    use_ff = bool(feedforward)

    def effort(t, state):
        r = model.inverse_dynamics(*reference(t), data=data)
        fb = kp @ (r.actuator_positions - state.actuator_positions) + kd @ (r.actuator_velocities
                                                                            - state.actuator_velocities)
        return fb + r.actuator_efforts if use_ff else fb

    return effort


def computed_torque(model, reference, natural_frequency=20.0, damping=1.0):
    """Task-space computed torque: τ_a = ID(x, ẋ, s̈_ref + K_d ė + K_p e) with the model's dynamics.

    e: position error and rotation vector of R_ref Rᵀ (frame 0); K_p = ω_n², K_d = 2 ζ ω_n. 3T2R:
    the rotation error is that of the tool axis, z × z_ref, and the angular terms are taken in the
    model's tool-axis form (ω_in = ω − (ω·z) z, the command without its part along z).
    """
    lin, ang = free_masks(model.platform_dof)
    if model._dependent:          # the tool axis' angular terms are the projection below, not frame-0 axes
        ang = np.ones(3)
    kp, kd = natural_frequency ** 2, 2.0 * damping * natural_frequency
    data = model.create_data()

    def effort(t, state):
        p_r, q_r, v_r, w_r, a_r, dw_r = reference(t)
        w = tool_axis_velocity(model, state.quaternion, state.angular_velocity)
        a = a_r + kd * (v_r - state.linear_velocity) + kp * (p_r - state.position)
        dw = dw_r + kd * (w_r - w) + kp * _orientation_error(model, q_r, state.quaternion)
        if model._dependent:
            dw = tool_axis_velocity(model, state.quaternion, dw)
        return model.inverse_dynamics(state.position, state.quaternion, state.linear_velocity, w, a * lin, dw * ang,
                                      data=data).actuator_efforts

    return effort


def _orientation_error(model, q_ref, q):
    """The rotation still to go from q to q_ref (:func:`rotation_error`); 3T2R: that of the tool axis,
    z × z_ref with |z × z_ref| = sin of the angle between them (the rotation about z is dependent)."""
    if not model._dependent:
        return rotation_error(q_ref, q)
    return _cross(quaternion_to_matrix(q)[:, 2], quaternion_to_matrix(q_ref)[:, 2])


def tracking_error(result, reference, model=None):
    """(N,) position error [m] and (N,) rotation error [rad] of a run against the reference; for a
    3T2R robot (``model``, or the :class:`Reference`'s definition) the rotation error is the angle
    between the tool axes (the reference gives no rotation about it)."""
    definition = model.definition if model is not None else getattr(reference, "definition", None)
    tool_axis = definition is not None and dependent_torsion(definition.platform_dof)
    pos, rot = [], []
    for k, t in enumerate(result.t):
        p_r, q_r = reference(float(t))[:2]
        pos.append(float(np.linalg.norm(p_r - result.position[k])))
        rot.append(orientation_error_angle(q_r, result.quaternion[k], tool_axis))
    return np.array(pos), np.array(rot)


def orientation_error_angle(q_ref, q, tool_axis=False):
    """rad: |rotation_error(q_ref, q)|, or with ``tool_axis`` (3T2R) the angle between the z axes."""
    if not tool_axis:
        return float(np.linalg.norm(rotation_error(q_ref, q)))
    z, z_r = quaternion_to_matrix(q)[:, 2], quaternion_to_matrix(q_ref)[:, 2]
    return math.atan2(float(np.linalg.norm(_cross(z, z_r))), float(z @ z_r))


CONTROLLERS = {"feedforward": lambda m, ref, **kw: feedforward(m, ref),
               "pd": lambda m, ref, **kw: pd(m, ref, feedforward=True, **kw),
               "pd-only": lambda m, ref, **kw: pd(m, ref, feedforward=False, **kw),
               "computed-torque": lambda m, ref, **kw: computed_torque(m, ref, **kw)}


class _CallableModule(types.ModuleType):
    """``pkm_dynamics.runtime.simulate(model, ...)`` calls :func:`simulate` (the module has the same name)."""

    def __call__(self, *args, **kwargs):
        return simulate(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
