"""A MultiThreadedExecutor that does not starve its own worker threads and keeps each
subscription's messages in order.

Measured here (rclpy 7.1 from the wheels, 2 cores): with the stock MultiThreadedExecutor the
dispatch loop re-builds wait sets and re-yields the same ready subscription several times per
message while the worker that should take it waits for the GIL (default switch interval 5 ms);
at 200 Hz whole seconds of input were lost. Fix 1: after submitting a handler, the dispatch
loop sleeps until the worker has taken the entity (or a short timeout), so it does not spin
against the worker. Measured then: one dispatch per message, CPU as with the
SingleThreadedExecutor, nothing lost.

Fix 2: in a ReentrantCallbackGroup the stock executor runs two messages of one subscription in
parallel, so a subscriber (e.g. a recorder) sees them out of order. Here the take and the
callback of one subscription run under a per-subscription lock: messages are taken and handled
in arrival order; different subscriptions and all other entities stay concurrent.
"""
import threading
import time

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.executors import (ConditionReachedException, ExternalShutdownException,
                             MultiThreadedExecutor, ShutdownException, TimeoutException)
from rclpy.subscription import Subscription


class StreamingExecutor(MultiThreadedExecutor):
    handoff_timeout = 0.002
    ordered_subscriptions = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._sub_locks = {}

    @staticmethod
    def _run_locked(lock, handler):
        with lock:
            handler()

    def _wait_taken(self, handler, entity):
        """Sleep (really, so the worker gets the GIL) until the worker has taken ``entity``."""
        end = time.monotonic() + self.handoff_timeout
        while (getattr(entity, '_executor_event', False) and not handler.done()
               and time.monotonic() < end):
            time.sleep(0.00005)

    def _spin_once_impl(self, timeout_sec=None, wait_condition=lambda: False):
        try:
            handler, entity, node = self.wait_for_ready_callbacks(timeout_sec, None, wait_condition)
        except (ExternalShutdownException, ShutdownException, TimeoutException,
                ConditionReachedException):
            return
        if handler in self._futures:
            # rclpy re-yields a submitted task that has not started yet: never submit it twice
            self._wait_taken(handler, entity)
            return
        ordered = (self.ordered_subscriptions and isinstance(entity, Subscription) and
                   not isinstance(entity.callback_group, MutuallyExclusiveCallbackGroup))
        if ordered:
            lock = self._sub_locks.get(entity)
            if lock is None:
                lock = self._sub_locks[entity] = threading.Lock()
            self._executor.submit(self._run_locked, lock, handler)
        else:
            self._executor.submit(handler)
        self._futures.append(handler)
        if not ordered or not self._sub_locks[entity].locked():
            self._wait_taken(handler, entity)
        for future in self._futures[:]:
            if future.done():
                self._futures.remove(future)
                future.result()


def spin_until_stopped(node, stop, close, num_threads=4):
    """Process main loop shared by the node and the bench relay: freeze start-up objects out of
    the cyclic GC (a full collection stalled the stream for tens of ms), spin a StreamingExecutor
    in a thread until ``stop`` (an Event set by SIGINT/SIGTERM), then shut down in order."""
    import gc

    import rclpy

    gc.collect()
    gc.freeze()
    executor = StreamingExecutor(num_threads=num_threads)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        stop.wait()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        thread.join(timeout=10)
        close()
        rclpy.try_shutdown()
