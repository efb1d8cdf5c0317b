"""Read a pkm_dynamics MCAP log: messages decoded with mcap_ros2, arrays for replay and plots.

The file is read sequentially (``mcap.stream_reader.StreamReader``), so a file cut short by a
crash (no summary, a torn last record) is readable up to its last complete chunk when
``allow_truncated=True``; otherwise a missing footer is an error.
"""

from collections import defaultdict, deque
from dataclasses import dataclass, field
import os

import numpy as np
import yaml

from pkm_dynamics.bags.errors import BagError
from pkm_dynamics.core.errors import excerpt
from pkm_dynamics.core.optional import require
from pkm_dynamics.kinematics.trajectory import StateArrays

STATE_TOPIC = "/platform/state"
PART_TOPICS = ("/platform/pose", "/platform/twist", "/platform/accel")
STATE_TYPE = "pkm_dynamics/msg/PlatformState"
PART_TYPES = ("geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/TwistStamped", "geometry_msgs/msg/AccelStamped")
JOINT_STATE_TYPE = "sensor_msgs/msg/JointState"
INFO_RECORD = "pkm_dynamics"


@dataclass
class Bag:
    """Everything in one log. ``messages[topic]``: list of (log_time_ns, decoded message)."""

    path: str
    profile: str
    complete: bool                       # footer reached (False: truncated file read up to the cut)
    info: dict                           # the 'pkm_dynamics' metadata record ({} if absent)
    rosbag2: dict                        # parsed 'rosbag2' serialized_metadata ({} if absent)
    topics: dict = field(default_factory=dict)      # topic -> type name
    channel_metadata: dict = field(default_factory=dict)
    messages: dict = field(default_factory=dict)
    stop_reason: str = ""

    def count(self, topic):
        return len(self.messages.get(topic, ()))


@dataclass
class StateSeries(StateArrays):
    """Platform states in recorded order: stamps (N,) ns and the six input arrays."""

    stamp_ns: np.ndarray
    position: np.ndarray
    quaternion: np.ndarray
    linear_velocity: np.ndarray
    angular_velocity: np.ndarray
    linear_acceleration: np.ndarray
    angular_acceleration: np.ndarray
    frame_id: list
    topic: str

    def __len__(self):
        return len(self.stamp_ns)


@dataclass
class EffortSeries:
    stamp_ns: np.ndarray
    names: list
    effort: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    topic: str


def read_bag(path, allow_truncated=False, topics=None):
    """Read and decode a log. Bad input (missing, empty, not MCAP, corrupt, truncated without
    ``allow_truncated``) raises :class:`BagError` with one readable line."""
    require("mcap_ros2.decoder")
    from mcap.exceptions import EndOfFile   # mcap: optional (MCAP logs)
    from mcap.records import Channel, Footer, Header, Message, Metadata, Schema   # mcap: optional (MCAP logs)
    from mcap.stream_reader import CRCValidationError   # mcap: optional (MCAP logs)
    from mcap.stream_reader import StreamReader   # mcap: optional (MCAP logs)
    from mcap_ros2.decoder import DecoderFactory   # mcap-ros2-support: optional (MCAP logs)

    path = os.fspath(path)
    try:
        size = os.path.getsize(path)
    except OSError as exc:
        raise BagError(f"{path}: cannot read ({exc.strerror})") from None
    if size == 0:
        raise BagError(f"{path}: empty file (not an MCAP log)")
    with open(path, "rb") as f:
        if f.read(8) != b"\x89MCAP0\r\n":
            raise BagError(f"{path}: not an MCAP file (bad magic bytes)")
    factory = DecoderFactory()
    schemas_, channels, decoders = {}, {}, {}
    bag = Bag(path=path, profile="", complete=False, info={}, rosbag2={})
    footer_seen = False
    try:
        with open(path, "rb") as f:
            for rec in StreamReader(f, validate_crcs=True, record_size_limit=512 * 2 ** 20).records:
                if isinstance(rec, Header):
                    bag.profile = rec.profile
                elif isinstance(rec, Schema):
                    schemas_[rec.id] = rec
                elif isinstance(rec, Channel):
                    channels[rec.id] = rec
                    bag.topics[rec.topic] = schemas_[rec.schema_id].name if rec.schema_id in schemas_ else ""
                    bag.channel_metadata[rec.topic] = dict(rec.metadata)
                    bag.messages.setdefault(rec.topic, [])
                elif isinstance(rec, Message):
                    ch = channels.get(rec.channel_id)
                    if ch is None:
                        raise BagError(f"{path}: message on unknown channel {rec.channel_id}")
                    if topics is not None and ch.topic not in topics:
                        continue
                    dec = decoders.get(rec.channel_id)
                    if dec is None:
                        dec = factory.decoder_for(ch.message_encoding, schemas_.get(ch.schema_id))
                        if dec is None:
                            raise BagError(f"{path}: topic {excerpt(ch.topic, 60)}: cannot decode its message "
                                           "encoding (expected cdr with a ros2msg schema)")
                        decoders[rec.channel_id] = dec
                    bag.messages[ch.topic].append((rec.log_time, dec(rec.data)))
                elif isinstance(rec, Metadata):
                    if rec.name == INFO_RECORD:
                        bag.info = dict(rec.metadata)
                    elif rec.name == "rosbag2":
                        try:
                            bag.rosbag2 = yaml.safe_load(rec.metadata.get("serialized_metadata", "")) or {}
                        except yaml.YAMLError:
                            bag.rosbag2 = {}
                elif isinstance(rec, Footer):
                    footer_seen = True
    except BagError:
        raise
    except EndOfFile:               # cut short (a crash): the complete records before the cut are usable
        bag.stop_reason = "the file ends inside a record"
    except Exception as exc:  # noqa: BLE001 - damage (CRC, garbage, undecodable data) is never a truncation
        if footer_seen and not isinstance(exc, CRCValidationError):   # only the closing magic is short
            bag.stop_reason = "the file ends inside the closing magic bytes"
            return _finish(bag, allow_truncated)
        raise BagError(f"{path}: damaged MCAP file ({_damage(exc)}); not read, not even with "
                       "--allow-truncated") from None
    else:
        bag.complete = footer_seen      # the footer and the closing magic bytes were read in full
    return _finish(bag, allow_truncated)


def _finish(bag, allow_truncated):
    path = bag.path
    if bag.profile and bag.profile != "ros2":
        raise BagError(f"{path}: the MCAP profile is not 'ros2'")
    if not bag.complete and not allow_truncated:
        why = f" ({bag.stop_reason})" if bag.stop_reason else ""
        n = sum(len(v) for v in bag.messages.values())
        raise BagError(f"{path}: damaged or truncated MCAP file{why}; {n} message(s) readable before "
                       "the damage")
    return bag


def _damage(exc):
    """What is damaged, without the file's bytes (mcap messages may quote them)."""
    from mcap.stream_reader import CRCValidationError   # mcap: optional (MCAP logs)

    if isinstance(exc, CRCValidationError):
        return f"CRC mismatch in a {type(exc.record).__name__} record"
    return f"{type(exc).__name__} while reading the records"


def _stamp(h):
    return int(h.stamp.sec) * 1_000_000_000 + int(h.stamp.nanosec)


def _v(x):
    return [x.x, x.y, x.z]


def _series(msgs, topic, get):
    rows = [get(m) for _, m in msgs]
    cols = list(zip(*rows)) if rows else [()] * 8
    return StateSeries(stamp_ns=np.array(cols[0], dtype=np.int64), frame_id=list(cols[1]), topic=topic,
                       **{k: np.array(c, dtype=float).reshape(-1, 4 if k == "quaternion" else 3)
                          for k, c in zip(("position", "quaternion", "linear_velocity", "angular_velocity",
                                           "linear_acceleration", "angular_acceleration"), cols[2:])})


def pair_by_stamp(a, b):
    """[(i, j)]: the k-th occurrence of a stamp in ``a`` with its k-th occurrence in ``b`` (why: a
    stamp may repeat, e.g. a paused clock; a dict by stamp would pair every repeat with the last)."""
    where = defaultdict(deque)
    for j, s in enumerate(b):
        where[int(s)].append(j)
    return [(i, where[int(s)].popleft()) for i, s in enumerate(a) if where.get(int(s))]


def _check_type(bag, topic, expected):
    if bag.topics.get(topic) != expected:
        raise BagError(f"{bag.path}: topic {topic} has type {bag.topics.get(topic)!r}, expected {expected}")


def input_states(bag, source="auto"):
    """The recorded inputs as a :class:`StateSeries`: ``platform/state`` (``source='state'``), the
    three stamped topics matched by equal stamps (``'parts'``), or the first available (``'auto'``)."""
    have_state = bag.count(STATE_TOPIC) > 0
    have_parts = all(bag.count(t) > 0 for t in PART_TOPICS)
    if source == "state" or (source == "auto" and have_state):
        if not have_state:
            raise BagError(f"{bag.path}: no messages on {STATE_TOPIC}")
        _check_type(bag, STATE_TOPIC, STATE_TYPE)

        def get(m):
            p, o = m.pose.position, m.pose.orientation
            return (_stamp(m.header), m.header.frame_id, _v(p), [o.x, o.y, o.z, o.w], _v(m.twist.linear),
                    _v(m.twist.angular), _v(m.accel.linear), _v(m.accel.angular))
        return _series(bag.messages[STATE_TOPIC], STATE_TOPIC, get)
    if source in ("parts", "auto") and have_parts:
        for t, ty in zip(PART_TOPICS, PART_TYPES):
            _check_type(bag, t, ty)
        pose, twist, accel = ([(_stamp(m.header), m) for _, m in bag.messages[t]] for t in PART_TOPICS)
        pairs_t = dict(pair_by_stamp([s for s, _ in pose], [s for s, _ in twist]))
        pairs_a = dict(pair_by_stamp([s for s, _ in pose], [s for s, _ in accel]))
        matched = [(pose[k][1], twist[pairs_t[k]][1], accel[pairs_a[k]][1]) for k in range(len(pose))
                   if k in pairs_t and k in pairs_a]
        if not matched:
            raise BagError(f"{bag.path}: no pose/twist/accel triple with equal stamps")

        def get(triple):
            p, t, a = triple
            pp, o = p.pose.position, p.pose.orientation
            return (_stamp(p.header), p.header.frame_id, _v(pp), [o.x, o.y, o.z, o.w], _v(t.twist.linear),
                    _v(t.twist.angular), _v(a.accel.linear), _v(a.accel.angular))
        return _series([(None, m) for m in matched], "+".join(PART_TOPICS), get)
    present = ", ".join(f"{t} ({n})" for t, n in ((t, bag.count(t)) for t in bag.topics)) or "none"
    raise BagError(f"{bag.path}: no platform inputs: expected messages on {STATE_TOPIC} or on all of "
                   f"{', '.join(PART_TOPICS)}; topics in the file: {present}")


def effort_topic(bag, node_name=None):
    """The JointState topic with the efforts (``/<node>/joint_efforts``), or None."""
    node_name = node_name or bag.info.get("node_name", "pkm_dynamics")
    want = f"/{node_name.strip('/')}/joint_efforts"
    if bag.topics.get(want) == JOINT_STATE_TYPE:
        return want
    others = [t for t, ty in bag.topics.items() if ty == JOINT_STATE_TYPE and t.endswith("/joint_efforts")]
    return others[0] if len(others) == 1 else None


def efforts(bag, topic=None):
    """The recorded efforts as an :class:`EffortSeries` (BagError if there are none)."""
    topic = topic or effort_topic(bag)
    if topic is None or not bag.count(topic):
        present = ", ".join(f"{t} ({n})" for t, n in ((t, bag.count(t)) for t in bag.topics)) or "none"
        raise BagError(f"{bag.path}: no efforts: expected sensor_msgs/msg/JointState messages on "
                       f"/{bag.info.get('node_name', 'pkm_dynamics')}/joint_efforts; topics in the file: {present}")
    msgs = [m for _, m in bag.messages[topic]]
    names = list(msgs[0].name)
    n = len(names)
    for m in msgs:
        if list(m.name) != names or len(m.effort) != n:
            raise BagError(f"{bag.path}: {topic}: joint names or effort lengths change between messages")

    def arr(attr):
        rows = [list(getattr(m, attr)) for m in msgs]
        return np.array(rows, dtype=float) if all(len(r) == n for r in rows) else np.full((len(msgs), n), np.nan)
    return EffortSeries(stamp_ns=np.array([_stamp(m.header) for m in msgs], dtype=np.int64), names=names,
                        effort=arr("effort"), position=arr("position"), velocity=arr("velocity"), topic=topic)
