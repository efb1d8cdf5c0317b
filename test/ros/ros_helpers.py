"""Helpers of the ROS tests: trajectories with exact derivatives, message builders, waiting."""
import math
import time

import numpy as np


def axis_angle_quat(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    s = math.sin(angle / 2)
    return [axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle / 2)]


def trajectory(model, n, dt=0.005, amp=0.02, rot_amp=0.05):
    """n states (pos, quat, v, w, a, dw) of a smooth motion around home inside the workspace.

    Translation: a sine per free axis; rotation: about one fixed free axis (so omega = axis *
    theta' exactly). Only free DOF move, so reduced-DOF robots accept it.
    """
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
    from pkm_dynamics.ros.messages import platform_state_msg
    return platform_state_msg(state, stamp_ns, frame)


def part_msgs(state, stamp_ns, frame='base'):
    from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
    s = state_msg(state, stamp_ns, frame)
    p, t, a = PoseStamped(), TwistStamped(), AccelStamped()
    for m in (p, t, a):
        m.header = s.header
    p.pose, t.twist, a.accel = s.pose, s.twist, s.accel
    return p, t, a


def wait_for(pred, timeout=10.0, period=0.005):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(period)
    return pred()


def wait_matched(pubs_subs, timeout=10.0):
    """Wait until every publisher has a subscriber and every subscription a publisher."""
    def ok():
        for e in pubs_subs:
            n = e.get_subscription_count() if hasattr(e, 'get_subscription_count') else e.get_publisher_count()
            if n < 1:
                return False
        return True
    assert wait_for(ok, timeout), 'ROS discovery did not match the endpoints'


def wait_active(node, name='pkm_dynamics', timeout=60.0):
    """Wait until the lifecycle node ``name`` says 'active' on its get_state service (``node`` must be
    spun by an executor): subscriptions exist from configure on, but samples are answered only once
    active, so a matched subscription alone does not mean the node answers yet."""
    from lifecycle_msgs.srv import GetState
    client = node.create_client(GetState, f'/{name}/get_state')
    try:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if client.wait_for_service(timeout_sec=1.0):
                future = client.call_async(GetState.Request())
                if wait_for(future.done, 5.0) and future.result() is not None \
                        and future.result().current_state.label == 'active':
                    return True
            time.sleep(0.05)
        return False
    finally:
        node.destroy_client(client)


def reference_results(model, states):
    """Library results for a stream of states, evaluated in order with one warm start."""
    data = model.create_data()
    return [model.inverse_dynamics(*s, data=data) for s in states]
