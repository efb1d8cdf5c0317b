"""A node recording with ``record_path`` survives kill -9: the log reads back up to its last
flushed chunk (the node flushes once a second), with inputs and outputs in order."""
import os
import signal
import subprocess
import sys
import threading
import time

import pytest

from ros_helpers import state_msg, trajectory, wait_active, wait_for, wait_matched


def test_recording_node_killed_with_sigkill(ros_context, ros_domain, tmp_path):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from pkm_dynamics import load_model
    from pkm_dynamics.ros.interfaces import PlatformState
    from pkm_dynamics.bags.errors import BagError
    from pkm_dynamics.bags.reader import read_bag

    path = tmp_path / 'node.mcap'
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain))
    child = subprocess.Popen([sys.executable, '-m', 'pkm_dynamics.ros.node', '--ros-args', '-p', 'robot:=3RRR',
                              '-p', f'record_path:={path}'], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
    node = Node('record_kill_driver', context=ros_context)
    got = []
    # deep queues: a busy test process must not drop a message on its own side (KEEP_LAST)
    sub = node.create_subscription(JointState, '/pkm_dynamics/joint_efforts', got.append, 1000)
    pub = node.create_publisher(PlatformState, '/platform/state', 1000)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    spin = threading.Thread(target=ex.spin, daemon=True)
    spin.start()
    try:
        wait_matched([pub, sub], timeout=60)
        assert wait_active(node), 'the node did not become active within 60 s'
        states = trajectory(load_model('3RRR'), 300)
        for k, s in enumerate(states):
            pub.publish(state_msg(s, 1_700_000_000_000_000_000 + k * 5_000_000))
            time.sleep(0.005)
        assert wait_for(lambda: len(got) >= len(states), 30), f'{len(got)} of {len(states)} answered'
        time.sleep(1.5)            # the node's 1 Hz flush has run at least once after the last sample
        os.kill(child.pid, signal.SIGKILL)
        child.wait(timeout=10)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait()
        ex.shutdown()
        spin.join(timeout=10)
        node.destroy_node()
    assert child.returncode == -signal.SIGKILL, child.stdout.read()
    with pytest.raises(BagError):
        read_bag(path)                                   # no summary: not a finished file
    bag = read_bag(path, allow_truncated=True)
    assert not bag.complete and bag.info['robot'] == '3RRR'
    inputs = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for _, m in bag.messages['/platform/state']]
    outputs = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
               for _, m in bag.messages['/pkm_dynamics/joint_efforts']]
    # everything sent before the last flush is there, in order, and each output follows its input
    assert len(inputs) == len(states), (len(inputs), len(states))
    assert inputs == sorted(inputs) and outputs == inputs
    sent = {m.header.stamp.sec * 10**9 + m.header.stamp.nanosec: m for m in got}
    for _, m in bag.messages['/pkm_dynamics/joint_efforts'][:20]:
        live = sent[m.header.stamp.sec * 10**9 + m.header.stamp.nanosec]
        assert list(m.effort) == list(live.effort)
