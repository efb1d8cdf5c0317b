"""StreamRunner.stop against a lane that is dispatching a sample at that moment.

A lifecycle cleanup stops the lanes while samples keep arriving. rclpy 7.1.6's
``Executor.shutdown`` destroys the executor's guard condition at once, without waiting for the
dispatch under way, and the dispatch then triggers that guard: ``InvalidHandle`` ended the lane's
thread (seen in bench/soak.py after minutes of 1 kHz traffic). Here the window is held open on
public APIs: the subscription's callback group (``Subscription.callback_group``) takes 0.3 s to
grant the dispatch of a sample that has been taken from the wait set, and stop() is called
inside that time. Such a death also left the callback group busy for good (ending_execution
never ran): the test then checks that the lane serves samples after the stops.
"""
import threading
import time

import pytest
from std_msgs.msg import Int64

from ros_helpers import wait_for


@pytest.fixture()
def parent(ros_context):
    import rclpy
    node = rclpy.create_node('runner_parent', context=ros_context)
    yield node
    node.destroy_node()


def _hold_dispatch(group, entered, hold_s):
    """The group's beginning_execution waits ``hold_s`` once ``entered`` is unset (then sets it)."""
    grant = group.beginning_execution

    def beginning_execution(entity):
        if not entered.is_set():
            entered.set()
            time.sleep(hold_s)
        return grant(entity)
    group.beginning_execution = beginning_execution


def test_stop_while_a_sample_is_dispatched_ends_the_lane_cleanly(parent, ros_context):
    import rclpy
    from pkm_dynamics.ros.qos import RELIABLE_INPUT_QOS
    from pkm_dynamics.ros.stream import StreamRunner
    errors, got = [], []
    runner = StreamRunner(parent, log_error=errors.append)
    talker = rclpy.create_node('runner_talker', context=ros_context)
    pub = talker.create_publisher(Int64, 'ticks', RELIABLE_INPUT_QOS)
    try:
        for cycle in range(3):
            sub = runner.subscribe(Int64, 'ticks', got.append, RELIABLE_INPUT_QOS)
            entered = threading.Event()
            entered.set()                       # not held until the lane is matched and serving
            runner.start()
            assert wait_for(lambda: pub.get_subscription_count() == 1, 10)
            n = len(got)
            pub.publish(Int64(data=0))
            assert wait_for(lambda: len(got) > n, 10), f'cycle {cycle}: no sample served'
            _hold_dispatch(sub.callback_group, entered, 0.3)
            entered.clear()
            pub.publish(Int64(data=1))
            assert entered.wait(10), f'cycle {cycle}: the sample was never dispatched'
            runner.stop()
            assert runner.dead_reason == '', runner.dead_reason
            assert errors == []
            assert not runner.alive and not runner.running
        runner.subscribe(Int64, 'ticks', got.append, RELIABLE_INPUT_QOS)
        runner.start()
        assert wait_for(lambda: pub.get_subscription_count() == 1, 10)
        n = len(got)
        for k in range(5):
            pub.publish(Int64(data=10 + k))
        assert wait_for(lambda: len(got) >= n + 5, 10), 'the lane serves no sample after stops'
        assert runner.alive and runner.dead_reason == '' and errors == []
    finally:
        runner.close()
        talker.destroy_node()


def test_a_lane_whose_dispatch_died_serves_again_after_stop_and_start(parent, ros_context):
    """A dispatch that dies after its callback group granted it (here: the grant raises once
    it is given) ends the lane's thread and leaves that group busy; the next subscribe/start
    must serve samples again (each subscription has its own group)."""
    import rclpy
    from pkm_dynamics.ros.qos import RELIABLE_INPUT_QOS
    from pkm_dynamics.ros.stream import StreamRunner
    errors, got = [], []
    runner = StreamRunner(parent, log_error=errors.append)
    talker = rclpy.create_node('runner_talker', context=ros_context)
    pub = talker.create_publisher(Int64, 'ticks', RELIABLE_INPUT_QOS)
    try:
        sub = runner.subscribe(Int64, 'ticks', got.append, RELIABLE_INPUT_QOS)
        group, grant = sub.callback_group, sub.callback_group.beginning_execution

        def grant_then_die(entity):
            grant(entity)
            raise RuntimeError('dispatch died')
        group.beginning_execution = grant_then_die
        runner.start()
        assert wait_for(lambda: pub.get_subscription_count() == 1, 10)
        pub.publish(Int64(data=0))
        assert wait_for(lambda: not runner.alive, 10)
        assert 'dispatch died' in runner.dead_reason
        runner.stop()
        runner.subscribe(Int64, 'ticks', got.append, RELIABLE_INPUT_QOS)
        runner.start()
        assert wait_for(lambda: pub.get_subscription_count() == 1, 10)
        for k in range(5):
            pub.publish(Int64(data=1 + k))
        assert wait_for(lambda: len(got) >= 5, 10), f'{len(got)} of 5 samples served'
        assert runner.alive and runner.dead_reason == ''
    finally:
        runner.close()
        talker.destroy_node()


LANE_MEMORY_PROBE = """
import gc, sys, time, tracemalloc
import rclpy
from std_msgs.msg import Int64
from pkm_dynamics.ros.qos import RELIABLE_INPUT_QOS
from pkm_dynamics.ros.stream import StreamRunner
rclpy.init()
parent, talker = rclpy.create_node('lane_memory_parent'), rclpy.create_node('lane_memory_talker')
served = [0]
runner = StreamRunner(parent)
runner.subscribe(Int64, 'memory_ticks', lambda _m: served.__setitem__(0, served[0] + 1),
                 RELIABLE_INPUT_QOS)
pub = talker.create_publisher(Int64, 'memory_ticks', RELIABLE_INPUT_QOS)
runner.start()

def wait(pred):
    end = time.monotonic() + 20
    while not pred() and time.monotonic() < end:
        time.sleep(0.002)
    assert pred(), 'the lane did not serve'

def send(n):
    for k in range(n):
        pub.publish(Int64(data=k))
        if k % 100 == 99:         # bursts of 100: the reliable queue (1000) always holds
            wait(lambda: served[0] >= sent[0] + k + 1 - 100)
    sent[0] += n
    wait(lambda: served[0] >= sent[0])
wait(lambda: pub.get_subscription_count() == 1)
sent = [0]
send(1000)
gc.collect()
tracemalloc.start()
before = tracemalloc.get_traced_memory()[0]
send(int(sys.argv[1]))
gc.collect()
print(tracemalloc.get_traced_memory()[0] - before)
runner.close()
"""


def test_a_serving_lane_keeps_no_memory_per_message(ros_domain):
    """Between a start and a stop a lane may serve for hours: its loop must not keep anything per
    message (rclpy 7.1.6's spin_until_future_complete added a done callback to its future at every
    wait, about 270 bytes per message until the next stop). In a process of its own (no other
    traffic), the Python memory traced over 1500 messages after a warm-up of 1000 grows by less than
    40 bytes per message (measured: 270 with one wake future per start)."""
    import os
    import subprocess
    import sys
    n = 1500
    out = subprocess.run([sys.executable, '-c', LANE_MEMORY_PROBE, str(n)], capture_output=True,
                         text=True, timeout=120, env=dict(os.environ, ROS_DOMAIN_ID=str(ros_domain)))
    assert out.returncode == 0, out.stderr[-2000:]
    growth = int(out.stdout.split()[-1])
    assert growth < 40 * n, f'{growth / n:.0f} bytes per message kept by the lane'
