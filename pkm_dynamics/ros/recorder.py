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

Thread safety: every method takes one lock, so callbacks of a MultiThreadedExecutor may write at the
same time; messages on one topic keep their call order. ``write`` after ``close`` is ignored
(returns False): a callback that races the shutdown does not raise.

Crash safety: messages are collected in chunks of ``chunk_size`` bytes (compressed with zstd, else
lz4, else none) and every completed chunk goes straight to the OS (no user-space buffering), and
``flush()`` / ``flush_interval`` (s, checked on each write) close the chunk being built early. A
kill -9 therefore loses at most the chunk being built (≤ ``chunk_size`` bytes or ``flush_interval``
s of messages); the rest is read back with ``pkm_dynamics.bags.reader.read_bag(path,
allow_truncated=True)`` (the summary is missing, the data section is intact).
``close()`` writes the rosbag2 metadata record, the summary (Statistics, indexes) and the footer.

Errors: a file that cannot be created raises ``pkm_dynamics.bags.BagError`` (a PkmDynamicsError,
reason 'bag') from the constructor, so the node can refuse the parameter with that message.
"""
import os
import threading
import time

from pkm_dynamics.bags import BagError, schemas
from pkm_dynamics.bags.writer import BagWriter

DEFAULT_CHUNK_SIZE = 64 * 1024
DEFAULT_FLUSH_INTERVAL = 1.0


def _type_name(msg):
    """'geometry_msgs/msg/PoseStamped' of an rclpy message instance."""
    cls = type(msg)
    pkg = cls.__module__.split('.')[0]
    return f'{pkg}/msg/{cls.__name__}'


class Recorder:
    """Record ROS messages into ``path`` (see the module docstring for how the node calls it)."""

    def __init__(self, path, robot_info=None, chunk_size=DEFAULT_CHUNK_SIZE, compression='zstd',
                 flush_interval=DEFAULT_FLUSH_INTERVAL, qos=None, clock=time.time_ns, overwrite=True):
        folder = os.path.dirname(os.path.abspath(os.fspath(path)))
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError as exc:
            raise BagError(f'record_path {path}: cannot create folder {folder} ({exc.strerror})') from None
        if not overwrite:        # the node never truncates an earlier recording (issue 8 item 11)
            try:
                os.close(os.open(os.fspath(path), os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644))
            except FileExistsError:
                raise BagError(f'record_path {path}: the file exists; refusing to overwrite it '
                               '(choose a new name)') from None
            except OSError as exc:
                raise BagError(f'record_path {path}: cannot create the file ({exc.strerror})') from None
        self.path = os.fspath(path)
        self._writer = BagWriter(self.path, chunk_size=chunk_size, compression=compression)
        self._lock = threading.Lock()
        self._qos = dict(qos or {})
        self._clock = clock
        self.flush_interval = flush_interval
        self._last_flush = time.monotonic()
        self.info = {str(k): str(v) for k, v in (robot_info or {}).items()}
        self.info.setdefault('kind', 'recorded')
        self.info.setdefault('generator', 'pkm_dynamics node recorder')
        self.info.setdefault('started_ns', str(clock()))
        self._writer.add_metadata('pkm_dynamics', self.info)
        self.counts = {}
        self.closed = False

    @staticmethod
    def robot_info(model, node_name='pkm_dynamics', base_frame='base', **extra):
        """The ``pkm_dynamics`` metadata of a recording made with ``model`` (a runtime Model)."""
        from pkm_dynamics import __version__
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
        """Record one message; returns False if the recorder is closed."""
        if self.closed:
            return False
        if isinstance(msg, (bytes, bytearray, memoryview)):
            if type_name is None:
                raise ValueError('type_name is needed for a serialized message')
            data = bytes(msg)
        else:
            from rclpy.serialization import serialize_message
            type_name = type_name or _type_name(msg)
            data = serialize_message(msg)
        t = self._clock() if stamp_ns is None else int(stamp_ns)
        with self._lock:
            if self.closed:
                return False
            if not self._writer.has_topic(topic):
                self._writer.add_topic(topic, type_name, self._qos.get(topic) or [schemas.qos_profile()])
            self._writer.write(topic, data, t)
            self.counts[topic] = self.counts.get(topic, 0) + 1
            if self.flush_interval is not None and time.monotonic() - self._last_flush > self.flush_interval:
                self._flush_locked()
        return True

    def _flush_locked(self):
        self._writer.flush()
        self._last_flush = time.monotonic()

    def flush(self):
        """Close the current chunk: everything written so far survives a crash."""
        with self._lock:
            if not self.closed:
                self._flush_locked()

    def close(self):
        """Finish the file (rosbag2 metadata, summary, footer). Safe to call twice."""
        with self._lock:
            if self.closed:
                return
            self.closed = True
            self._writer.close(custom_data={k: self.info[k] for k in
                                            ('robot', 'definition_sha256', 'values_sha256') if k in self.info})

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
