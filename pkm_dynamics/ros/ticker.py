"""A periodic loop on one thread of its own, kept from the first resume to close (ROS-free).

The simulator node's integration runs here rather than on an rclpy timer (sim_node.py says why).
One thread for the whole life of the node, paused between a deactivate and the next activate: a
thread made anew per activation would make glibc hand its allocations to another malloc arena
(stream.StreamRunner keeps its lane threads for the same reason).

Pacing: ``tick()`` every ``period()`` s (read at every tick, so a new period applies from the
next one), each due a period after the one before. Ticks that fall behind are never made up by
a burst: when a tick ends after the next one was due, the next starts at once and the schedule
goes on from there. Every ``report_s`` s, if more than a tenth of the ticks were late,
``on_slow(ticks_per_second, period)`` says so.
"""
import threading
import time

LATE_FRACTION = 0.1       # ticks late per ticks run above which on_slow is called


class Ticker:
    """``tick()`` every ``period()`` s between :meth:`resume` and :meth:`pause`, on one thread.

    ``on_error(exc)`` gets an exception raised by ``tick`` and returns whether to go on (False
    ends the thread: the node is shutting down)."""

    def __init__(self, tick, period, name, on_error, on_slow, report_s=10.0):
        self._tick, self._period, self._on_error, self._on_slow = tick, period, on_error, on_slow
        self._report_s = report_s
        self._cond = threading.Condition()
        self._active = self._ticking = self._closing = False       # guarded by _cond
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    @property
    def active(self):
        return self._active

    def resume(self):
        """Start ticking (the first tick a period from now)."""
        with self._cond:
            self._active = True
            self._cond.notify_all()

    def pause(self, timeout):
        """Stop ticking once the tick under way returned; False if it did not within ``timeout``."""
        with self._cond:
            self._active = False
            self._cond.notify_all()
            if self._thread is threading.current_thread():
                return True
            return self._cond.wait_for(lambda: not self._ticking, timeout)

    def close(self, timeout):
        """pause, then end the thread (idempotent); False if it did not end within ``timeout``."""
        with self._cond:
            self._active, self._closing = False, True
            self._cond.notify_all()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout)
        return not self._thread.is_alive()

    @property
    def alive(self):
        return self._thread.is_alive()

    def _run(self):
        while True:
            with self._cond:
                self._ticking = False
                self._cond.notify_all()
                self._cond.wait_for(lambda: self._active or self._closing)
                if self._closing:
                    return
                self._ticking = True
            if not self._serve():
                with self._cond:
                    self._ticking = False
                    self._cond.notify_all()
                return

    def _serve(self):
        """Tick until paused; False if on_error asked to end."""
        start = time.monotonic()
        due, report_at, ticks, late = start + self._period(), start + self._report_s, 0, 0
        while True:
            with self._cond:
                if self._cond.wait_for(lambda: not self._active, max(0.0, due - time.monotonic())):
                    return True
            try:
                self._tick()
            except Exception as exc:  # noqa: BLE001 - the owner decides (on_error)
                if not self._on_error(exc):
                    return False
            ticks += 1
            due += self._period()
            now = time.monotonic()
            if due < now:                   # behind: the next tick at once, never a burst
                late, due = late + 1, now
            if now >= report_at:
                if late > LATE_FRACTION * ticks:
                    self._on_slow(ticks / (now - report_at + self._report_s), self._period())
                report_at, ticks, late = now + self._report_s, 0, 0
