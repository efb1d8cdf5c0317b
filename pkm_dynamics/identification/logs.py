"""Actuator positions and efforts of an identification log (sensor_msgs/JointState in an MCAP bag).

A real machine logs its encoders and motor efforts, usually as one JointState topic
(``/joint_states``: position and effort) or positions there and efforts on another topic; the
effort topic is selectable. Joints are matched by name to the model's actuators (extra joints are
ignored). A log is refused, with one line that says why, when it has not the topics, is too short,
holds NaN, or belongs to another robot (the ``pkm_dynamics`` record names another robot or
structure, or the joint names are not this robot's actuators).
"""

from dataclasses import dataclass
import os

import numpy as np

from pkm_dynamics.bags.make import OUTPUT_QOS
from pkm_dynamics.bags.reader import JOINT_STATE_TYPE, pair_by_stamp, read_bag
from pkm_dynamics.bags.writer import BagWriter, encode
from pkm_dynamics.core.errors import excerpt
from pkm_dynamics.core.version import __version__
from pkm_dynamics.identification.regression import IdentificationError

POSITION_TOPIC = "/joint_states"
MIN_DURATION = 1.0            # s: a shorter log cannot separate inertia from friction and offsets


@dataclass(frozen=True)
class ActuatorLog:
    path: str
    stamp_ns: np.ndarray       # (N,)
    positions: np.ndarray      # (N, n) m or rad, in the model's actuator order
    efforts: np.ndarray        # (N, n) N or N·m


def _messages(bag, topic, what):
    if topic not in bag.topics:
        present = ", ".join(excerpt(t, 60) for t in bag.topics) or "none"
        raise IdentificationError(f"{bag.path}: no {what} topic {excerpt(topic, 60)} (topics in the file: {present}); "
                                  f"choose it with --{what}-topic")
    if bag.topics[topic] != JOINT_STATE_TYPE or not bag.count(topic):
        raise IdentificationError(f"{bag.path}: {excerpt(topic, 60)} has no {JOINT_STATE_TYPE} messages")
    return [m for _, m in bag.messages[topic]]


def _columns(bag, topic, msgs, field, actuators):
    """(N, n) of ``field`` in actuator order, and the (N,) stamps."""
    names = list(msgs[0].name)
    missing = [a for a in actuators if a not in names]
    if missing:
        raise IdentificationError(f"{bag.path}: {excerpt(topic, 60)} has no joints named {', '.join(missing)}: a "
                                  "log of another robot (its joint names are not this robot's actuators)")
    index = [names.index(a) for a in actuators]
    rows = []
    for m in msgs:
        values = list(getattr(m, field))
        if list(m.name) != names or len(values) != len(names):
            raise IdentificationError(f"{bag.path}: {excerpt(topic, 60)}: the joint names or the {field} lengths "
                                      "change between messages")
        rows.append([values[i] for i in index])
    stamps = np.array([m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in msgs], dtype=np.int64)
    return np.array(rows, dtype=float), stamps


def check_robot(bag, model):
    """Refuse a log whose pkm_dynamics record names another robot or structure."""
    robot, structure = bag.info.get("robot"), bag.info.get("definition_sha256")
    if robot is not None and robot != model.name:
        raise IdentificationError(f"{bag.path}: a log of another robot ({excerpt(robot, 40)}), not {model.name}")
    if structure is not None and structure != model.structure_sha256:
        raise IdentificationError(f"{bag.path}: recorded for another structure of {model.name} (definition sha256 "
                                  f"{excerpt(structure, 16)}…, the model has {model.structure_sha256[:16]}…)")


def read_actuator_log(path, model, position_topic=POSITION_TOPIC, effort_topic=None):
    """:class:`ActuatorLog` of ``path`` for ``model``; ``effort_topic`` None: the position topic."""
    effort_topic = effort_topic or position_topic
    bag = read_bag(path, topics={position_topic, effort_topic})
    check_robot(bag, model)
    actuators = list(model.actuator_names)
    pos_msgs = _messages(bag, position_topic, "position")
    q, stamps = _columns(bag, position_topic, pos_msgs, "position", actuators)
    if effort_topic == position_topic:
        tau, _ = _columns(bag, effort_topic, pos_msgs, "effort", actuators)
    else:
        tau_all, tau_stamps = _columns(bag, effort_topic, _messages(bag, effort_topic, "effort"), "effort", actuators)
        pairs = pair_by_stamp(stamps, tau_stamps)
        if len(pairs) < 2:
            raise IdentificationError(f"{path}: no efforts with the stamps of the positions")
        keep, rows = zip(*pairs)
        q, stamps, tau = q[list(keep)], stamps[list(keep)], tau_all[list(rows)]
    bad = ~(np.all(np.isfinite(q), axis=1) & np.all(np.isfinite(tau), axis=1))
    if np.any(bad):
        raise IdentificationError(f"{path}: NaN or inf in the log (first at sample {int(np.argmax(bad))} of {len(q)}, "
                                  f"{int(bad.sum())} samples); cut or repair the log")
    order = np.argsort(stamps, kind="stable")
    duration = (stamps[order[-1]] - stamps[order[0]]) * 1e-9 if len(stamps) > 1 else 0.0
    if duration < MIN_DURATION:
        raise IdentificationError(f"{path}: the log is too short ({duration:.3g} s, {len(q)} samples; at least "
                                  f"{MIN_DURATION:g} s of excitation is needed)")
    return ActuatorLog(os.fspath(path), stamps[order], q[order], tau[order])


def write_actuator_log(path, model, stamps_ns, positions, efforts, info=None, topic=POSITION_TOPIC):
    """A JointState log (positions and efforts of the actuators) with the pkm_dynamics record, as a
    machine's encoder/current log would be (the simulated plants of the closed-loop checks write it)."""
    names = list(model.actuator_names)
    record = {"robot": model.name, "definition_sha256": model.structure_sha256, "kind": "actuator_log",
              "generator_version": __version__, "samples": str(len(stamps_ns)), **(info or {})}
    with BagWriter(os.fspath(path), name=os.path.basename(os.fspath(path))) as w:
        w.add_metadata("pkm_dynamics", record)
        w.add_topic(topic, JOINT_STATE_TYPE, [OUTPUT_QOS])
        for stamp, q, tau in zip(stamps_ns, positions, efforts):
            sec, nsec = divmod(int(stamp), 1_000_000_000)
            msg = {"header": {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": ""}, "name": names,
                   "position": [float(v) for v in q], "velocity": [], "effort": [float(v) for v in tau]}
            w.write(topic, encode(JOINT_STATE_TYPE, msg), int(stamp))
