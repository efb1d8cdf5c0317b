"""A MultiThreadedExecutor that does not starve its own worker threads.

Measured here (rclpy 7.1 from the wheels, 2 cores): with the stock MultiThreadedExecutor the
dispatch loop re-builds wait sets and re-yields the same ready subscription several times per
message while the worker that should take it waits for the GIL (default switch interval 5 ms);
at 200 Hz whole seconds of input were lost. The fix: after submitting a handler, the dispatch
loop yields the GIL until the worker has taken the entity (or a short timeout), so it does not
spin against the worker. Measured then: one dispatch per message, CPU as with the
SingleThreadedExecutor, nothing lost. Callback groups keep their meaning: a regeneration in its
own group never blocks the stream.
"""
import time

from rclpy.executors import (ConditionReachedException, ExternalShutdownException,
                             MultiThreadedExecutor, ShutdownException, TimeoutException)

class StreamingExecutor(MultiThreadedExecutor):
    handoff_timeout = 0.002

    def _spin_once_impl(self, timeout_sec=None, wait_condition=lambda: False):
        try:
            handler, entity, node = self.wait_for_ready_callbacks(timeout_sec, None, wait_condition)
        except (ExternalShutdownException, ShutdownException, TimeoutException,
                ConditionReachedException):
            return
        self._executor.submit(handler)
        self._futures.append(handler)
        end = time.monotonic() + self.handoff_timeout
        while getattr(entity, '_executor_event', False) and not handler.done():
            if time.monotonic() > end:
                break
            time.sleep(0)           # release the GIL so the worker can take the entity
        for future in self._futures[:]:
            if future.done():
                self._futures.remove(future)
                future.result()
