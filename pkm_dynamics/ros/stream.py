"""The stream's hot path on public rclpy APIs only: plain nodes (``<name>_stream``, and one
``<name>_stream_<lane>`` per further lane; the main node's namespace and context) that hold just
the stream subscriptions, each served by its own SingleThreadedExecutor on its own thread.

Why separate nodes: an rclpy executor rebuilds its wait set over every entity of every node it
serves, twice per message (the executor's guard condition fires after each callback). The main
node has services, parameter services, timers and lifecycle services; serving the stream from
the same executor cost more per sample than the dynamics, and a plain relay served by the
MultiThreadedExecutor missed the latency targets by two orders of magnitude (README "Threads
and performance", bench/bench_node.py's "relay (executor)" row). Every idle subscription and
every QoS event handler on the stream node costs too, so a hot topic gets a lane of its own.

Names and remapping: a stream node ignores the process's global ROS arguments
(``use_global_arguments=False``): ``-r __node:=dyn1`` or a launch file's ``name=`` renames only the
main node, and the stream nodes take the unique names derived from it. Their topics are the
main node's resolved names (``Node.resolve_topic_name``), so every remap rule of the main node,
global or node-targeted (``-r pkm_dynamics:platform/state:=/robot1/state``), applies to every
input exactly as it would to a subscription of the main node itself.

Lost input is counted from the publication sequence numbers rclpy passes with each message
(the MessageInfo of a two-argument callback): a gap while the topic has exactly one publisher
(asked only when there is a gap) is reported to ``on_gap(topic, n)``. Fast DDS does not raise
the message-lost event when a KEEP_LAST queue overwrites a sample (measured), so the gaps are
what makes such losses visible. No event handlers unless asked for (not even rclpy's default
incompatible-QoS/type loggers): every event handler is one more waitable the executor polls in
Python for every message.

Every callback is wrapped: an exception is logged (throttled), counted in ``errors`` and kept as
``last_error``; it never ends the stream. If the executor loop itself dies, ``alive`` is False
and ``dead_reason`` says why. ``busy_since`` (monotonic s, or None) lets a watchdog see a
callback that does not return. ``priority`` > 0 runs the lane threads under SCHED_FIFO
(realtime.py); where that is refused, they run at normal priority and ``priority_refused`` says
why. ``stop`` makes the lane threads stop spinning and destroys the subscriptions; the stream
nodes, their executors and threads stay for the next ``subscribe``/``start`` until ``close``
(see StreamRunner).
"""
import gc
import signal
import sys
import threading
import time

import rclpy
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.task import Future

from pkm_dynamics.ros.convert import bounded
from pkm_dynamics.ros.process_memory import fix_mmap_threshold
from pkm_dynamics.ros.realtime import set_fifo_priority


RENEW_EVERY = 50     # messages a lane's wake future serves (what rclpy keeps on it is bounded by that)


def _complete(future):
    if future is not None and not future.done():
        future.set_result(None)


class _Sequence:
    """Publication sequence numbers of one topic; gaps count only with a single publisher."""

    __slots__ = ('last', 'subscription')

    def __init__(self):
        self.last, self.subscription = None, None

    def gap(self, seq):
        last, self.last = self.last, seq
        if seq is None or last is None or seq <= last + 1:
            return 0
        if self.subscription is None or self.subscription.get_publisher_count() != 1:
            return 0            # several publishers interleave their numbers: no verdict
        return seq - last - 1


class _Lane:
    """One stream node with its own SingleThreadedExecutor and thread, all three kept from the
    first subscription (node) or start (executor, thread) to ``close``. Between a start and a
    stop the thread spins the executor until ``stop`` (a Future) is done; between a stop and the
    next start it waits for ``go``. ``idle`` is set while it does not spin, ``serving`` while
    it spins."""

    __slots__ = ('node', 'executor', 'thread', 'busy_since', 'subscriptions', 'stop', 'wake',
                 'served', 'go', 'idle', 'serving', 'closing')

    def __init__(self, parent, name):
        self.node = rclpy.create_node(name, namespace=parent.get_namespace(),
                                      context=parent.context, start_parameter_services=False,
                                      use_global_arguments=False)
        # A new node's only waitables are the QoS event loggers of its /parameter_events
        # publisher; nothing changes this node's parameters (no parameter services), so the
        # publisher goes, and with it the two waitables the executor would poll per message.
        for pub in list(self.node.publishers):
            self.node.destroy_publisher(pub)
        self.executor = self.thread = self.busy_since = self.stop = self.wake = None
        self.served = 0
        self.subscriptions = []
        self.go, self.idle = threading.Event(), threading.Event()
        self.idle.set()
        self.serving = self.closing = False


class StreamRunner:
    """Subscriptions of ``parent``'s stream on dedicated nodes, executors and threads: the
    default lane ``<name>_stream`` and one more per other ``lane`` given to :meth:`subscribe`
    (``<name>_stream_<lane>``), so that a hot topic's executor waits on that topic alone.

    ``subscribe`` adds subscriptions, ``start`` serves them; ``stop`` makes the lane threads stop
    spinning and destroys the subscriptions, keeping the stream nodes, their executors and
    threads for the next ``subscribe``/``start`` (a lifecycle cleanup and configure); ``close``
    ends the threads and destroys the executors and nodes. Kept because each costs memory when
    made anew: creating and destroying an rclpy node leaks about 100 kB in rcl/rmw (measured), and
    a new thread per cycle made glibc hand the stream's allocations to another malloc arena each
    time, so that RSS grew by about 0.2 MB per cycle under 1 kHz traffic (flat with
    MALLOC_ARENA_MAX=2, or with threads kept; test/ros/lifecycle_cycles.py --hold 2)."""

    def __init__(self, parent, log_error=None, on_gap=None, priority=0):
        self._parent = parent
        self.priority = priority          # SCHED_FIFO priority of the lane threads (0 = normal)
        self.priority_refused = ''        # why set_fifo_priority failed, if it did
        self._lanes = {}
        self._log_error = log_error or (lambda text: parent.get_logger().error(text))
        self._on_gap = on_gap
        self._lock = threading.Lock()
        self.running = False
        self._reset_counts()

    def _reset_counts(self):
        self.errors = 0
        self.last_error = ''
        self.dead_reason = ''
        self.last_served = None
        self.gaps = 0

    @property
    def node(self):
        """The stream node of the default lane, ``<name>_stream``."""
        return self._lane('').node

    def _lane(self, lane):
        if lane not in self._lanes:
            name = f'{self._parent.get_name()}_stream' + (f'_{lane}' if lane else '')
            self._lanes[lane] = _Lane(self._parent, name)
        return self._lanes[lane]

    def subscribe(self, msg_type, topic, callback, qos, lane='', with_info=False, raw=False,
                  **events):
        """A subscription whose callback can never end the stream (see the module docstring) on
        the stream node of ``lane``. ``with_info``: call ``callback(msg, message_info)`` (rclpy's
        MessageInfo dict: timestamps, sequence numbers); ``raw``: the message as serialized
        bytes (rclpy's raw subscription). ``events``: SubscriptionEventCallbacks
        keywords (e.g. incompatible_qos=...), and only these: rclpy's default incompatible-QoS
        and incompatible-type loggers are off, since each handler is one more waitable the
        lane's executor polls for every message (input_qos.InputQosCheck checks the graph).
        ``topic`` is resolved by the main node: its remap rules apply (module docstring)."""
        where = self._lane(lane)
        topic = self._parent.resolve_topic_name(topic)
        seq = _Sequence()
        # a callback group of its own, not the lane node's default one: the node outlives this
        # subscription, and a dispatch that died between rclpy's beginning_execution and
        # ending_execution would leave a shared group busy, so that no later subscription of
        # the node would ever be served again
        seq.subscription = where.node.create_subscription(
            msg_type, topic, self._guarded(topic, callback, seq, where, with_info), qos,
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False, **events),
            raw=raw, callback_group=MutuallyExclusiveCallbackGroup())
        where.subscriptions.append(seq.subscription)
        return seq.subscription

    def _guarded(self, topic, callback, seq, lane, with_info):
        def run(msg, info):
            lane.busy_since = time.monotonic()
            try:
                lost = seq.gap(info.get('publication_sequence_number'))
                if lost:
                    with self._lock:
                        self.gaps += lost
                    if self._on_gap is not None:
                        self._on_gap(topic, lost)
                if with_info:
                    callback(msg, info)
                else:
                    callback(msg)
            except Exception as exc:  # noqa: BLE001 - counted, logged, shown in /diagnostics
                with self._lock:
                    self.errors += 1
                    self.last_error = f'{topic}: {type(exc).__name__}: {exc}'[:300]
                self._log_error(f'stream callback on {topic} raised {self.last_error}')
            finally:
                self.last_served = time.monotonic()
                lane.busy_since = None
                lane.served += 1
                if lane.served >= RENEW_EVERY:        # a new wake future (see _spin)
                    lane.served = 0
                    _complete(lane.wake)
        return run

    @property
    def busy_since(self):
        """Start (monotonic s) of the oldest stream callback still running, or None."""
        busy = [t for t in (lane.busy_since for lane in self._lanes.values()) if t is not None]
        return min(busy) if busy else None

    @property
    def alive(self):
        """True while every lane in use has its thread running (False before start and after
        one died)."""
        lanes = self._serving()
        return bool(lanes) and all(lane.serving and lane.thread.is_alive() for lane in lanes)

    def _serving(self):
        return [lane for lane in self._lanes.values() if lane.subscriptions]

    def start(self):
        self._reset_counts()
        for lane in self._serving():
            if lane.thread is None:
                lane.executor = SingleThreadedExecutor(context=self._parent.context)
                lane.executor.add_node(lane.node)
                lane.thread = threading.Thread(target=self._serve, args=(lane,), daemon=True,
                                               name=lane.node.get_name())
                lane.thread.start()
            lane.stop = Future()
            lane.idle.clear()
            lane.serving = True
            lane.go.set()
        self.running = True

    def _serve(self, lane):
        refused = set_fifo_priority(self.priority)
        if refused and not self.priority_refused:
            self.priority_refused = refused
            self._parent.get_logger().warning(refused)
        while True:
            lane.go.wait()
            lane.go.clear()
            if lane.closing:
                return
            try:
                self._spin(lane, lane.stop)
            finally:
                lane.serving = False
                lane.idle.set()

    def _spin(self, lane, stop):
        try:
            # until ``stop`` is done, never until executor.shutdown: rclpy 7.1.6's shutdown
            # destroys the executor's guard condition without waiting for the callback being
            # dispatched (its work-tracker wait is skipped), and that dispatch then triggers
            # the destroyed guard: InvalidHandle ended the lane's thread. It spins on a wake
            # future renewed every RENEW_EVERY messages: rclpy 7.1.6's spin_until_future_complete
            # adds a done callback to its future at every wait (spin_once_until_future_complete),
            # about 270 bytes per message kept as long as the future lives (one future per start:
            # 11 MB per minute at 1 kHz until the next lifecycle cleanup, bench/soak.py). No
            # timeout_sec: with one, a cleanup left the stream subscriptions in the graph
            # (test_node_graph.py, rclpy 7.1.6).
            while not stop.done() and self._parent.context.ok():
                lane.wake = Future()
                if stop.done():
                    break
                lane.executor.spin_until_future_complete(lane.wake)
        except ExternalShutdownException:
            pass
        except Exception as exc:  # noqa: BLE001 - reported by the watchdog as ERROR
            self.dead_reason = (f'stream executor {lane.node.get_name()} stopped: '
                                f'{type(exc).__name__}: {exc}')[:300]
            self._log_error(self.dead_reason)

    def stop(self):
        """Make the lane threads stop spinning (waiting for the callback under way), then
        destroy the subscriptions; nodes, executors and threads stay (idempotent)."""
        self.running = False
        lanes = list(self._lanes.values())
        for lane in lanes:
            if lane.stop is not None and not lane.stop.done():
                lane.stop.set_result(None)
                _complete(lane.wake)                 # its done callback wakes the executor
        for lane in lanes:
            if lane.thread is not threading.current_thread() and not lane.idle.wait(5):
                self._log_error(f'stream executor {lane.node.get_name()}: a callback has not '
                                'returned for 5 s; its subscriptions are destroyed')
            lane.busy_since = lane.stop = None
            for sub in lane.subscriptions:
                lane.node.destroy_subscription(sub)
            lane.subscriptions.clear()

    def close(self):
        """stop, then end the lane threads and destroy the executors and stream nodes
        (idempotent)."""
        self.stop()
        lanes, self._lanes = list(self._lanes.values()), {}
        for lane in lanes:
            if lane.thread is not None:
                lane.closing = True
                lane.go.set()
                if lane.thread is not threading.current_thread():
                    lane.thread.join(timeout=5)
                lane.executor.remove_node(lane.node)
                lane.executor.shutdown(timeout_sec=5)
            lane.node.destroy_node()


WORKERS_START_TIMEOUT_S = 10.0


class _WorkerStart:
    """Makes a MultiThreadedExecutor start all its worker threads at once. Its pool starts a
    worker only when a callback comes while every worker is busy, so a node would gain workers
    whenever service calls first overlap, minutes into a run (a thread count that grows, as a
    leak would), and each new thread is also a new glibc malloc arena: a step in RSS. Here ``n``
    guard conditions in a reentrant group are triggered together and their callbacks wait for
    each other (a barrier), so the pool's n workers all start before the node serves anything;
    then the guard conditions go."""

    def __init__(self, node, n):
        self._node, self._barrier = node, threading.Barrier(n + 1)
        group = ReentrantCallbackGroup()
        self._conditions = [node.create_guard_condition(self._hold, callback_group=group)
                            for _ in range(n)]
        for condition in self._conditions:
            condition.trigger()

    def _hold(self):
        try:
            self._barrier.wait(WORKERS_START_TIMEOUT_S)
        except threading.BrokenBarrierError:
            pass                # one worker did not start in time: it starts when needed

    def wait(self):
        """Once the workers run (or the timeout passed), remove the guard conditions."""
        try:
            self._barrier.wait(WORKERS_START_TIMEOUT_S)
        except threading.BrokenBarrierError:
            pass
        for condition in self._conditions:
            self._node.destroy_guard_condition(condition)


def spin_until_stopped(node, stop, close, num_threads=4, on_stop=None):
    """Process main loop shared by the node and the bench relay: freeze start-up objects out of
    the cyclic GC (a full collection stalled the stream for tens of ms), spin a stock
    MultiThreadedExecutor in a thread (all its workers started first, _WorkerStart) until
    ``stop`` (an Event set by SIGINT/SIGTERM), then call
    ``on_stop`` (cancels a running regeneration, so shutdown never waits for it), shut down.

    Returns the process's exit status: 0 for a requested stop (``stop`` set, KeyboardInterrupt,
    or rclpy shut down: the context is no longer ok), 1 if the executor stopped by itself (a
    callback raised into it), so that a launch file's respawn policy sees the failure."""
    from rclpy.executors import MultiThreadedExecutor   # rclpy: the ROS process setup, not needed to import the module

    gc.collect()
    gc.freeze()
    name = node.get_name()
    executor = MultiThreadedExecutor(num_threads=num_threads, context=node.context)
    workers = _WorkerStart(node, num_threads)
    executor.add_node(node)
    failure = []

    def spin():
        try:
            executor.spin()
        except ExternalShutdownException:
            pass
        except BaseException as exc:  # noqa: BLE001 - reported below, and in the exit status
            failure.append(f'{type(exc).__name__}: {exc}')

    thread = threading.Thread(target=spin, daemon=True, name=f'{name}_executor')
    thread.start()
    workers.wait()
    requested = True
    try:
        while not stop.wait(0.2):
            if not thread.is_alive():
                requested = not node.context.ok() and not failure
                break
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if on_stop is not None:
            on_stop()
        executor.shutdown(timeout_sec=10)
        thread.join(timeout=10)
        close()
        rclpy.try_shutdown(context=node.context)
    if not requested:
        print(f'{name}: the executor stopped unrequested: '
              f'{bounded(failure[0] if failure else "no reason given", 300)}',
              file=sys.stderr, flush=True)
    return 0 if requested else 1


def run_node_process(label, make_node, args=None, num_threads=4):
    """``main()`` of a node executable: rclpy without its own signal handlers (SIGINT/SIGTERM set
    an Event, so that spin_until_stopped can cancel a running regeneration first), the node from
    ``make_node()`` — refused with one bounded line on stderr and exit 2 if it cannot start (a bad
    parameter, a missing model) — then spin_until_stopped with the node's ``close`` and, if it
    has one, ``request_stop``; its exit status (0 only for a requested stop) is returned."""
    from rclpy.signals import SignalHandlerOptions   # rclpy: the ROS process setup, not needed to import the module

    fix_mmap_threshold()       # large buffers never fragment a thread's arena (process_memory)
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        node = make_node()
    except Exception as exc:  # noqa: BLE001 - refuse with the reason, never a traceback
        print(f'{label}: {bounded(exc)}', file=sys.stderr, flush=True)
        rclpy.try_shutdown()
        return 2
    return spin_until_stopped(node, stop, node.close, num_threads,
                              getattr(node, 'request_stop', None))
