"""MCAP recorder for the node parameter ``record_path``: the node's inputs and outputs, as they
happen, in a rosbag2-compatible MCAP file (same layout as ``pkm-dynamics make-bag``, so
``pkm-dynamics replay/plot`` and ``ros2 bag play`` read it).

How the node uses it (``record_path`` non-empty)::

    from .recorder import Recorder
    # __init__, after the model is loaded:
    self._recorder = Recorder(p['record_path'], Recorder.robot_info(base, node_name=self.get_name(),
                                                                    base_frame=p['base_frame']))
    # in every input callback (first thing, before any check, so rejected samples are logged too):
    self._recorder.write('/platform/state', msg)                 # topic: the resolved name
    # after publishing the efforts:
    self._recorder.write(self.pub_efforts.topic_name, js)
    # from the 1 Hz diagnostics timer (bounds what a crash can lose to ~1 s of data):
    self._recorder.flush()
    # in close() (shutdown), after the last publish:
    self._recorder.close()

``write(topic, msg, stamp_ns=None)``: ``msg`` is an rclpy message (serialized with
``rclpy.serialization``) or already CDR-serialized ``bytes`` (then pass ``type_name``). The log
time is ``stamp_ns`` if given, else the wall clock now (rosbag2's receive time); pass
``node.get_clock().now().nanoseconds`` for sim time. The first message on a topic registers it
(schema from the .msg texts, QoS ``qos`` or reliable/volatile/keep-last 10).

Threads: ``write`` only serializes the message (in the caller's thread, so a message object the
caller reuses afterwards is recorded as it was) and appends it to a bounded queue (a deque: no
lock, no thread wake-up per message); a writer thread (``<file>-writer``), awake every
``WRITER_PERIOD`` s, does the MCAP encoding, compression and file writes. The stream thread that
calls ``write`` at 1 kHz therefore never waits for a chunk to be compressed or for the disk
(measured: with the writes in the stream thread, ``bench/soak.py`` lost 0.33 % of the samples
while recording and stalled up to 1 s). Every method is safe from any thread; messages keep their
call order (one queue). ``write`` after ``close`` is ignored (returns False): a callback that
races the shutdown does not raise. When the queue is full (``max_pending`` messages or
``max_pending_bytes`` serialized bytes: the disk, or the writer thread's share of the CPU, cannot
keep up) the message is not recorded, ``dropped`` counts it and ``write`` returns False; the
caller counts it (the node: ``record_errors``). That is the only drop policy, and it is on the
recording's side: the stream itself is never held up by the recording. ``status()`` gives the
counts (the node's /diagnostics shows them). A failed file write is kept and raised as a
``BagError`` by every later ``write``/``flush``.

Crash safety: messages are collected in chunks of at most ``chunk_size`` bytes and every completed
chunk goes straight to the OS (no user-space buffering). ``flush()`` returns once everything
written before it is on its way to the OS (it waits for the writer thread), and the writer thread
closes the chunk being built every ``flush_interval`` s even when no message comes. A kill -9
therefore loses at most the messages of the last ``flush_interval`` s (plus at most ``chunk_size``
bytes); the rest is read back with ``pkm_dynamics.bags.reader.read_bag(path, allow_truncated=True)``
(the summary is missing, the data section is intact). ``close()`` drains the queue and writes the
rosbag2 metadata record, the summary (Statistics, indexes) and the footer.

Memory: the queue holds at most ``max_pending_bytes`` (8 MiB by default) of serialized messages,
whatever the load; the MCAP writer keeps one chunk index per chunk written until ``close()``, for
the file's summary: about 710 bytes with three topics (Python objects, measured with tracemalloc;
test/ros/test_recorder.py), nothing per message. That is the only thing a recording
accumulates, so the number of chunks bounds it: the default ``chunk_size`` (4 MiB) is more than a
``flush_interval`` of the node's stream (1 kHz of 6UPS samples and efforts: about 0.6 MB/s), so
chunks close once per flush_interval and the index grows by about 2.6 MB per recorded hour (64 KiB
chunks closed ten times a second: about 26 MB per hour). The chunks are compressed with lz4
(``compression``; none if lz4 is missing): lz4 releases the GIL while it compresses a chunk, zstd
holds it for about 1 ms per MB, which would stall the stream thread once a second.

Errors: a file that cannot be created raises ``pkm_dynamics.bags.BagError`` (a PkmDynamicsError,
reason 'bag') from the constructor, so the node can refuse the parameter with that message.
"""
import collections
import os
import threading
import time

from pkm_dynamics.bags import BagError, schemas
from pkm_dynamics.bags.writer import BagWriter
from pkm_dynamics.core.version import __version__

DEFAULT_CHUNK_SIZE = 4 * 1024 * 1024   # bytes: chunks close on the flush interval (see Memory)
DEFAULT_FLUSH_INTERVAL = 1.0
DEFAULT_MAX_PENDING = 16384     # messages (at 1 kHz and ~3 messages per sample: ~5 s of disk stall)
DEFAULT_MAX_PENDING_BYTES = 8 * 1024 * 1024   # serialized bytes queued (the memory a stall may take)
_FLUSH, _CLOSE = object(), object()
WRITER_PERIOD = 0.02    # s: the writer thread wakes this often (not once per message)
# s: the writer gives up the GIL after this much work. CPython hands the GIL to a waiting thread
# only after its 5 ms switch interval; a batch of writes must not delay a 1 kHz sample that long.
GIL_SLICE = 0.0003


def _type_name(msg):
    """'geometry_msgs/msg/PoseStamped' of an rclpy message instance."""
    cls = type(msg)
    pkg = cls.__module__.split('.')[0]
    return f'{pkg}/msg/{cls.__name__}'


class Recorder:
    """Record ROS messages into ``path`` (see the module docstring for how the node calls it)."""

    def __init__(self, path, robot_info=None, chunk_size=DEFAULT_CHUNK_SIZE, compression='lz4',
                 flush_interval=DEFAULT_FLUSH_INTERVAL, qos=None, clock=time.time_ns, overwrite=True,
                 max_pending=DEFAULT_MAX_PENDING, max_pending_bytes=DEFAULT_MAX_PENDING_BYTES):
        folder = os.path.dirname(os.path.abspath(os.fspath(path)))
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError as exc:
            raise BagError(f'record_path {path}: cannot create folder {folder} ({exc.strerror})') from None
        if not overwrite:        # the node never truncates an earlier recording
            try:
                os.close(os.open(os.fspath(path), os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644))
            except FileExistsError:
                raise BagError(f'record_path {path}: the file exists; refusing to overwrite it '
                               '(choose a new name)') from None
            except OSError as exc:
                raise BagError(f'record_path {path}: cannot create the file ({exc.strerror})') from None
        self.path = os.fspath(path)
        self._writer = BagWriter(self.path, chunk_size=chunk_size, compression=compression)
        self._lock = threading.Lock()       # closed flag, counts, failure
        self._qos = dict(qos or {})
        self._clock = clock
        self.flush_interval = flush_interval
        self.info = {str(k): str(v) for k, v in (robot_info or {}).items()}
        self.info.setdefault('kind', 'recorded')
        self.info.setdefault('generator', 'pkm_dynamics node recorder')
        self.info.setdefault('started_ns', str(clock()))
        self._writer.add_metadata('pkm_dynamics', self.info)
        self.counts = {}
        self.dropped = 0
        self.closed = False
        self._failure = None
        self._pending = collections.deque()     # append/popleft are atomic: no lock, no wake-up
        self._max_pending = max_pending
        self._max_pending_bytes = max_pending_bytes
        self._pending_bytes = 0                  # serialized bytes not yet written (under _lock)
        self.written = 0                         # messages handed to the MCAP writer
        self._wake = threading.Event()           # flush/close requests: do not wait for the period
        self._thread = threading.Thread(target=self._drain, daemon=True,
                                        name=f'{os.path.basename(self.path)[:40]}-writer')
        self._thread.start()

    @staticmethod
    def robot_info(model, node_name='pkm_dynamics', base_frame='base', **extra):
        """The ``pkm_dynamics`` metadata of a recording made with ``model`` (a runtime Model)."""
        info = {
            'robot': model.name,
            'definition_sha256': model.structure_sha256,
            'values_sha256': model.values_sha256,
            'definition_file': os.path.basename(str(model.definition.source)),
            'generator_version': __version__,
            'platform_dof': ','.join(model.platform_dof),
            'actuator_names': ','.join(model.actuator_names),
            'node_name': node_name.strip('/'),
            'base_frame': base_frame,
            'command': 'pkm_dynamics node, parameter record_path',
        }
        info.update({k: str(v) for k, v in extra.items()})
        return info

    def write(self, topic, msg, stamp_ns=None, type_name=None):
        """Record one message (see the module docstring); False if closed or the queue is full."""
        if self.closed:
            return False
        if isinstance(msg, (bytes, bytearray, memoryview)):
            if type_name is None:
                raise ValueError('type_name is needed for a serialized message')
            data = bytes(msg)
        else:
            from rclpy.serialization import serialize_message   # rclpy: the ROS process setup, not needed to import
            type_name = type_name or _type_name(msg)
            data = serialize_message(msg)
        t = self._clock() if stamp_ns is None else int(stamp_ns)
        with self._lock:
            self._raise_failure()
            if self.closed:
                return False
            if (len(self._pending) >= self._max_pending
                    or self._pending_bytes + len(data) > self._max_pending_bytes):
                self.dropped += 1
                return False
            self._pending_bytes += len(data)
            self._pending.append((topic, type_name, data, t))
        return True

    def status(self):
        """{'record_written', 'record_pending', 'record_pending_bytes', 'record_dropped'}: the
        messages the writer thread has written, the messages queued for it, the bytes not yet
        written (the message being written included), and the messages a full queue refused."""
        with self._lock:
            return {'record_written': self.written, 'record_pending': len(self._pending),
                    'record_pending_bytes': self._pending_bytes, 'record_dropped': self.dropped}

    def _raise_failure(self):
        if self._failure is not None:
            raise BagError(f'record_path {self.path}: writing failed ({self._failure})')

    def _drain(self):
        """The writer thread: every WRITER_PERIOD (or at once on a flush/close request) write what
        is queued, in order; close the chunk every flush_interval."""
        last_flush = time.monotonic()
        while True:
            self._wake.wait(WRITER_PERIOD)
            self._wake.clear()
            last_yield = time.perf_counter()
            while self._pending:
                item = self._pending.popleft()
                if item[0] is not _FLUSH and item[0] is not _CLOSE:
                    self._guarded(self._write_one, *item)
                    with self._lock:
                        self._pending_bytes -= len(item[2])
                        self.written += 1
                else:
                    self._guarded(self._writer.close if item[0] is _CLOSE else self._writer.flush, *item[2:])
                    last_flush = time.monotonic()
                    item[1].set()
                    if item[0] is _CLOSE:
                        return
                if time.perf_counter() - last_yield > GIL_SLICE:
                    time.sleep(0)      # a waiting stream thread gets the GIL now (see GIL_SLICE)
                    last_yield = time.perf_counter()
            if self.flush_interval is not None and time.monotonic() - last_flush > self.flush_interval:
                self._guarded(self._writer.flush)
                last_flush = time.monotonic()

    def _write_one(self, topic, type_name, data, t):
        if not self._writer.has_topic(topic):
            self._writer.add_topic(topic, type_name, self._qos.get(topic) or [schemas.qos_profile()])
        self._writer.write(topic, data, t)
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def _guarded(self, action, *args):
        """Run one write/flush/close in the writer thread; the first failure is kept (and raised by
        the next write/flush), later messages are discarded: the file is not to be trusted."""
        if self._failure is not None and action is not self._writer.close:
            return
        try:
            action(*args)
        except Exception as exc:  # noqa: BLE001 - reported through write()/flush()
            with self._lock:
                if self._failure is None:
                    self._failure = f'{type(exc).__name__}: {str(exc)[:200]}'

    def _request(self, marker, *args):
        """Queue a flush/close for the writer thread and wait until it is done."""
        done = threading.Event()
        self._pending.append((marker, done) + args)   # never refused: a request is not a message
        self._wake.set()
        while not done.wait(0.1):
            if not self._thread.is_alive():           # a flush that raced close(): nothing to wait for
                return

    def flush(self):
        """Close the current chunk: everything written so far survives a crash."""
        if self.closed:
            return
        self._request(_FLUSH)
        with self._lock:
            self._raise_failure()

    def close(self):
        """Finish the file (rosbag2 metadata, summary, footer). Safe to call twice."""
        with self._lock:
            if self.closed:
                return
            self.closed = True
        custom = {k: self.info[k] for k in ('robot', 'definition_sha256', 'values_sha256') if k in self.info}
        self._request(_CLOSE, custom)
        self._thread.join()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
