"""What a recording keeps in memory (pkm_dynamics/ros/recorder.py, "Memory"): nothing per
message, one MCAP chunk index per chunk (the file's summary needs them at close) and nothing else.
The soak's recording phase (bench/soak.py) closes a chunk a second; the bound here turns that
into at most CHUNK_BYTES * 3600 per recorded hour of the node's growth."""
import gc
import tracemalloc

import pytest

pytest.importorskip('mcap')

CHUNK_BYTES = 800       # measured: about 710 bytes per chunk with three topics (2.6 MB per hour)
TOPICS = ('/platform/state', '/pkm_dynamics/joint_efforts', '/pkm_dynamics/leg_joint_states')


def _kept_bytes(recorder, chunks, per_chunk, payload, clock):
    """Bytes that stay allocated after ``chunks`` flushes of ``per_chunk`` messages per topic."""
    gc.collect()
    before = tracemalloc.take_snapshot()
    for _ in range(chunks):
        for _ in range(per_chunk):
            for topic in TOPICS:
                clock[0] += 1000
                assert recorder.write(topic, payload, type_name='std_msgs/msg/Float64MultiArray')
        recorder.flush()
    gc.collect()
    after = tracemalloc.take_snapshot()
    return sum(s.size_diff for s in after.compare_to(before, 'filename'))


def test_a_recording_keeps_one_chunk_index_per_chunk_and_nothing_per_message(tmp_path):
    from pkm_dynamics.ros.recorder import Recorder
    clock = [1_700_000_000_000_000_000]
    recorder = Recorder(tmp_path / 'memory.mcap', clock=lambda: clock[0], flush_interval=None)
    payload = bytes(240)          # a serialized 6UPS platform/state is about this size
    tracemalloc.start()
    try:
        _kept_bytes(recorder, 20, 40, payload, clock)   # topics registered, buffers at full size
        few = _kept_bytes(recorder, 100, 10, payload, clock) / 100
        many = _kept_bytes(recorder, 100, 40, payload, clock) / 100
    finally:
        tracemalloc.stop()
        recorder.close()
    assert 0 < few < CHUNK_BYTES, f'{few:.0f} bytes kept per chunk'
    assert many < CHUNK_BYTES, f'{many:.0f} bytes kept per chunk of 120 messages'
    # four times the messages per chunk keep nothing more (under half a byte per message)
    assert many - few < 45, f'{(many - few) / 90:.2f} bytes kept per message'
    from pkm_dynamics.bags.reader import read_bag
    bag = read_bag(tmp_path / 'memory.mcap')
    assert bag.complete and bag.count(TOPICS[0]) == 20 * 40 + 100 * 10 + 100 * 40
