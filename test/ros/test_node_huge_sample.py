"""One huge garbage sample on platform/state does not silence its publisher (docs/middleware.md).

A reliable DDS reader hands over one writer's samples in order: a fragmented sample it cannot
complete would hold back every later sample of that writer, while a new writer's still arrive.
Here a publisher in another process (its own participant, so the samples cross the real
transport: shared memory or UDP, fragmented) with KEEP_ALL history (it never drops the big
sample on its own) sends good states, a 20 MB sample of CDR-headed garbage, good states, 20 MB of
random bytes, good states; the node must answer every good state of that same publisher.
"""
import os
import subprocess
import sys
import textwrap

import pytest

from ros_helpers import wait_for

pytestmark = pytest.mark.ros
HUGE = 20 * 1000 * 1000

PUBLISHER = textwrap.dedent('''
    import os, sys, time
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from pkm_dynamics import load_model
    from pkm_dynamics.ros.interfaces import PlatformState
    from pkm_dynamics.ros.messages import platform_state_msg
    from pkm_dynamics.kinematics.trajectory import smooth_trajectory
    rclpy.init(domain_id=int(sys.argv[1]))
    node = rclpy.create_node('huge_sample_publisher')
    pub = node.create_publisher(PlatformState, '/platform/state', QoSProfile(
        history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE))
    end = time.monotonic() + 60
    while pub.get_subscription_count() < 1 and time.monotonic() < end:
        time.sleep(0.05)
    print('matched', pub.get_subscription_count(), flush=True)
    time.sleep(0.5)                               # the node's side of the match, too
    model = load_model('3RRR')
    motion = smooth_trajectory(model.definition, model.values, duration=0.3, rate=50.0)
    states = list(zip(*(a.tolist() for a in motion.arrays())))[:15]
    size = int(sys.argv[2])
    bad = [bytes([0, 1, 0, 0]) + os.urandom(size - 4), os.urandom(size)]
    for k, state in enumerate(states):
        if k in (5, 10):
            pub.publish(bad[k // 5 - 1])          # published as serialized bytes
            time.sleep(0.2)
        pub.publish(platform_state_msg(state, (k + 1) * 1_000_000_000))
        time.sleep(0.02)
    print('published', flush=True)
    time.sleep(float(sys.argv[3]))                # the writer keeps its history until then
''')


def test_a_huge_garbage_sample_does_not_silence_its_publisher(harness_factory, ros_domain):
    h = harness_factory(robot='3RRR')
    proc = subprocess.Popen([sys.executable, '-c', PUBLISHER, str(ros_domain), str(HUGE), '40'],
                            env=dict(os.environ), stdout=subprocess.PIPE, text=True)
    try:
        answered = wait_for(lambda: len(h.efforts) >= 15, timeout=90)
    finally:
        proc.kill()
        said = proc.communicate()[0]
    stamps = sorted(m.header.stamp.sec for m in h.efforts)
    assert answered and stamps == list(range(1, 16)), f'answered {stamps} of 1..15; publisher: {said}'
