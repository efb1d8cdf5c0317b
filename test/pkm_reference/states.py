"""Platform states for validation: random IK-consistent states and smooth analytic trajectories.

Both respect the reduced DOF of the robot (non-free coordinates at home, no rotation about
non-free axes). Rotations are applied on the left of the home rotation (frame 0 axes), so the
angular velocity below is the one of the platform in frame 0.
"""

import numpy as np
import pinocchio as pin

AXES = ("x", "y", "z", "rx", "ry", "rz")


def matrix_to_quat_xyzw(r):
    q = pin.Quaternion(np.asarray(r, dtype=float))
    q.normalize()
    out = np.array([q.x, q.y, q.z, q.w])
    return out if out[3] >= 0 else -out


def _free_masks(dof):
    lin = np.array([c in dof for c in AXES[:3]], dtype=float)
    ang = np.array([c in dof for c in AXES[3:]], dtype=float)
    return lin, ang


def random_state(values, dof, rng, dp=0.02, dang=np.radians(5.0), vel=0.3, omega=1.0, acc=2.0, alpha=5.0):
    """One random state near home: dict position, quaternion, rotation, v, w, a, dw."""
    lin, ang = _free_masks(dof)
    p = np.asarray(values.home_position, float) + lin * rng.uniform(-dp, dp, 3)
    rot = pin.exp3(ang * rng.uniform(-dang, dang, 3)) @ np.asarray(values.home_rotation, float)
    return {
        "position": p, "rotation": rot, "quaternion": matrix_to_quat_xyzw(rot),
        "v": lin * rng.uniform(-vel, vel, 3), "w": ang * rng.uniform(-omega, omega, 3),
        "a": lin * rng.uniform(-acc, acc, 3), "dw": ang * rng.uniform(-alpha, alpha, 3),
    }


def random_gravity(rng, magnitude=9.81):
    g = rng.normal(size=3)
    return magnitude * g / np.linalg.norm(g)


class Trajectory:
    """Smooth trajectory around home exercising every free DOF.

    Translation: p_k(t) = home_k + A sin(2π f_k t + φ_k) on the free axes.
    Rotation: R(t) = Rz(c) Ry(b) Rx(a) R_home with the free angles of (a, b, c) = (rx, ry, rz)
    sinusoidal; ω and dω/dt are computed analytically.
    """

    def __init__(self, values, dof, amplitude=0.02, angle=np.radians(5.0), seed=0):
        rng = np.random.default_rng(seed)
        self.lin, self.ang = _free_masks(dof)
        self.home_p = np.asarray(values.home_position, float)
        self.home_r = np.asarray(values.home_rotation, float)
        self.amp_p = amplitude * self.lin
        self.amp_r = angle * self.ang
        self.f_p = rng.uniform(0.4, 1.2, 3)
        self.f_r = rng.uniform(0.4, 1.2, 3)
        self.ph_p = rng.uniform(0, 2 * np.pi, 3)
        self.ph_r = rng.uniform(0, 2 * np.pi, 3)

    @staticmethod
    def _sin(amp, f, ph, t):
        w = 2 * np.pi * f
        s, c = np.sin(w * t + ph), np.cos(w * t + ph)
        return amp * s, amp * w * c, -amp * w * w * s

    def __call__(self, t):
        p, dp, ddp = self._sin(self.amp_p, self.f_p, self.ph_p, t)
        ang, dang, ddang = self._sin(self.amp_r, self.f_r, self.ph_r, t)
        ex, ey, ez = np.eye(3)
        rz = pin.exp3(ez * ang[2])
        ry = pin.exp3(ey * ang[1])
        rx = pin.exp3(ex * ang[0])
        u1, u2, u3 = ez, rz @ ey, rz @ ry @ ex
        w1 = u1 * dang[2]
        w12 = w1 + u2 * dang[1]
        w = w12 + u3 * dang[0]
        dw = u1 * ddang[2] + u2 * ddang[1] + np.cross(w1, u2) * dang[1] + u3 * ddang[0] + np.cross(w12, u3) * dang[0]
        rot = rz @ ry @ rx @ self.home_r
        return {"position": self.home_p + p, "rotation": rot, "quaternion": matrix_to_quat_xyzw(rot),
                "v": dp, "w": w, "a": ddp, "dw": dw}
