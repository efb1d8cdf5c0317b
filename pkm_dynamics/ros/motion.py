"""A smooth platform motion with exact derivatives and its PlatformState messages: what the
clients of pkm_dynamics_node send it (benchmarks, the soak, the ROS tests).

``trajectory(model, n, dt)`` gives n states (pos, quat, v, w, a, dw) around ``home``: a sine per
free translational axis and a rotation about one fixed axis made of the free rotational axes (so
ω = axis · θ' exactly); coordinates that are not free stay at home, so reduced-DOF robots accept
every state. ``state_msg(state, stamp_ns, frame)`` builds the PlatformState of one state.
"""
import math

import numpy as np


def axis_angle_quat(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    s = math.sin(angle / 2)
    return [axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2)]


def trajectory(model, n, dt=0.005, amp=0.02, rot_amp=0.05):
    """n states (pos, quat, v, w, a, dw) of a smooth motion around home inside the workspace
    (amplitudes ``amp`` m per free axis, ``rot_amp`` rad), sampled every ``dt`` s."""
    free = set(model.platform_dof)
    home = np.asarray(model.home_position, float)
    lin = np.array([c in free for c in 'xyz'], float)
    ang = np.array([c in free for c in ('rx', 'ry', 'rz')], float)
    axis = ang * np.array([0.3, -0.5, 1.0])
    f = np.array([1.1, 0.7, 0.9]) * 2 * math.pi
    ph = np.array([0.0, 0.5, 1.0])
    fr, out = 1.3 * 2 * math.pi, []
    for k in range(n):
        t = k * dt
        pos = home + lin * amp * np.sin(f * t + ph)
        v = lin * amp * f * np.cos(f * t + ph)
        a = -lin * amp * f ** 2 * np.sin(f * t + ph)
        if axis.any():
            u = axis / np.linalg.norm(axis)
            th, thd, thdd = (rot_amp * math.sin(fr * t), rot_amp * fr * math.cos(fr * t),
                             -rot_amp * fr ** 2 * math.sin(fr * t))
            quat, w, dw = axis_angle_quat(u, th), u * thd, u * thdd
        else:
            quat, w, dw = [0.0, 0.0, 0.0, 1.0], np.zeros(3), np.zeros(3)
        out.append((pos.tolist(), list(quat), v.tolist(), list(w), a.tolist(), list(dw)))
    return out


def fill_pose(pose, pos, quat):
    pose.position.x, pose.position.y, pose.position.z = pos
    o = pose.orientation
    o.x, o.y, o.z, o.w = quat


def fill_vec(v, xyz):
    v.x, v.y, v.z = (float(c) for c in xyz)


def state_msg(state, stamp_ns, frame='base'):
    """The PlatformState of one state of :func:`trajectory`, stamped ``stamp_ns``."""
    from pkm_dynamics.ros.interfaces import PlatformState
    pos, quat, v, w, a, dw = state
    m = PlatformState()
    m.header.frame_id = frame
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(int(stamp_ns), 1_000_000_000)
    fill_pose(m.pose, pos, quat)
    fill_vec(m.twist.linear, v)
    fill_vec(m.twist.angular, w)
    fill_vec(m.accel.linear, a)
    fill_vec(m.accel.angular, dw)
    return m
