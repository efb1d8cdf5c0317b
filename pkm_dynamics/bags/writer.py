"""rosbag2-compatible MCAP writer (``mcap.writer.Writer`` with the rosbag2 layout).

What makes the file a rosbag2 MCAP (``ros2 bag play FILE.mcap`` reads it without a metadata.yaml):
- header profile ``ros2``;
- one schema per message type, named ``pkg/msg/Type``, encoding ``ros2msg``, with the full
  dependency text (:mod:`.schemas`);
- channels with message encoding ``cdr`` and the channel metadata ``offered_qos_profiles`` (the
  YAML text rosbag2 writes) and ``topic_type_hash`` (RIHS01, as Jazzy's rosbag2 writes it);
- the summary with a Statistics record, chunk and message indexes (the Python writer does this);
- a metadata record ``rosbag2`` with ``serialized_metadata``: the rosbag2 (version 9) bag
  information as YAML, written on :meth:`BagWriter.close`.

Chunks go straight to the file descriptor (no user-space buffer), so a process that is killed
loses at most the chunk being built; :meth:`BagWriter.flush` closes that chunk early.
"""

import os
import threading

import yaml

from pkm_dynamics.bags import schemas
from pkm_dynamics.bags.errors import BagError
from pkm_dynamics.core.optional import require
from pkm_dynamics.core.version import __version__

DEFAULT_CHUNK_SIZE = 256 * 1024


class _DirectFile:
    """A write-only file without user-space buffering (every write reaches the OS at once)."""

    def __init__(self, path):
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._pos = 0

    def write(self, data):
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
            self._pos += n
        return len(data)

    def tell(self):
        return self._pos

    def flush(self):
        pass

    def fsync(self):
        os.fsync(self._fd)

    def close(self):
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def _compression(name):
    from mcap.writer import CompressionType   # mcap: optional (MCAP logs)

    name = (name or "none").lower()
    kinds = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
    if name not in kinds:
        raise BagError(f"unknown chunk compression {name!r} (zstd, lz4 or none)")
    if name == "zstd":
        try:
            import zstandard  # noqa: F401
        except ImportError:
            name = "lz4"
    if name == "lz4":
        try:
            import lz4.frame  # noqa: F401
        except ImportError:
            name = "none"
    return name, kinds[name]


class BagWriter:
    """Write ROS 2 messages (CDR bytes) into a rosbag2-compatible MCAP file.

    ``add_topic(topic, type_name, qos)`` registers a channel (the schema once per type);
    ``write(topic, cdr_bytes, log_time_ns)`` adds a message; ``add_metadata(name, dict)`` a
    metadata record; ``close(custom_data)`` writes the ``rosbag2`` record and the summary.
    Thread-safe (one lock around the MCAP writer).
    """

    def __init__(self, path, chunk_size=DEFAULT_CHUNK_SIZE, compression="zstd", library=None, name=None):
        """``name``: the file name recorded in the rosbag2 metadata (default: that of ``path``;
        give the final name when writing to a temporary file that is renamed afterwards)."""
        require("mcap_ros2")
        from mcap.writer import LIBRARY_IDENTIFIER, Writer   # mcap: optional (MCAP logs)

        self.path = os.fspath(path)
        self.name = name or os.path.basename(self.path)
        self.compression, kind = _compression(compression)
        try:
            self._file = _DirectFile(self.path)
        except OSError as exc:
            raise BagError(f"cannot write {self.path}: {exc.strerror}") from None
        self._writer = Writer(self._file, chunk_size=int(chunk_size), compression=kind)
        self._writer.start(profile="ros2", library=library or f"pkm_dynamics-{__version__} ({LIBRARY_IDENTIFIER})")
        self._lock = threading.RLock()
        self._schemas = {}        # type name -> schema id
        self._topics = {}         # topic -> dict(channel, type, qos, count, seq)
        self._start = None
        self._end = None
        self.closed = False

    # ---- registration ----------------------------------------------------------------------
    def add_topic(self, topic, type_name, qos=None):
        """Register ``topic`` with ``type_name`` (pkg/msg/Type); ``qos``: list of profile dicts."""
        type_name = schemas.full_name(type_name)
        with self._lock:
            if topic in self._topics:
                known = self._topics[topic]["type"]
                if known != type_name:
                    raise BagError(f"topic {topic} is already recorded with type {known}, not {type_name}")
                return self._topics[topic]["channel"]
            if type_name not in self._schemas:
                self._schemas[type_name] = self._writer.register_schema(
                    type_name, "ros2msg", schemas.message_definition(type_name).encode())
            profiles = list(qos) if qos else [schemas.qos_profile()]
            meta = {"offered_qos_profiles": schemas.qos_yaml(profiles)}
            digest = schemas.type_hash(type_name)
            if digest:
                meta["topic_type_hash"] = digest
            channel = self._writer.register_channel(topic, "cdr", self._schemas[type_name], meta)
            self._topics[topic] = {"channel": channel, "type": type_name, "qos": profiles, "count": 0,
                                   "hash": digest}
            return channel

    def has_topic(self, topic):
        return topic in self._topics

    # ---- data ------------------------------------------------------------------------------
    def write(self, topic, data, log_time, publish_time=None):
        """Add one CDR-serialized message on a registered topic (times in ns)."""
        with self._lock:
            if self.closed:
                raise BagError(f"{self.path}: the bag is closed")
            t = self._topics.get(topic)
            if t is None:
                raise BagError(f"topic {topic} is not registered (add_topic first)")
            log_time = int(log_time)
            self._writer.add_message(t["channel"], log_time=log_time, data=bytes(data),
                                     publish_time=int(log_time if publish_time is None else publish_time),
                                     sequence=t["count"])
            t["count"] += 1
            self._start = log_time if self._start is None else min(self._start, log_time)
            self._end = log_time if self._end is None else max(self._end, log_time)

    def add_metadata(self, name, data):
        """A metadata record (string keys and values)."""
        with self._lock:
            self._writer.add_metadata(name, {str(k): str(v) for k, v in data.items()})

    def flush(self):
        """Close the chunk being built and hand everything to the OS (survives a kill -9)."""
        with self._lock:
            if not self.closed:
                self._writer.flush()

    # ---- end -------------------------------------------------------------------------------
    def rosbag2_metadata(self, custom_data=None):
        """The rosbag2 bag information (metadata version 9) of what was written so far."""
        start = self._start or 0
        duration = (self._end - self._start) if self._start is not None else 0
        count = sum(t["count"] for t in self._topics.values())
        name = self.name
        return {
            "version": 9,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": count,
            "topics_with_message_count": [
                {"topic_metadata": {"name": topic, "type": t["type"], "serialization_format": "cdr",
                                    "offered_qos_profiles": t["qos"], "type_description_hash": t["hash"]},
                 "message_count": t["count"]}
                for topic, t in self._topics.items()],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [name],
            "files": [{"path": name, "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration}, "message_count": count}],
            "custom_data": {str(k): str(v) for k, v in (custom_data or {}).items()},
            "ros_distro": "jazzy",
        }

    def close(self, custom_data=None):
        """Write the ``rosbag2`` metadata record and the summary, then close the file."""
        with self._lock:
            if self.closed:
                return
            try:
                text = yaml.safe_dump(self.rosbag2_metadata(custom_data), default_flow_style=False,
                                      sort_keys=False)
                self._writer.add_metadata("rosbag2", {"serialized_metadata": text, "ROS_DISTRO": "jazzy"})
                self._writer.finish()
            finally:
                self.closed = True
                self._file.close()

    @property
    def topics(self):
        return {k: (v["type"], v["count"]) for k, v in self._topics.items()}

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


_ENCODERS = {}


def encode(type_name, message):
    """CDR bytes of ``message`` (nested dicts/objects with the fields of ``type_name``), using
    mcap_ros2's serializer on the schema text (no ROS installation needed)."""
    require("mcap_ros2")
    from mcap_ros2._dynamic import serialize_dynamic   # mcap-ros2-support: optional (MCAP logs)

    type_name = schemas.full_name(type_name)
    enc = _ENCODERS.get(type_name)
    if enc is None:
        enc = _ENCODERS[type_name] = serialize_dynamic(type_name, schemas.message_definition(type_name))[type_name]
    return enc(message)
