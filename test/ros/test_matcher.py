"""StampMatcher: pure Python, no ROS needed."""
import random

import pytest

from pkm_dynamics.ros.matcher import KINDS, StampMatcher

MS = 1_000_000
SEC = 1_000_000_000


def feed(m, kind, t, tag=None):
    return m.add(kind, t, tag if tag is not None else (kind, t))


def test_equal_stamps_any_order():
    m = StampMatcher(0)
    assert feed(m, 'twist', 5) is None
    assert feed(m, 'accel', 5) is None
    out = feed(m, 'pose', 5)
    assert out == {'pose': (5, ('pose', 5)), 'twist': (5, ('twist', 5)), 'accel': (5, ('accel', 5))}
    assert m.matched == 1 and m.dropped_total == 0
    assert all(m.pending(k) == 0 for k in ('pose', 'twist', 'accel'))


def test_zero_tolerance_rejects_near_stamps():
    m = StampMatcher(0)
    feed(m, 'pose', 10)
    feed(m, 'twist', 11)
    assert feed(m, 'accel', 10) is None
    assert m.matched == 0


def test_tolerance_matches_closest():
    m = StampMatcher(2 * MS)
    feed(m, 'pose', 100 * MS)
    feed(m, 'twist', 99 * MS)
    feed(m, 'twist', 101 * MS + MS // 2)
    out = feed(m, 'accel', 100 * MS + MS // 10)
    assert out['twist'][0] == 99 * MS
    assert out['pose'][0] == 100 * MS
    # the later twist is still buffered and not dropped (within max_age)
    assert m.pending('twist') == 1 and m.dropped_total == 0


def test_tolerance_spread_is_checked_across_all_three():
    m = StampMatcher(2 * MS)
    feed(m, 'twist', 98 * MS)
    feed(m, 'accel', 102 * MS)
    # each is within 2 ms of the pose, but 4 ms from each other
    assert feed(m, 'pose', 100 * MS) is None
    assert m.matched == 0


def test_unmatched_dropped_after_max_age():
    m = StampMatcher(0, max_age_ns=10)
    feed(m, 'pose', 1)          # its twist/accel never come
    feed(m, 'twist', 2)         # its pose/accel never come
    feed(m, 'pose', 3)
    feed(m, 'twist', 3)
    assert feed(m, 'accel', 3) is not None
    assert m.dropped_total == 0 and m.pending('pose') == 1
    feed(m, 'accel', 12)        # newest 12: stamps < 2 are too old
    assert m.dropped == {'pose': 1, 'twist': 0, 'accel': 0}
    feed(m, 'accel', 13)
    assert m.dropped == {'pose': 1, 'twist': 1, 'accel': 0}
    assert feed(m, 'twist', 1) is None      # arrives too late (one straggler: no reset)
    assert m.dropped == {'pose': 1, 'twist': 2, 'accel': 0} and m.time_jumps == 0
    assert m.pending('pose') == m.pending('twist') == 0 and m.pending('accel') == 2


def test_bounded_buffer_drops_oldest():
    m = StampMatcher(0, capacity=5)
    for t in range(12):
        feed(m, 'pose', t)
    assert m.pending('pose') == 5
    assert m.dropped['pose'] == 7
    feed(m, 'twist', 11)
    assert feed(m, 'accel', 11)['pose'][0] == 11
    assert m.dropped['pose'] == 7 and m.pending('pose') == 4


def test_overflow_with_old_message():
    m = StampMatcher(0, capacity=2)
    feed(m, 'pose', 10)
    feed(m, 'pose', 20)
    assert feed(m, 'pose', 5) is None      # older than the buffer: dropped itself
    assert m.dropped['pose'] == 1 and m.pending('pose') == 2


def test_interleaved_stream_with_loss_counts_exactly():
    rnd = random.Random(7)
    m = StampMatcher(0, capacity=50, max_age_ns=10)
    lost = {'pose': set(), 'twist': set(), 'accel': set()}
    out = []
    events = []
    for t in range(1, 201):
        for k in ('pose', 'twist', 'accel'):
            if rnd.random() < 0.05:
                lost[k].add(t)
            else:
                events.append((t + rnd.random() * 3, k, t))   # arrival jitter, reordering
    events.sort()
    for _, k, t in events:
        r = feed(m, k, t)
        if r:
            out.append(r['pose'][0])
    expected = [t for t in range(1, 201) if not any(t in s for s in lost.values())]
    assert sorted(out) == expected   # emitted in completion order
    m.clear()
    sent = sum(200 - len(s) for s in lost.values())
    assert 3 * len(out) + m.dropped_total == sent


def test_bad_arguments():
    with pytest.raises(ValueError):
        StampMatcher(-1)
    with pytest.raises(ValueError):
        StampMatcher(0, capacity=0)


def _stream(m, t0, n, step=MS):
    return sum(1 for k in range(n) for kind in KINDS if feed(m, kind, t0 + k * step) is not None)


def test_one_stamp_far_ahead_does_not_kill_the_input():
    """One PoseStamped at sec = 2e9 made every later triple unmatched."""
    m = StampMatcher(0)
    assert _stream(m, 10 * SEC, 5) == 5
    assert feed(m, 'pose', 2 * 10**9 * SEC) is None
    assert m.time_jumps == 1
    assert _stream(m, 10 * SEC + 5 * MS, 100) == 100


def test_backward_jump_resets_and_looped_playback_keeps_matching():
    m = StampMatcher(0)
    assert _stream(m, 10 * SEC, 1000) == 1000
    for loop in range(2):          # each loop restarts in time: its first set is lost, no more
        assert _stream(m, 10 * SEC, 1000) == 999, loop
    assert m.time_jumps == 2


def test_confirmed_forward_jump_moves_on():
    m = StampMatcher(0, confirm=3)
    assert _stream(m, 10 * SEC, 3) == 3
    # time really jumps 100 s ahead: the first two stamps are refused, then it follows
    assert _stream(m, 110 * SEC, 50) == 49
    assert m.time_jumps == 3


def test_backward_jump_seen_interleaved_across_the_topics():
    """The executor serves the three topics in turn, so the old and the new time interleave."""
    m = StampMatcher(0)
    for k in range(3):
        assert _stream(m, 100 * SEC, 1) == 1 if k == 0 else True
    for kind in KINDS:
        feed(m, kind, 100 * SEC + MS)            # the last set of the old time
        feed(m, kind, 10 * SEC)                  # and the first of the new, interleaved
    assert m.time_jumps == 1
    assert _stream(m, 10 * SEC + MS, 10) == 10


def test_a_straggler_of_the_old_time_after_a_backward_jump_does_not_reset_again():
    """On a loaded machine the three topics' callbacks run out of order: the last accel of the
    old time (a looped bag's end) arrived after the new time's first sets had reset the matcher.
    Accepted, it moved the newest stamp back to the old time and the new time reset it again
    (CI: two jumps counted for one loop)."""
    m = StampMatcher(0)
    assert _stream(m, 11 * SEC, 100) == 100              # old time, ends at 11.099 s
    last = 11 * SEC + 99 * MS
    for t in (10 * SEC, 10 * SEC + MS):                  # the new time, 1.1 s back
        feed(m, 'pose', t)
        feed(m, 'twist', t)
    assert m.time_jumps == 1
    assert feed(m, 'accel', last) is None               # the old time's straggler: dropped
    assert feed(m, 'accel', 10 * SEC + MS) is not None  # the new time's set completes
    assert _stream(m, 10 * SEC + 2 * MS, 50) == 50
    assert m.time_jumps == 1
    # the new time goes on through the old time's window (10.6-11.1 s) and past it
    assert _stream(m, 10 * SEC + 52 * MS, 120, step=10 * MS) == 120
    assert m.time_jumps == 1 and m.dropped_total == 2 + 1     # 2 jump candidates, 1 straggler


def test_time_going_back_to_the_old_time_after_a_reset_is_followed():
    """Stragglers of the old time are dropped, but a source that really returns to it (three
    consistent stamps) is followed: one late message must never silence the old time for good."""
    m = StampMatcher(0)
    assert _stream(m, 100 * SEC, 5) == 5
    assert _stream(m, 10 * SEC, 5) == 4                  # back 90 s: one set lost
    assert m.time_jumps == 1
    assert _stream(m, 100 * SEC + 4 * MS, 5) == 4        # and forward to the old time again
    assert m.time_jumps == 2
