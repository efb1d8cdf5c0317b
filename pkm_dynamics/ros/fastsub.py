"""A subscription served by its own thread instead of the executor (the stream's hot path).

The rclpy executors rebuild a wait set over every entity of every node for each message; on
the 2-core machines here that costs several hundred microseconds per message in Python. The
stream subscriptions of pkm_dynamics_node are instead created in a callback group the executor
never runs, and this thread waits on just them and takes their messages in order. Everything
else (services, parameters, diagnostics, regeneration) stays on the MultiThreadedExecutor.
Uses rclpy's WaitSet binding the same way the executor does.
"""
import atexit
import threading
import weakref

from rclpy.callback_groups import CallbackGroup
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.utilities import timeout_sec_to_nsec


class DetachedCallbackGroup(CallbackGroup):
    """A callback group whose entities the executor never waits on nor executes."""

    def can_execute(self, entity):
        return False

    def beginning_execution(self, entity):
        return False

    def ending_execution(self, entity):
        pass


_LIVE = weakref.WeakSet()


@atexit.register
def _stop_all():
    """A thread still inside rcl at interpreter exit aborts the process: stop them first."""
    for t in list(_LIVE):
        t.stop()


class SubscriptionThread:
    """Serve ``subscriptions`` (created with ``group``) one message at a time, in one thread."""

    def __init__(self, node, group, name='stream'):
        self._node = node
        self.group = group
        self._subs = []
        self._stop = threading.Event()
        self._gc = node.create_guard_condition(lambda: None, callback_group=group)
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def add(self, sub):
        self._subs.append(sub)

    def start(self):
        _LIVE.add(self)
        self._thread.start()

    def stop(self):
        _LIVE.discard(self)
        self._stop.set()
        try:
            self._gc.trigger()
        except Exception:  # noqa: BLE001 - already destroyed
            pass
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout=5)

    def _run(self):
        ctx = self._node.context
        subs = self._subs
        try:
            with ctx.handle:
                ws = _rclpy.WaitSet(len(subs), 1, 0, 0, 0, 0, ctx.handle)
        except Exception:  # noqa: BLE001 - context gone before start
            return
        timeout = timeout_sec_to_nsec(0.1)
        while not self._stop.is_set() and ctx.ok():
            try:
                ws.clear_entities()
                for s in subs:
                    with s.handle:
                        ws.add_subscription(s.handle)
                with self._gc.handle:
                    ws.add_guard_condition(self._gc.handle)
                ws.wait(timeout)
                ready = ws.get_ready_entities('subscription')
            except Exception:  # noqa: BLE001 - shutdown while waiting
                if self._stop.is_set() or not ctx.ok():
                    return
                raise
            for s in subs:
                if s.handle.pointer not in ready:
                    continue
                while not self._stop.is_set():
                    try:
                        with s.handle:
                            info = s.handle.take_message(s.msg_type, s.raw)
                    except Exception:  # noqa: BLE001 - destroyed
                        return
                    if info is None:
                        break
                    try:
                        s.callback(info[0])
                    except Exception as exc:  # noqa: BLE001 - the stream thread never dies
                        self._node.get_logger().error(f'{s.topic_name}: callback raised {exc!r}')
