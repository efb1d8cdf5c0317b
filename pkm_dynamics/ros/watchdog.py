"""The stream watchdog: a plain thread, not a timer (every wake-up of the main executor rebuilds
its wait set over about thirty entities in Python, holding the GIL the stream thread needs; at
20 Hz, README "Threads and performance"). While the node is active it reports at once when the
stream is not served: a lane's thread died, or a callback has not returned for ``limit`` s."""
import threading
import time


class StreamWatchdog:
    def __init__(self, name, runner, active, on_change, log_error, limit=0.1):
        """``runner()``: the StreamRunner or None; ``active()``: True while publishing;
        ``on_change(problem)``: called when the problem text changes ('' = ok again)."""
        self.problem = ''
        self._runner, self._active, self._on_change = runner, active, on_change
        self._log_error, self._limit = log_error, limit
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True, name=f'{name}_watchdog')
        self._thread.start()

    def _loop(self):
        while not self._stop.wait(self._limit / 2):
            try:
                self.check()
            except Exception as exc:  # noqa: BLE001 - the watchdog itself keeps running
                self._log_error(f'watchdog: {type(exc).__name__}: {exc}')

    def check(self):
        runner = self._runner()
        problem = ''
        if runner is not None and self._active():
            busy = runner.busy_since
            if not runner.alive:
                problem = runner.dead_reason or 'the stream executor is not running'
            elif busy is not None and time.monotonic() - busy > self._limit:
                problem = (f'a stream callback has not returned for '
                           f'{(time.monotonic() - busy) * 1e3:.0f} ms: samples are not served')
        if problem != self.problem:
            self.problem = problem
            self._on_change(problem)

    def stop(self):
        self._stop.set()
        if self._thread is not threading.current_thread():
            self._thread.join(timeout=2)
