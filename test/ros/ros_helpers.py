"""Helpers of the ROS tests: message builders, waiting, reference results. The motion and its
PlatformState messages are the library's (pkm_dynamics.ros.motion, shared with bench/)."""
import time

from pkm_dynamics.ros.motion import fill_pose, fill_vec, state_msg, trajectory  # noqa: F401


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


def reference_results(model, states):
    """Library results for a stream of states, evaluated in order with one warm start."""
    data = model.create_data()
    return [model.inverse_dynamics(*s, data=data) for s in states]
