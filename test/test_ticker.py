"""pkm_dynamics.ros.ticker: the sim node's integration loop (ROS-free). Bounds are one-sided in
the direction a loaded machine cannot break: it only makes sleeps and ticks longer."""
import threading
import time

from pkm_dynamics.ros.ticker import Ticker


def _ticker(tick, period=0.01, on_error=lambda exc: True, on_slow=lambda *a: None, report_s=10.0,
            name='test_ticker'):
    return Ticker(tick, lambda: period, name, on_error, on_slow, report_s)


def test_a_late_tick_is_never_made_up_by_a_burst():
    """After three ticks five periods long, the schedule starts again from the end of the last
    one: tick k (k >= 4) starts no earlier than k - 4 periods after it (a catch-up would run
    ticks 4, 5, ... back to back)."""
    starts, ends, period = [], [], 0.01

    def tick():
        starts.append(time.monotonic())
        if len(starts) <= 3:
            time.sleep(0.05)
        ends.append(time.monotonic())
    t = _ticker(tick, period)
    t.resume()
    deadline = time.monotonic() + 30
    while len(starts) < 12 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert t.pause(5) and t.close(5)
    early = [k for k in range(3, 12) if starts[k] < ends[2] + (k - 3) * period - 1e-4]
    assert len(starts) >= 12 and not early, [starts[k] - ends[2] for k in range(3, 12)]


def test_pause_waits_for_the_tick_under_way_and_nothing_ticks_after_it():
    inside, count = threading.Event(), []

    def tick():
        inside.set()
        time.sleep(0.1)
        count.append(1)
        inside.clear()
    t = _ticker(tick, 0.001)
    t.resume()
    assert inside.wait(10)
    assert t.pause(10)
    assert not inside.is_set()
    n = len(count)
    time.sleep(0.05)
    assert len(count) == n and not t.active
    assert t.close(5) and not t.alive


def test_one_thread_over_pause_and_resume_cycles_and_a_new_period_applies():
    ticks, period = [], [0.002]
    t = Ticker(lambda: ticks.append(time.monotonic()), lambda: period[0], 'cycled_ticker',
               lambda exc: True, lambda *a: None)
    before = threading.active_count()
    for _ in range(20):
        t.resume()
        time.sleep(0.005)
        assert t.pause(5)
    assert threading.active_count() == before
    assert [th.name for th in threading.enumerate()].count('cycled_ticker') == 1
    period[0] = 0.05
    n = len(ticks)
    resumed = time.monotonic()
    t.resume()
    deadline = time.monotonic() + 30
    while len(ticks) < n + 3 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert t.pause(5) and t.close(5)
    early = [j for j in range(3) if ticks[n + j] < resumed + (j + 1) * 0.05 - 1e-4]
    assert not early, [b - resumed for b in ticks[n:]]
    assert not any(th.name == 'cycled_ticker' for th in threading.enumerate())


def test_errors_go_to_on_error_which_decides_whether_to_go_on():
    seen, calls = [], []

    def tick():
        calls.append(1)
        raise RuntimeError(f'tick {len(calls)}')
    t = _ticker(tick, 0.001, on_error=lambda exc: (seen.append(str(exc)), len(seen) < 3)[1])
    t.resume()
    t._thread.join(10)
    assert not t.alive and seen == ['tick 1', 'tick 2', 'tick 3']
    assert t.pause(1) and t.close(1)


def test_a_rate_that_is_not_held_is_reported_with_the_ticks_per_second():
    slow = []
    t = _ticker(lambda: time.sleep(0.005), 0.001, on_slow=lambda *a: slow.append(a), report_s=0.2)
    t.resume()
    deadline = time.monotonic() + 30
    while not slow and time.monotonic() < deadline:
        time.sleep(0.02)
    assert t.close(5)
    ticks_per_second, period = slow[0]
    assert ticks_per_second <= 200 and period == 0.001
    held = []
    t = _ticker(lambda: None, 0.05, on_slow=lambda *a: held.append(a), report_s=0.2)
    t.resume()
    time.sleep(0.5)
    assert t.close(5)
    assert held == [] or held[0][0] < 20      # a loaded machine may make even this late
