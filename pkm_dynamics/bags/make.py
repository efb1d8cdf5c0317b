"""``make-bag``: a trajectory log with the node's inputs and the expected outputs.

For every sample k of the trajectory (stamp = EPOCH_NS + round(t_k · 1e9), fixed, never wall
time) the log holds, all with that stamp as log and publish time:
- ``/platform/state`` (pkm_dynamics/msg/PlatformState),
- ``/platform/pose``, ``/platform/twist``, ``/platform/accel`` (geometry_msgs *Stamped),
- ``/pkm_dynamics/joint_efforts`` (sensor_msgs/msg/JointState): the expected efforts, actuator
  positions and velocities from an *effort provider*. The command line uses the generated model
  (:class:`ModelEfforts`, metadata ``kind: model``); the test tooling passes the independent
  Pinocchio reference (``test/pkm_reference``, ``kind: reference``), which is how the logs in
  ``bags/`` are made: a log whose expectations came from the code under test would check nothing.

The metadata record ``pkm_dynamics`` names the robot, its structure (definition) and values
sha256, the generator version, the trajectory and the command that made the file; the creation
time is the only wall-clock value and is kept out of the messages, so the same inputs give the
same decoded messages.
"""

import datetime
import os
import shlex
import tempfile

import numpy as np

from pkm_dynamics.bags import schemas
from pkm_dynamics.bags.errors import BagError
from pkm_dynamics.bags.reader import PART_TOPICS, PART_TYPES, STATE_TOPIC, STATE_TYPE
from pkm_dynamics.bags.writer import BagWriter, encode
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.core.version import __version__
from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.kinematics.trajectory import smooth_trajectory
from pkm_dynamics.loading import load_model

EPOCH_NS = 1_700_000_000_000_000_000      # 2023-11-14T22:13:20Z: the first stamp of every generated log
NODE_NAME = "pkm_dynamics"                # pkm_dynamics.ros.node.PkmDynamicsNode's default name
BASE_FRAME = "base"                       # the node's default base_frame parameter
TRAJECTORIES = ("smooth", "sines")
INPUT_QOS = schemas.qos_profile("reliable", depth=100)     # the node's reliable input QoS
OUTPUT_QOS = schemas.qos_profile("reliable", depth=10)     # the node's OUTPUT_QOS


def smooth_motion(definition, values, duration, rate):
    """(t (N,), position, quaternion, v, w, a, dw) of the built-in smooth motion (two sines per free
    coordinate under a start/stop envelope: at rest at both ends)."""
    tr = smooth_trajectory(definition, values, duration=duration, rate=rate)
    return (tr.t,) + tuple(np.asarray(a, dtype=float) for a in tr.arrays())


MOTIONS = {"smooth": smooth_motion}


def trajectory(definition, values, name="smooth", duration=2.0, rate=500.0, motions=None):
    """(t (N,), position, quaternion, v, w, a, dw) of the motion ``name`` (a key of ``motions``,
    default :data:`MOTIONS`): a callable (definition, values, duration, rate) -> those arrays."""
    motions = MOTIONS if motions is None else motions
    if not (np.isfinite(duration) and duration > 0 and np.isfinite(rate) and rate > 0):
        raise BagError(f"--duration and --rate must be > 0 (got {duration}, {rate})")
    n = int(np.floor(duration * rate + 1e-9)) + 1
    if n > 1_000_000:
        raise BagError(f"{n} samples is too many for a log (duration × rate ≤ 1e6)")
    if name not in motions:
        raise BagError(f"unknown trajectory {name!r} (one of: {', '.join(motions)})")
    return motions[name](definition, values, duration, rate)


class ModelEfforts:
    """Effort provider: the generated model of the definition (the library's own inverse dynamics).

    A provider is a callable (definition, values, states) -> dict of (N, n_a) arrays
    ``actuator_efforts``, ``actuator_positions``, ``actuator_velocities``, with the text
    attributes ``kind`` and ``description`` that go into the log's metadata.
    """

    kind = "model"

    def __init__(self, robot):
        self.robot = robot
        self.description = f"pkm_dynamics {__version__} generated model"

    def __call__(self, definition, values, states):
        model = load_model(self.robot)
        try:
            r = model.inverse_dynamics(*states)
        except PkmDynamicsError as exc:
            raise BagError(f"the generated model cannot evaluate the trajectory ({exc.reason}: {exc})") from None
        return {"actuator_efforts": np.asarray(r.actuator_efforts, dtype=float),
                "actuator_positions": np.asarray(r.actuator_positions, dtype=float),
                "actuator_velocities": np.asarray(r.actuator_velocities, dtype=float)}


def _header(stamp_ns, frame):
    sec, nsec = divmod(int(stamp_ns), 1_000_000_000)
    return {"stamp": {"sec": sec, "nanosec": nsec}, "frame_id": frame}


def _vec(v):
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def state_dicts(stamp_ns, pos, quat, v, w, a, dw, frame=BASE_FRAME):
    """PlatformState and the three stamped messages of one sample, as dicts for :func:`encode`."""
    h = _header(stamp_ns, frame)
    pose = {"position": _vec(pos), "orientation": {"x": float(quat[0]), "y": float(quat[1]),
                                                   "z": float(quat[2]), "w": float(quat[3])}}
    twist = {"linear": _vec(v), "angular": _vec(w)}
    accel = {"linear": _vec(a), "angular": _vec(dw)}
    return ({"header": h, "pose": pose, "twist": twist, "accel": accel},
            ({"header": h, "pose": pose}, {"header": h, "twist": twist}, {"header": h, "accel": accel}))


def command_line(robot, out, duration, rate, name):
    return shlex.join(["pkm-dynamics", "make-bag", str(robot), "--out", os.fspath(out), "--duration",
                       f"{duration:g}", "--rate", f"{rate:g}", "--trajectory", name])


def make_bag(robot, out, duration=2.0, rate=500.0, trajectory_name="smooth", compression="zstd",
             command=None, expected=None, motions=None):
    """Write the log of ``robot`` (name or YAML path) to ``out``; returns a summary dict.

    ``expected``: the effort provider (default :class:`ModelEfforts` of ``robot``); ``motions``:
    the trajectories by name (default :data:`MOTIONS`). The file is written next to ``out``
    under a temporary name and renamed when complete.
    """
    out = os.fspath(out)
    folder = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(folder):
        raise BagError(f"--out {out}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise BagError(f"--out {out}: folder {folder} is not writable")
    path = resolve_robot(robot)
    definition = load_definition(path)
    values = definition.values()
    t, *states = trajectory(definition, values, trajectory_name, duration, rate, motions)
    expected = ModelEfforts(path) if expected is None else expected
    ref = expected(definition, values, states)
    stamps = EPOCH_NS + np.round(t * 1e9).astype(np.int64)
    names = list(definition.actuator_names)
    info = {
        "robot": definition.name,
        "definition_sha256": definition.structure_sha256(),
        "values_sha256": values.sha256(),
        "definition_file": os.path.basename(str(path)),
        "generator": "pkm_dynamics make-bag",
        "generator_version": __version__,
        "command": command or command_line(robot, out, duration, rate, trajectory_name),
        "created": datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0).isoformat(),
        "kind": expected.kind,
        "expected_from": expected.description,
        "trajectory": trajectory_name,
        "duration": f"{duration:g}",
        "rate": f"{rate:g}",
        "samples": str(len(t)),
        "epoch_ns": str(EPOCH_NS),
        "platform_dof": ",".join(definition.platform_dof),
        "actuator_names": ",".join(names),
        "node_name": NODE_NAME,
        "base_frame": BASE_FRAME,
    }
    fd, tmp = tempfile.mkstemp(prefix=".make-bag-", suffix=".mcap", dir=folder)
    os.close(fd)
    effort_topic = f"/{NODE_NAME}/joint_efforts"
    try:
        w = BagWriter(tmp, compression=compression, name=os.path.basename(out))
        w.add_metadata("pkm_dynamics", info)
        w.add_topic(STATE_TOPIC, STATE_TYPE, [INPUT_QOS])
        for topic, ty in zip(PART_TOPICS, PART_TYPES):
            w.add_topic(topic, ty, [INPUT_QOS])
        w.add_topic(effort_topic, "sensor_msgs/msg/JointState", [OUTPUT_QOS])
        for k, stamp in enumerate(stamps):
            state, parts = state_dicts(stamp, *(s[k] for s in states))
            w.write(STATE_TOPIC, encode(STATE_TYPE, state), stamp)
            for topic, ty, msg in zip(PART_TOPICS, PART_TYPES, parts):
                w.write(topic, encode(ty, msg), stamp)
            js = {"header": state["header"], "name": names,
                  "position": ref["actuator_positions"][k].tolist(),
                  "velocity": ref["actuator_velocities"][k].tolist(),
                  "effort": ref["actuator_efforts"][k].tolist()}
            w.write(effort_topic, encode("sensor_msgs/msg/JointState", js), stamp)
        w.close(custom_data={k: info[k] for k in ("robot", "definition_sha256", "values_sha256",
                                                  "generator_version", "command")})
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, out)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return {"path": out, "robot": definition.name, "samples": len(t), "bytes": os.path.getsize(out),
            "definition_sha256": info["definition_sha256"], "compression": w.compression,
            "max_abs_effort": float(np.max(np.abs(ref["actuator_efforts"])))}
