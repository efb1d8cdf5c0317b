"""Offline replay: the recorded inputs of a log through the library (one batch call), compared
with the recorded efforts.

Error measure, per sample k and actuator i:
    abs_ki = |computed_ki − recorded_ki|,
    rel_ki = abs_ki / max(‖recorded_k‖∞, 1e-6 · max_k ‖recorded_k‖∞, 1e-12)
(relative to the largest effort of that sample, so an actuator whose effort crosses zero does not
blow the measure up, with a floor of 1e-6 of the log's peak effort for samples where every effort
is ~0, e.g. a planar robot at rest, whose efforts are then rounding noise). The replay passes
when max rel ≤ tol.
"""

from dataclasses import dataclass
from dataclasses import replace
import re

import numpy as np

from pkm_dynamics import load_model
from pkm_dynamics.bags.errors import BagError
from pkm_dynamics.bags.reader import efforts, input_states, pair_by_stamp, read_bag

REL_FLOOR = 1e-6        # of the peak effort of the log
ABS_FLOOR = 1e-12


def relative_errors(computed, recorded):
    """(abs, rel) errors (N, n) of computed vs recorded efforts (module docstring)."""
    computed, recorded = np.asarray(computed, float), np.asarray(recorded, float)
    abs_err = np.abs(computed - recorded)
    peak = np.max(np.abs(recorded)) if recorded.size else 0.0
    scale = np.maximum(np.max(np.abs(recorded), axis=1, keepdims=True), max(REL_FLOOR * peak, ABS_FLOOR))
    return abs_err, abs_err / scale


@dataclass
class ReplayResult:
    robot: str
    bag: str
    names: list
    units: list
    samples: int
    stamp_ns: np.ndarray
    inputs: object                 # reader.StateSeries
    recorded: np.ndarray           # (N, n) recorded (expected) efforts
    computed: np.ndarray           # (N, n) library efforts
    abs_err: np.ndarray
    rel_err: np.ndarray
    tol: float
    kind: str
    skipped: int = 0               # inputs without a recorded effort (recordings, truncated files)
    hash_checked: bool = True      # False: the log records no hashes (allowed by allow_unhashed)

    @property
    def max_rel(self):
        return float(np.max(self.rel_err)) if self.rel_err.size else 0.0

    @property
    def ok(self):
        return self.max_rel <= self.tol         # False for NaN

    def table(self):
        head = f"{'actuator':>14} {'unit':>4} {'max abs':>11} {'median abs':>11} {'max rel':>10} {'median rel':>10}"
        rows = [head]
        for i, (n, u) in enumerate(zip(self.names, self.units)):
            a, r = self.abs_err[:, i], self.rel_err[:, i]
            rows.append(f"{n:>14} {u:>4} {a.max():11.3e} {np.median(a):11.3e} {r.max():10.2e} {np.median(r):10.2e}")
        return "\n".join(rows)


def _hash(text):
    """A recorded hash for a message: itself if it is one (64 hex digits), else only its length."""
    text = str(text)
    return text if re.fullmatch(r"[0-9a-f]{64}", text) else f"<not a sha256: {len(text)} characters>"


def check_hashes(bag, model, allow_unhashed=False):
    """Refuse a log made for another structure or other values than ``model``; a log that records
    no hashes is refused unless ``allow_unhashed`` (then the result says it was not checked).
    Returns whether the hashes were checked."""
    info = bag.info
    if not (info.get("definition_sha256") and info.get("values_sha256")):
        if allow_unhashed:
            return False
        raise BagError(f"{bag.path}: the log records no definition_sha256/values_sha256, so it cannot be checked "
                       f"against {model.name}; refusing to compare (--allow-unhashed compares anyway, unchecked)")
    if info["definition_sha256"] != model.structure_sha256:
        raise BagError(f"{bag.path}: recorded for definition sha256 {_hash(info['definition_sha256'])}, but "
                       f"the loaded model {model.name} has definition sha256 {model.structure_sha256}; refusing to "
                       "compare")
    if info["values_sha256"] != model.values_sha256:
        raise BagError(f"{bag.path}: recorded with values sha256 {_hash(info['values_sha256'])}, but the "
                       f"loaded model {model.name} has values sha256 {model.values_sha256} (other dimensions, masses "
                       "or gravity); refusing to compare")
    return True


def load_for_bag(bag, robot=None, model_dir=None, allow_unhashed=False):
    """(model, hashes checked): the model the log was made for (``robot`` overrides the recorded name)."""
    name = robot or bag.info.get("robot")
    if not name:
        raise BagError(f"{bag.path}: no pkm_dynamics metadata naming the robot; give --robot")
    if not robot and not re.fullmatch(r"[A-Za-z0-9_]{1,64}", str(name)):    # a name, never a path from a file
        raise BagError(f"{bag.path}: the robot recorded in the log is not a robot name; give --robot")
    model = load_model(name, model_dir=model_dir)
    return model, check_hashes(bag, model, allow_unhashed)


def match_efforts(bag, states, require_all=True):
    """Recorded efforts aligned with ``states`` by stamp: (efforts, rows, kept input indices).

    ``require_all``: every input must have its effort (a generated log); otherwise (a recording,
    where the node may have rejected samples, or a truncated file) inputs without one are skipped.
    """
    rec = efforts(bag)
    pairs = dict(pair_by_stamp(states.stamp_ns, rec.stamp_ns))
    rows = [pairs.get(k) for k in range(len(states))]
    missing = sum(r is None for r in rows)
    if missing and (require_all or missing == len(rows)):
        raise BagError(f"{bag.path}: {missing} of {len(rows)} input samples have no recorded effort on "
                       f"{rec.topic} with the same stamp")
    keep = np.array([k for k, r in enumerate(rows) if r is not None], dtype=int)
    return rec, np.array([rows[k] for k in keep], dtype=int), keep


def _subset(states, keep):
    return replace(states, stamp_ns=states.stamp_ns[keep], frame_id=[states.frame_id[k] for k in keep],
                   **{f: getattr(states, f)[keep] for f in ("position", "quaternion", "linear_velocity",
                                                            "angular_velocity", "linear_acceleration",
                                                            "angular_acceleration")})


def replay(path, robot=None, tol=1e-8, model_dir=None, source="auto", bag=None, allow_truncated=False,
           allow_unhashed=False):
    """Replay ``path`` offline; returns a :class:`ReplayResult` (BagError on unusable input).
    ``allow_truncated``: use what a crashed recording holds up to its last complete chunk;
    ``allow_unhashed``: compare a log without recorded hashes (``hash_checked`` is then False)."""
    bag = bag or read_bag(path, allow_truncated=allow_truncated)
    model, hash_checked = load_for_bag(bag, robot, model_dir, allow_unhashed)
    states = input_states(bag, source)
    rec, rows, keep = match_efforts(bag, states, require_all=bag.complete and bag.info.get("kind") == "reference")
    skipped = len(states) - len(keep)
    if skipped:
        states = _subset(states, keep)
    if len(rec.names) != model.n_actuators:
        raise BagError(f"{bag.path}: {len(rec.names)} recorded efforts, but {model.name} has "
                       f"{model.n_actuators} actuators")
    base = bag.info.get("base_frame")
    if base and any(f != base for f in states.frame_id):
        raise BagError(f"{bag.path}: inputs with a frame_id other than the recorded base_frame")
    r = model.inverse_dynamics(*states.arrays(), data=model.create_data())
    computed = np.asarray(r.actuator_efforts, dtype=float).reshape(len(states), model.n_actuators)
    recorded = rec.effort[rows]
    abs_err, rel_err = relative_errors(computed, recorded)
    units = ["N·m" if t == "R" else "N" for t in model.actuator_types]
    return ReplayResult(robot=model.name, bag=bag.path, names=rec.names, units=units, samples=len(states),
                        stamp_ns=states.stamp_ns, inputs=states, recorded=recorded, computed=computed,
                        abs_err=abs_err, rel_err=rel_err, tol=float(tol),
                        kind=bag.info.get("kind", "recorded"), skipped=skipped, hash_checked=hash_checked)
