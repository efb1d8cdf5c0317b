"""StreamingExecutor: per-subscription order in reentrant groups (starvation: see the 200 Hz
regeneration test)."""
import threading
import time

import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from std_msgs.msg import Int64

from ros_helpers import wait_for, wait_matched


def test_reentrant_subscription_keeps_order_and_other_entities_run(ros_context, spinner):
    node = rclpy.create_node('order_test', context=ros_context)
    group = ReentrantCallbackGroup()
    seen, active, overlap = [], [0], [False]
    lock = threading.Lock()

    def slow(msg):
        with lock:
            active[0] += 1
            overlap[0] |= active[0] > 1
        time.sleep(0.002)           # long enough that a second worker would overtake
        seen.append(msg.data)
        with lock:
            active[0] -= 1
    other = []
    sub = node.create_subscription(Int64, '/order', slow, 1000, callback_group=group)
    node.create_subscription(Int64, '/other', lambda m: other.append(time.monotonic()), 1000,
                             callback_group=group)
    pub = node.create_publisher(Int64, '/order', 1000)
    pub2 = node.create_publisher(Int64, '/other', 1000)
    spinner.add(node)
    spinner.start()
    wait_matched([sub, pub, pub2])
    for k in range(200):
        pub.publish(Int64(data=k))
        if k % 20 == 0:
            pub2.publish(Int64(data=k))
        time.sleep(0.0005)
    assert wait_for(lambda: len(seen) == 200 and len(other) == 10, 20), (len(seen), len(other))
    assert seen == list(range(200))
    assert not overlap[0]
