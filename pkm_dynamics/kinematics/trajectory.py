"""Built-in platform motions: a smooth analytic trajectory around ``home`` and random states.

Both follow the state conventions of robot-definition.md: position of the origin of P and its
orientation as a unit quaternion (x, y, z, w) in frame 0, twist [v; ω] and acceleration
[a; dω/dt] in frame 0 (ω is the true angular velocity, never Euler-angle rates). Both respect
the reduced DOF: coordinates that are not in ``platform_dof`` stay exactly at ``home`` and
there is no rotation about axes that are not free.

Trajectory. Every free coordinate k (x, y, z, rx, ry, rz) follows

    c_k(t) = A_k · e(t) · Σ_i w_ki sin(2π f_ki t + φ_ki),     Σ_i |w_ki| = 1,

with a different pair of frequencies per coordinate (so the motion is not along one line) and
the envelope e(t) = S(t/T_r) · S((T - t)/T_r), S the septic smoothstep 35s⁴ - 84s⁵ + 70s⁶ - 20s⁷
(clamped to [0, 1]; T_r = min(0.5 s, T/2)). The envelope makes the motion start and end at rest
(position at home, v = a = jerk = 0 at t = 0 and t = T) and keeps it C³ everywhere. |c_k| ≤ A_k: 2 cm translation and
5° rotation by default, scaled by ``amplitude_scale``. The orientation is

    R(t) = Rz(c_rz) · Ry(c_ry) · Rx(c_rx) · R_home          (rotations about frame 0 axes),

so for [x, y, rz] robots R(t) = Rz(c_rz) R_home is a rotation about z only. Its angular
velocity and acceleration are exact:

    ω  = e_z ċ_rz + u_2 ċ_ry + u_3 ċ_rx,          u_2 = Rz e_y,  u_3 = Rz Ry e_x,
    dω = e_z c̈_rz + u_2 c̈_ry + u_3 c̈_rx + (ω_1 × u_2) ċ_ry + (ω_12 × u_3) ċ_rx,

with ω_1 = e_z ċ_rz and ω_12 = ω_1 + u_2 ċ_ry (du_2/dt = ω_1 × u_2, du_3/dt = ω_12 × u_3).
"""

from dataclasses import dataclass

import numpy as np

from pkm_dynamics.core.checks import dependent_torsion, free_masks, TWIST_AXES
from pkm_dynamics.core.rotations import (axis_rotation, euler_to_matrix, matrix_to_quaternion,
                                         quaternion_to_matrix)
from pkm_dynamics.kinematics.tool_axis import tool_axis_inputs

TRANSLATION_AMPLITUDE = 0.02            # m, per free translational coordinate
ROTATION_AMPLITUDE = np.radians(5.0)    # rad, per free rotational coordinate
RAMP_TIME = 0.5                         # s, start/stop ramp (at most half the duration)
MAX_SAMPLES = 10_000_000

# (weight, frequency [Hz], phase [rad]) per coordinate; weights of one coordinate sum to 1.
_WAVES = {
    "x": ((0.6, 0.50, 0.0), (0.4, 1.30, 1.0)),
    "y": ((0.6, 0.70, 2.0), (0.4, 1.10, 0.3)),
    "z": ((0.6, 0.60, 4.0), (0.4, 1.70, 2.5)),
    "rx": ((0.6, 0.55, 1.5), (0.4, 1.25, 3.0)),
    "ry": ((0.6, 0.65, 0.7), (0.4, 1.45, 5.0)),
    "rz": ((0.6, 0.45, 3.3), (0.4, 1.15, 0.9)),
}


class StateArrays:
    """Shared helpers of the platform-state records (:class:`States`, :class:`Trajectory`, the bag
    reader's ``StateSeries``): fields position, quaternion, linear/angular velocity and acceleration."""

    def __len__(self):
        return len(self.position)

    @property
    def rotation(self):
        """(N, 3, 3) rotation matrices of P in frame 0."""
        return quaternion_to_matrix(self.quaternion)

    def arrays(self):
        """(position, quaternion, v, ω, a, dω/dt): the argument order of ``Model.inverse_dynamics``."""
        return (self.position, self.quaternion, self.linear_velocity, self.angular_velocity,
                self.linear_acceleration, self.angular_acceleration)


@dataclass(frozen=True)
class States(StateArrays):
    """N platform states, all in frame 0: position (N, 3), quaternion (N, 4) xyzw, twist, acceleration."""

    position: np.ndarray
    quaternion: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray
    linear_acceleration: np.ndarray
    angular_acceleration: np.ndarray


@dataclass(frozen=True)
class Trajectory(StateArrays):
    """A sampled motion: time t (N,) and the same arrays as :class:`States`."""

    t: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray
    linear_acceleration: np.ndarray
    angular_acceleration: np.ndarray


def smooth_trajectory(definition, values=None, duration=2.0, rate=500.0, amplitude_scale=1.0):
    """The built-in smooth trajectory around home, sampled at ``rate`` Hz for ``duration`` s.

    Samples t = 0, 1/rate, ... up to ``duration`` (inclusive when it falls on the grid). ``values``
    defaults to ``definition.values()``. Returns a :class:`Trajectory`.
    """
    duration, rate = _positive(duration, "duration"), _positive(rate, "rate")
    n = int(np.floor(duration * rate + 1e-9)) + 1
    if n > MAX_SAMPLES:
        raise ValueError(f"duration × rate gives {n} samples (at most {MAX_SAMPLES})")
    return trajectory_at(definition, values, np.arange(n) / rate, duration, amplitude_scale)


def trajectory_at(definition, values, t, duration=2.0, amplitude_scale=1.0):
    """The same trajectory evaluated at arbitrary times ``t`` (array-like, s); outside [0, T] at rest."""
    values = definition.values() if values is None else values
    duration = _positive(duration, "duration")
    scale = _nonnegative(amplitude_scale, "amplitude_scale")
    t = np.atleast_1d(np.asarray(t, dtype=float))
    if t.ndim != 1 or not np.all(np.isfinite(t)):
        raise ValueError("t must be a 1-D array of finite times")
    lin, ang = free_masks(definition.platform_dof)
    env = _envelope(t, duration, min(RAMP_TIME, duration / 2))
    amp = np.concatenate([lin * TRANSLATION_AMPLITUDE, ang * ROTATION_AMPLITUDE]) * scale
    c, dc, ddc = (np.zeros((len(t), 6)) for _ in range(3))
    for k, axis in enumerate(TWIST_AXES):
        if amp[k]:
            c[:, k], dc[:, k], ddc[:, k] = _coordinate(t, env, amp[k], _WAVES[axis])
    home_p = np.asarray(values.home_position, dtype=float)
    home_r = np.asarray(values.home_rotation, dtype=float)
    position = home_p + c[:, :3] * lin          # exactly home on the axes that are not free
    rot, w, dw = _rotation_motion(c[:, 3:], dc[:, 3:], ddc[:, 3:], home_r)
    if dependent_torsion(definition.platform_dof):      # 3T2R: the motion of the tool axis only
        w, dw = tool_axis_inputs(rot, w, dw)
    return Trajectory(t=t, position=position, quaternion=_quaternions(rot, continuous=True),
                      linear_velocity=dc[:, :3] * lin, angular_velocity=w,
                      linear_acceleration=ddc[:, :3] * lin, angular_acceleration=dw)


def random_states(definition, values=None, n=100, rng=None, pos_scale=0.02, rot_scale=0.08,
                  vel_scale=(0.2, 1.0), acc_scale=(2.0, 10.0)):
    """``n`` random states near home that respect the reduced DOF (for IK-consistent testing).

    Positions: home + U(-pos_scale, pos_scale) m on each free translational axis. Orientation:
    Rz(c) Ry(b) Rx(a) R_home with U(-rot_scale, rot_scale) rad for each free rotation angle.
    Twist and acceleration: U(-s, s) on each free component; ``vel_scale``/``acc_scale`` are a
    number (the same for linear and angular) or a pair (linear [m/s, m/s²], angular [rad/s, rad/s²]).
    ``rng``: a numpy Generator or a seed. Returns :class:`States`.
    """
    values = definition.values() if values is None else values
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    pos_scale, rot_scale = _nonnegative(pos_scale, "pos_scale"), _nonnegative(rot_scale, "rot_scale")
    v_lin, v_ang = _pair(vel_scale, "vel_scale")
    a_lin, a_ang = _pair(acc_scale, "acc_scale")
    lin, ang = free_masks(definition.platform_dof)

    def uniform(scale, mask):
        return rng.uniform(-scale, scale, (n, 3)) * mask

    position = np.asarray(values.home_position, dtype=float) + uniform(pos_scale, lin)
    angles = uniform(rot_scale, ang)               # (rx, ry, rz) angles about frame 0 axes
    rot = euler_to_matrix(angles[:, ::-1], "zyx") @ np.asarray(values.home_rotation, dtype=float)
    v, w, a, dw = uniform(v_lin, lin), uniform(v_ang, ang), uniform(a_lin, lin), uniform(a_ang, ang)   # draw order kept
    if dependent_torsion(definition.platform_dof):      # 3T2R: ω, ω̇ without their tool-axis parts
        z = rot[:, :, 2]
        w, dw = w - np.sum(w * z, axis=1, keepdims=True) * z, dw - np.sum(dw * z, axis=1, keepdims=True) * z
    return States(position=position, quaternion=_quaternions(rot), linear_velocity=v, angular_velocity=w,
                  linear_acceleration=a, angular_acceleration=dw)


# ---- pieces ---------------------------------------------------------------------------------


def _smoothstep(s):
    """Septic smoothstep S(s), clamped to [0, 1], with S' and S'' (S' to S''' vanish at 0 and 1)."""
    s = np.clip(s, 0.0, 1.0)
    return (s ** 4 * (35 - 84 * s + 70 * s * s - 20 * s ** 3), 140 * s ** 3 * (1 - s) ** 3,
            420 * s * s * (1 - s) ** 2 * (1 - 2 * s))


def _envelope(t, duration, ramp):
    """e(t) = S(t/ramp) · S((T - t)/ramp) and its first two time derivatives."""
    s1, d1, dd1 = _smoothstep(t / ramp)
    s2, d2, dd2 = _smoothstep((duration - t) / ramp)
    e = s1 * s2
    de = (d1 * s2 - s1 * d2) / ramp
    dde = (dd1 * s2 - 2 * d1 * d2 + s1 * dd2) / ramp ** 2
    return e, de, dde


def _coordinate(t, env, amplitude, waves):
    """A · e(t) · f(t) with f a sum of sines, and its first two derivatives."""
    f = df = ddf = 0.0
    for weight, freq, phase in waves:
        om = 2 * np.pi * freq
        s, c = np.sin(om * t + phase), np.cos(om * t + phase)
        f, df, ddf = f + weight * s, df + weight * om * c, ddf - weight * om * om * s
    e, de, dde = env
    return amplitude * e * f, amplitude * (de * f + e * df), amplitude * (dde * f + 2 * de * df + e * ddf)


def _rotation_motion(c, dc, ddc, home_r):
    """R = Rz(c_z) Ry(c_y) Rx(c_x) R_home with ω and dω/dt in frame 0 (module docstring)."""
    rz, ry, rx = axis_rotation("z", c[:, 2]), axis_rotation("y", c[:, 1]), axis_rotation("x", c[:, 0])
    rot = rz @ ry @ rx @ home_r
    u1 = np.broadcast_to([0.0, 0.0, 1.0], c.shape)
    u2 = rz[:, :, 1]                 # Rz e_y
    u3 = (rz @ ry)[:, :, 0]          # Rz Ry e_x
    w1 = u1 * dc[:, 2:3]
    w12 = w1 + u2 * dc[:, 1:2]
    w = w12 + u3 * dc[:, 0:1]
    dw = (u1 * ddc[:, 2:3] + u2 * ddc[:, 1:2] + u3 * ddc[:, 0:1]
          + np.cross(w1, u2) * dc[:, 1:2] + np.cross(w12, u3) * dc[:, 0:1])
    return rot, w, dw


def _quaternions(rot, continuous=False):
    """(N, 4) xyzw quaternions of (N, 3, 3) rotations; ``continuous`` avoids sign flips along a path."""
    q = np.array([matrix_to_quaternion(r) for r in rot]).reshape(-1, 4)
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    if continuous and len(q) > 1:
        flips = np.cumsum(np.einsum("ij,ij->i", q[1:], q[:-1]) < 0) % 2
        q[1:][flips == 1] *= -1
    return q


def _positive(x, name):
    x = float(x)
    if not (np.isfinite(x) and x > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {x}")
    return x


def _nonnegative(x, name):
    x = float(x)
    if not (np.isfinite(x) and x >= 0):
        raise ValueError(f"{name} must be a finite number >= 0, got {x}")
    return x


def _pair(x, name):
    pair = (x, x) if np.ndim(x) == 0 else tuple(x)
    if len(pair) != 2:
        raise ValueError(f"{name} must be a number or a pair (linear, angular), got {x!r}")
    return tuple(_nonnegative(v, name) for v in pair)
