"""The MCAP recorder (pkm_dynamics/ros/recorder.py): writing from a real rclpy node, thread
safety, readable after close, and after a kill -9 up to the last complete chunk."""
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from ros_helpers import wait_for, wait_matched

REPO = Path(__file__).resolve().parents[2]
BAGS = REPO / 'bags'


def recorded_states(robot, n):
    from mcap.reader import make_reader
    with open(BAGS / f'{robot}.mcap', 'rb') as f:
        return [bytes(m.data) for _, _, m in make_reader(f).iter_messages(topics=['/platform/state'])][:n]


def test_recorder_in_a_real_node_then_offline_replay(harness_factory, tmp_path):
    """A recording node next to the running pkm_dynamics node writes its inputs and outputs from
    executor callbacks; the file reads back complete and replays offline within 1e-8."""
    import rclpy
    from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from pkm_dynamics.ros.interfaces import PlatformState
    from pkm_dynamics.ros.recorder import Recorder
    from pkm_dynamics.bags.reader import efforts, input_states, read_bag
    from pkm_dynamics.bags.replay import replay

    h = harness_factory(robot='6UPS')
    path = tmp_path / 'session.mcap'
    rec = Recorder(path, Recorder.robot_info(h.node.stream.base, node_name=h.node.get_name()), chunk_size=8192)
    rnode = rclpy.create_node('pkm_recorder_test', context=h.node.context)
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    subs = [rnode.create_subscription(PlatformState, '/platform/state',
                                      lambda m: rec.write('/platform/state', m), qos,
                                      callback_group=MutuallyExclusiveCallbackGroup()),
            rnode.create_subscription(JointState, '/pkm_dynamics/joint_efforts',
                                      lambda m: rec.write('/pkm_dynamics/joint_efforts', m), qos,
                                      callback_group=MutuallyExclusiveCallbackGroup())]
    h.node.executor.add_node(rnode)
    pub = h.pub(PlatformState, '/platform/state')
    wait_matched(subs)
    states = recorded_states('6UPS', 200)
    for k, data in enumerate(states):
        assert wait_for(lambda: len(h.efforts) > k - 40, 20)
        pub.publish(data)
    assert wait_for(lambda: rec.counts.get('/pkm_dynamics/joint_efforts', 0) >= len(states)
                    and rec.counts.get('/platform/state', 0) >= len(states), 20), rec.counts
    rec.close()
    assert rec.write('/platform/state', PlatformState()) is False        # after close: ignored
    bag = read_bag(path)
    assert bag.complete and bag.profile == 'ros2' and bag.info['robot'] == '6UPS'
    assert bag.info['definition_sha256'] == h.node.stream.base.structure_sha256
    assert bag.count('/platform/state') == bag.count('/pkm_dynamics/joint_efforts') == len(states)
    s = input_states(bag)
    assert list(s.stamp_ns) == sorted(s.stamp_ns)
    e = efforts(bag)
    np.testing.assert_array_equal(np.sort(e.stamp_ns), s.stamp_ns)
    r = replay(path)
    assert r.samples == len(states) and r.skipped == 0 and r.max_rel <= 1e-8
    assert np.ptp(r.computed, axis=0).max() > 1e-3
    rnode.destroy_node()


def test_node_parameter_record_path(request, tmp_path):
    """Once node.py wires ``record_path``: a run of the node is logged and closes on shutdown."""
    from pkm_dynamics.ros.params import PARAMETERS
    if 'record_path' not in PARAMETERS:
        pytest.skip('node.py does not have the record_path parameter yet')
    from pkm_dynamics.ros.interfaces import PlatformState
    from pkm_dynamics.bags.replay import replay
    path = tmp_path / 'node.mcap'
    h = request.getfixturevalue('harness_factory')(robot='3RRR', record_path=str(path))
    pub = h.pub(PlatformState, '/platform/state')
    states = recorded_states('3RRR', 50)
    for data in states:
        pub.publish(data)
    assert wait_for(lambda: len(h.efforts) >= len(states), 20)
    h.node.close()
    r = replay(path)
    assert r.samples == len(states) and r.max_rel <= 1e-8


def test_unwritable_path_is_a_bag_error(tmp_path):
    from pkm_dynamics.bags import BagError
    from pkm_dynamics.ros.recorder import Recorder
    blocker = tmp_path / 'file'
    blocker.write_text('x')
    with pytest.raises(BagError, match='record_path'):
        Recorder(blocker / 'sub' / 'x.mcap')
    with pytest.raises(BagError, match='cannot write'):
        Recorder(tmp_path)                                    # a folder, not a file


def _joint_state(k):
    from sensor_msgs.msg import JointState
    js = JointState()
    js.name, js.effort = ['j'], [float(k)]
    return js


def test_a_slow_disk_never_blocks_the_writer_and_drops_are_counted(tmp_path):
    """The caller's write only queues (the file work is the writer thread's): while the disk is
    stalled, writes return at once, a full queue drops and counts, and after the stall every
    message that was accepted is in the file, in order."""
    from pkm_dynamics.ros.recorder import Recorder
    from pkm_dynamics.bags.reader import read_bag
    rec = Recorder(tmp_path / 'stall.mcap', {'robot': 'none'}, max_pending=50)
    stalled, release = threading.Event(), threading.Event()
    real_write = rec._writer.write

    def slow_write(*args, **kwargs):
        stalled.set()
        release.wait(10)
        return real_write(*args, **kwargs)
    rec._writer.write = slow_write
    t0 = time.monotonic()
    accepted = [k for k in range(200) if rec.write('/x', _joint_state(k), stamp_ns=10**9 + k)]
    elapsed = time.monotonic() - t0
    assert stalled.wait(5)
    release.set()
    rec.close()
    assert elapsed < 5.0                                  # nobody waited for the stalled disk
    assert rec.dropped == 200 - len(accepted) and 40 <= len(accepted) <= 51
    bag = read_bag(tmp_path / 'stall.mcap')
    assert bag.complete and [m.effort[0] for _, m in bag.messages['/x']] == [float(k) for k in accepted]


def test_the_queue_is_bounded_in_bytes_and_its_counts_are_reported(tmp_path):
    """Whatever the message count allows, the queue never holds more than max_pending_bytes of
    serialized messages (the memory a stalled writer can take); status() says what waits, what
    was refused and, after the stall, that everything accepted was written."""
    from pkm_dynamics.ros.recorder import Recorder
    payload = bytes(300)
    rec = Recorder(tmp_path / 'bytes.mcap', {'robot': 'none'}, max_pending=10_000,
                   max_pending_bytes=3000)
    stalled, release = threading.Event(), threading.Event()
    real_write = rec._writer.write

    def slow_write(*args, **kwargs):
        stalled.set()
        release.wait(10)
        return real_write(*args, **kwargs)
    rec._writer.write = slow_write
    first = rec.write('/x', payload, 1, 'std_msgs/msg/String')
    assert first and stalled.wait(5)           # the writer holds the first message
    accepted = 1 + sum(rec.write('/x', payload, 2 + k, 'std_msgs/msg/String') for k in range(100))
    status = rec.status()
    # the bytes not yet written count, the message being written included
    assert accepted == 3000 // 300 and status['record_dropped'] == 101 - accepted
    assert status['record_pending'] == accepted - 1 and status['record_pending_bytes'] == 3000
    release.set()
    rec.close()
    status = rec.status()
    assert status['record_written'] == accepted and status['record_pending'] == 0
    assert status['record_pending_bytes'] == 0


def test_a_failed_file_write_is_raised_by_the_next_call(tmp_path):
    from pkm_dynamics.bags import BagError
    from pkm_dynamics.ros.recorder import Recorder
    rec = Recorder(tmp_path / 'fail.mcap', {'robot': 'none'})

    def broken(*args, **kwargs):
        raise OSError(28, 'No space left on device')
    rec._writer.write = broken
    assert rec.write('/x', _joint_state(0))
    with pytest.raises(BagError, match='writing failed .*No space left'):
        rec.flush()
    with pytest.raises(BagError, match='writing failed'):
        rec.write('/x', _joint_state(1))
    rec.close()


def test_flush_racing_close_returns(tmp_path):
    from pkm_dynamics.ros.recorder import Recorder
    for i in range(20):
        rec = Recorder(tmp_path / f'race{i}.mcap', {'robot': 'none'})
        rec.write('/x', _joint_state(0))
        flusher = threading.Thread(target=rec.flush)
        flusher.start()
        rec.close()
        flusher.join(5)
        assert not flusher.is_alive()


def test_concurrent_writers(tmp_path):
    from sensor_msgs.msg import JointState
    from pkm_dynamics.ros.recorder import Recorder
    from pkm_dynamics.bags.reader import read_bag
    path = tmp_path / 'threads.mcap'
    rec = Recorder(path, {'robot': 'none'}, chunk_size=4096)
    n_threads, n_msgs = 8, 300
    barrier = threading.Barrier(n_threads)

    def work(i):
        barrier.wait()
        for k in range(n_msgs):
            js = JointState()
            js.name = [f't{i}']
            js.effort = [float(k)]
            js.header.stamp.sec = k
            rec.write(f'/writer{i % 4}/joint_efforts', js, stamp_ns=10**9 + k)
    threads = [threading.Thread(target=work, args=(i,)) for i in range(n_threads)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    rec.close()
    rec.close()                                           # twice is fine
    bag = read_bag(path)
    assert bag.complete and sum(bag.count(t) for t in bag.topics) == n_threads * n_msgs
    for topic, msgs in bag.messages.items():
        for i in {int(m.name[0][1:]) for _, m in msgs}:   # per writer: its own call order
            seq = [m.effort[0] for _, m in msgs if m.name[0] == f't{i}']
            assert seq == [float(k) for k in range(n_msgs)]


CHILD = textwrap.dedent('''
    import sys, time
    from sensor_msgs.msg import JointState
    from pkm_dynamics.ros.recorder import Recorder
    rec = Recorder(sys.argv[1], {'robot': 'kill-test'}, chunk_size=2048, flush_interval=None)
    k = 0
    while True:
        js = JointState()
        js.name = ['a', 'b']
        js.effort = [float(k), -float(k)]
        js.header.stamp.sec = k
        rec.write('/pkm_dynamics/joint_efforts', js, stamp_ns=10**9 + k)
        k += 1
        if k % 50 == 0:
            rec.flush()                         # from here on, messages 0..k-1 are on disk
            print(k, flush=True)
        time.sleep(0.0005)
''')


def test_kill_9_loses_at_most_the_last_chunk(tmp_path):
    from mcap.reader import make_reader
    from pkm_dynamics.bags.errors import BagError
    from pkm_dynamics.bags.reader import read_bag
    path = tmp_path / 'killed.mcap'
    p = subprocess.Popen([sys.executable, '-c', CHILD, str(path)], stdout=subprocess.PIPE, text=True,
                         env=dict(os.environ))
    flushed = 0
    try:
        end = time.monotonic() + 60
        while flushed < 600 and time.monotonic() < end:
            line = p.stdout.readline()
            if not line:
                break
            flushed = int(line)
        assert flushed >= 600, f'child recorded only {flushed} messages'
        os.kill(p.pid, signal.SIGKILL)
        p.wait(timeout=10)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        p.stdout.close()
    assert p.returncode == -signal.SIGKILL
    with pytest.raises(BagError, match='truncated'):
        read_bag(path)
    with open(path, 'rb') as f, pytest.raises(Exception):
        list(make_reader(f).iter_messages())               # no summary/footer: the seeking reader fails
    bag = read_bag(path, allow_truncated=True)
    assert not bag.complete and bag.info['robot'] == 'kill-test'
    got = [m.effort[0] for _, m in bag.messages['/pkm_dynamics/joint_efforts']]
    assert len(got) >= flushed                               # everything up to the last flush survived
    assert got == [float(k) for k in range(len(got))]        # in order, no gaps, nothing garbled
    # the chunk being built is all that can be lost: chunk_size 2048 B holds < 100 such messages
    assert len(got) < flushed + 100 + 50


def test_recorder_memory_per_recorded_hour_is_bounded(tmp_path):
    """A 1 kHz recording of a 6UPS-sized stream (state in, efforts out), flushed once per second
    as the node does: the memory it keeps (the MCAP writer's chunk indexes, traced with
    tracemalloc) grows by less than 5 MB per recorded hour, extrapolated from 30 recorded
    seconds after a warm-up of 5."""
    import tracemalloc
    from pkm_dynamics.ros.recorder import Recorder
    state, efforts = bytes(range(180)), bytes(range(200)) + bytes(100)
    rec = Recorder(tmp_path / 'hour.mcap', {'robot': 'memory-test'}, clock=lambda: 0,
                   flush_interval=None)

    def record(seconds, t0):
        for s in range(seconds):
            for k in range(1000):
                t = (t0 + s) * 1_000_000_000 + k * 1_000_000
                rec.write('/platform/state', state, t, 'pkm_dynamics/msg/PlatformState')
                rec.write('/pkm_dynamics/joint_efforts', efforts, t, 'sensor_msgs/msg/JointState')
            rec.flush()
    record(5, 0)
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        record(30, 5)
        growth = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
        rec.close()
    per_hour_mb = growth * 120 / 1e6
    print(f'\nrecorder memory: {per_hour_mb:.2f} MB per recorded hour')
    assert rec.dropped == 0
    assert per_hour_mb < 5.0, f'{per_hour_mb:.1f} MB per recorded hour'


CHUNK_BYTES = 800       # measured: about 710 bytes per chunk with three topics (2.6 MB per hour)
RECORDED_TOPICS = ('/platform/state', '/pkm_dynamics/joint_efforts',
                   '/pkm_dynamics/leg_joint_states')


def _kept_bytes(recorder, chunks, per_chunk, payload, clock):
    """Bytes that stay allocated after ``chunks`` flushes of ``per_chunk`` messages per topic."""
    import gc
    import tracemalloc
    gc.collect()
    before = tracemalloc.take_snapshot()
    for _ in range(chunks):
        for _ in range(per_chunk):
            for topic in RECORDED_TOPICS:
                clock[0] += 1000
                assert recorder.write(topic, payload, type_name='std_msgs/msg/Float64MultiArray')
        recorder.flush()
    gc.collect()
    after = tracemalloc.take_snapshot()
    return sum(s.size_diff for s in after.compare_to(before, 'filename'))


def test_a_recording_keeps_one_chunk_index_per_chunk_and_nothing_per_message(tmp_path):
    """What the bound above is made of: nothing per message, one MCAP chunk index per chunk
    (the file's summary needs them at close; about 710 bytes with three topics) and nothing else:
    four times the messages per chunk keep no more."""
    import tracemalloc
    from pkm_dynamics.ros.recorder import Recorder
    clock = [1_700_000_000_000_000_000]
    recorder = Recorder(tmp_path / 'memory.mcap', clock=lambda: clock[0], flush_interval=None)
    payload = bytes(240)          # a serialized 6UPS platform/state is about this size
    tracemalloc.start()
    try:
        _kept_bytes(recorder, 5, 40, payload, clock)    # topics registered, buffers at full size
        few = _kept_bytes(recorder, 60, 10, payload, clock) / 60
        many = _kept_bytes(recorder, 60, 40, payload, clock) / 60
    finally:
        tracemalloc.stop()
        recorder.close()
    assert 0 < few < CHUNK_BYTES, f'{few:.0f} bytes kept per chunk'
    assert many < CHUNK_BYTES, f'{many:.0f} bytes kept per chunk of 120 messages'
    # four times the messages per chunk keep nothing more (under half a byte per message)
    assert many - few < 45, f'{(many - few) / 90:.2f} bytes kept per message'
    from pkm_dynamics.bags.reader import read_bag
    bag = read_bag(tmp_path / 'memory.mcap')
    assert bag.complete and bag.count(RECORDED_TOPICS[0]) == 5 * 40 + 60 * 10 + 60 * 40
