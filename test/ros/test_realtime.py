"""Real-time knobs (realtime.py, node parameters realtime_priority and cpu_dma_latency_us):
applied where permitted, refused softly with a reason where not, never a failed stream."""
import os
import struct
import threading

import pytest

from pkm_dynamics.ros.realtime import CpuLatencyRequest, set_fifo_priority
from ros_helpers import state_msg, trajectory, wait_for


def in_thread(fn):
    """Run fn in a throwaway thread (scheduling changes stay with that thread); its result."""
    out = []
    t = threading.Thread(target=lambda: out.append((fn(), os.sched_getscheduler(0))))
    t.start()
    t.join(10)
    return out[0]


def test_cpu_latency_request_writes_and_releases(tmp_path):
    target = tmp_path / 'cpu_dma_latency'
    target.write_bytes(b'')
    req = CpuLatencyRequest(7, path=str(target))
    assert req.hold() is None and req.held
    assert struct.unpack('=i', target.read_bytes()) == (7,)
    req.release()
    assert not req.held
    req.release()                                          # idempotent


def test_cpu_latency_request_off_and_refused(tmp_path):
    off = CpuLatencyRequest(-1, path=str(tmp_path / 'never'))
    assert off.hold() is None and not off.held
    assert not (tmp_path / 'never').exists()
    missing = CpuLatencyRequest(0, path=str(tmp_path / 'no' / 'such'))
    reason = missing.hold()
    assert not missing.held and 'refused' in reason and str(tmp_path / 'no' / 'such') in reason
    assert missing.hold() == reason and not missing.held      # asked again: the same reason


def test_fifo_priority_applied_or_refused_with_reason():
    assert in_thread(lambda: set_fifo_priority(0)) == (None, os.SCHED_OTHER)
    reason, policy = in_thread(lambda: set_fifo_priority(1))
    assert (reason is None and policy == os.SCHED_FIFO) or (
        'refused' in reason and policy == os.SCHED_OTHER)
    reason, policy = in_thread(lambda: set_fifo_priority(200))   # outside 1..99: refused
    assert 'refused' in reason and policy == os.SCHED_OTHER


def test_node_stream_threads_get_the_priority(harness_factory):
    from pkm_dynamics import load_model
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR', realtime_priority=1, cpu_dma_latency_us=-1)
    d = h.node.describe_parameter('realtime_priority')
    assert d.read_only and (d.integer_range[0].from_value, d.integer_range[0].to_value) == (0, 99)
    d = h.node.describe_parameter('cpu_dma_latency_us')
    assert d.read_only and d.integer_range[0].from_value == -1
    runner = h.node._runner
    assert wait_for(lambda: runner.alive)
    for lane in runner._lanes.values():
        policy = os.sched_getscheduler(lane.thread.native_id)
        assert (policy == os.SCHED_FIFO) if not runner.priority_refused else (
            policy == os.SCHED_OTHER)
    states = trajectory(load_model('3RRR'), 5)
    pub = h.pub(PlatformState, '/platform/state')
    for k, s in enumerate(states):
        pub.publish(state_msg(s, 1_700_000_000_000_000_000 + k * 5_000_000))
    assert wait_for(lambda: len(h.efforts) == len(states), 20)     # the stream still serves
    h.diagnostics.clear()
    h.node.publish_diagnostics()
    assert wait_for(lambda: len(h.diagnostics) >= 1)
    values = {kv.key: kv.value for kv in h.diagnostics[-1].status[0].values}
    assert values['stream_scheduling'] == ('SCHED_FIFO 1' if not runner.priority_refused else
                                           f'normal ({runner.priority_refused})')
    assert values['cpu_dma_latency'] == 'none'


def test_node_out_of_range_priority_is_refused(ros_context):
    from rclpy.parameter import Parameter
    from pkm_dynamics.ros.node import PkmDynamicsNode
    with pytest.raises(Exception, match='realtime_priority'):
        PkmDynamicsNode(context=ros_context, parameter_overrides=[
            Parameter('realtime_priority', value=100), Parameter('autostart', value=False)])


def test_node_holds_the_cpu_latency_while_active(harness_factory, tmp_path, monkeypatch):
    from pkm_dynamics.ros import realtime
    target = tmp_path / 'cpu_dma_latency'
    target.write_bytes(b'')
    monkeypatch.setattr(realtime, 'CPU_DMA_LATENCY', str(target))
    h = harness_factory(robot='3RRR', cpu_dma_latency_us=5)
    assert h.node._realtime.latency_held and struct.unpack('=i', target.read_bytes()) == (5,)
    from rclpy.lifecycle import TransitionCallbackReturn as R
    assert h.node.trigger_deactivate() == R.SUCCESS
    assert not h.node._realtime.latency_held                   # released with the publishing
    assert h.node.trigger_activate() == R.SUCCESS and h.node._realtime.latency_held
    h.diagnostics.clear()
    h.node.publish_diagnostics()
    assert wait_for(lambda: len(h.diagnostics) >= 1)
    values = {kv.key: kv.value for kv in h.diagnostics[-1].status[0].values}
    assert values['cpu_dma_latency'] == '5 us held' and values['stream_scheduling'] == 'normal'


def test_node_refused_knobs_warn_show_and_stream_on(harness_factory, tmp_path, monkeypatch):
    """Without the privileges (stood in for: a refusing set_fifo_priority, a missing device) the
    node comes up, serves the stream at normal scheduling, and /diagnostics says why."""
    from pkm_dynamics import load_model
    from pkm_dynamics.ros import realtime, stream
    from pkm_dynamics.ros.interfaces import PlatformState
    monkeypatch.setattr(stream, 'set_fifo_priority',
                        lambda p: f'SCHED_FIFO priority {p} refused (PermissionError: test)')
    monkeypatch.setattr(realtime, 'CPU_DMA_LATENCY', str(tmp_path / 'missing'))
    h = harness_factory(robot='3RRR', realtime_priority=10, cpu_dma_latency_us=0)
    runner = h.node._runner
    assert wait_for(lambda: runner.alive)
    assert 'refused' in runner.priority_refused and not h.node._realtime.latency_held
    for lane in runner._lanes.values():
        assert os.sched_getscheduler(lane.thread.native_id) == os.SCHED_OTHER
    states = trajectory(load_model('3RRR'), 5)
    pub = h.pub(PlatformState, '/platform/state')
    for k, s in enumerate(states):
        pub.publish(state_msg(s, 1_700_000_000_000_000_000 + k * 5_000_000))
    assert wait_for(lambda: len(h.efforts) == len(states), 20)
    h.diagnostics.clear()
    h.node.publish_diagnostics()
    assert wait_for(lambda: len(h.diagnostics) >= 1)
    values = {kv.key: kv.value for kv in h.diagnostics[-1].status[0].values}
    assert values['stream_scheduling'].startswith('normal (SCHED_FIFO priority 10 refused')
    assert values['cpu_dma_latency'].startswith('not held (CPU latency request of 0 us refused')
    assert len(values['cpu_dma_latency']) <= 400
