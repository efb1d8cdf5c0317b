"""Identification from logs: actuator log -> filtered q_a, q̇_a, q̈_a -> platform states by forward
kinematics -> stacked actuator-space base regressor -> weighted least squares -> report values.

The model must be a DynPar 3 model (``load_model(robot, parameters=3)``): its base parameters are
what the data can identify. Its own values (the definition's CAD values) only fix the kinematics
and serve as the comparison ("CAD") prediction.
"""

from dataclasses import dataclass, field, replace

import numpy as np

from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.identification import regression as reg
from pkm_dynamics.identification.consistent import consistent_solution
from pkm_dynamics.identification.logs import POSITION_TOPIC, read_actuator_log
from pkm_dynamics.identification.signals import (decimation, default_cutoff, filtered_motion, HELD_EFFORT_DELAY,
                                                 sample_rate, trimmed)
from pkm_dynamics.runtime.forward_kinematics import platform_trajectory


@dataclass(frozen=True)
class Options:
    friction: tuple = ()              # kinds of reg.FRICTION_KINDS
    cutoff: float = None              # Hz (None: signals.default_cutoff of the sample rate)
    decimate: int = None              # keep every k-th filtered sample (None: from the cut-off)
    position_topic: str = POSITION_TOPIC
    effort_topic: str = None          # None: the position topic
    essential: float = None           # %: essential parameters with relative σ below this (None: all)
    consistent: bool = False          # the physically consistent solution (CVXPY)
    effort_delay: float = HELD_EFFORT_DELAY   # samples the logged efforts lag the states (0.5: held commands)
    # with Coulomb columns: rows with |q̇_a| below this fraction of its peak are left out
    min_speed: float = 0.15


@dataclass(frozen=True)
class LogRows:
    path: str
    rate: float
    stacked: reg.Stacked
    efforts: np.ndarray           # (N, n) filtered measured efforts of the kept rows
    t: np.ndarray                 # (N,) s from the log's start


@dataclass
class Result:
    model_name: str
    estimate: reg.Estimate
    training: list
    validation: list
    cutoff: float
    consistent: dict = None           # name -> value of the physically consistent solution
    consistent_status: str = ""       # the solver's status of it
    residuals: dict = field(default_factory=dict)      # path -> (identified rel. RMS (n,), CAD rel. RMS (n,))

    def friction(self, actuators):
        """{actuator: {kind: value}} of the identified friction columns."""
        out = {}
        for name, value in self.estimate.as_dict().items():
            if "." in name:
                actuator, kind = name.rsplit(".", 1)
                out.setdefault(actuator, {})[kind] = value
        return {a: out[a] for a in actuators if a in out}

    def base_parameters(self, cad):
        """{name: value}; a silent parameter (no effect on the efforts) keeps its ``cad`` value."""
        values = self.consistent or self.estimate.as_dict()
        return {n: (float(cad[n]) if n in self.estimate.silent else v) for n, v in values.items() if "." not in n}

    def sigma(self):
        return {n: float(s) for n, s in zip(self.estimate.names, self.estimate.sigma)
                if "." not in n and np.isfinite(s)}


def friction_kinds(model, requested=()):
    """The friction kinds that some leg's ``friction`` key gives a non-zero value (the definition keeps
    a kind it does not give as 0), and those ``requested``."""
    named = set(requested)
    if model.friction is not None:      # (n, 3): coulomb, viscous, offset per actuator
        named.update(kind for j, kind in enumerate(reg.FRICTION_KINDS) if np.any(model.friction[:, j] != 0))
    unknown = sorted(named - set(reg.FRICTION_KINDS))
    if unknown:
        raise reg.IdentificationError(f"--friction: unknown kind {', '.join(unknown)} (one of "
                                      f"{', '.join(reg.FRICTION_KINDS)})")
    return tuple(k for k in reg.FRICTION_KINDS if k in named)


def log_rows(model, path, options, kinds, cutoff=None):
    """:class:`LogRows` of one log (filtered, trimmed, decimated; states by forward kinematics)."""
    log = read_actuator_log(path, model, options.position_topic, options.effort_topic)
    rate = sample_rate(log.stamp_ns, path)
    cutoff = cutoff or options.cutoff or default_cutoff(rate)
    q, qd, qdd, tau = filtered_motion(log.positions, log.efforts, rate, cutoff, options.effort_delay)
    keep = trimmed(len(q), rate, cutoff)
    step = decimation(rate, cutoff, options.decimate)
    rows = np.arange(len(q))[keep][::step]
    if len(rows) * model.dof < 3 * (len(model.base_parameters) + len(kinds) * model.dof):
        raise reg.IdentificationError(f"{path}: the log is too short: {len(rows)} rows after filtering for "
                                      f"{len(model.base_parameters)} base parameters")
    try:
        states = platform_trajectory(model, q[rows], qd[rows], qdd[rows])
        stacked = reg.actuator_regressor(model, states, qd[rows], kinds)
        if "coulomb" in kinds:
            stacked = replace(stacked, mask=reg.moving_rows(qd[rows], options.min_speed))
    except reg.IdentificationError:
        raise
    except PkmDynamicsError as exc:
        raise reg.IdentificationError(f"{path}: the logged actuator positions are not a state of {model.name} "
                                      f"({exc.reason}: {exc}); a log of another robot?") from None
    t = (log.stamp_ns[rows] - log.stamp_ns[0]) * 1e-9
    return LogRows(path, rate, stacked, tau[rows], t), cutoff


def stack(parts):
    """One :class:`reg.Stacked` of several logs' rows (and their efforts)."""
    matrix = np.concatenate([p.stacked.matrix for p in parts])
    cad = np.concatenate([p.stacked.efforts for p in parts])
    masks = None if parts[0].stacked.mask is None else np.concatenate([p.stacked.mask for p in parts])
    return reg.Stacked(matrix, parts[0].stacked.names, cad, masks), np.concatenate([p.efforts for p in parts])


def identify(model, bags, validate=(), options=Options()):
    """:class:`Result` of the training ``bags`` (paths), checked on the ``validate`` logs."""
    if model.base_parameters is None:
        raise reg.IdentificationError(f"{model.name}: identification needs the DynPar 3 model (parameters=3)")
    if not bags:
        raise reg.IdentificationError("no log to identify from (--bag)")
    kinds = friction_kinds(model, options.friction)
    training, cutoff = [], options.cutoff
    for path in bags:
        rows, cutoff = log_rows(model, path, options, kinds, cutoff)
        training.append(rows)
    stacked, efforts = stack(training)
    if options.essential is not None:
        estimate = reg.essential_parameters(stacked, efforts, options.essential)
    else:
        estimate = reg.weighted_least_squares(stacked, efforts)
    validation = [log_rows(model, path, options, kinds, cutoff)[0] for path in validate]
    result = Result(model.name, estimate, training, validation, cutoff)
    if options.consistent:
        result.consistent, result.consistent_status = consistent_solution(model, stacked, efforts, estimate)
    for part in training + validation:
        predicted = reg.predicted_efforts(part.stacked, _final(result))
        mask = part.stacked.mask
        result.residuals[part.path] = (reg.relative_rms(part.efforts, predicted, mask),
                                       reg.relative_rms(part.efforts, part.stacked.efforts, mask))
    return result


def _final(result):
    """The estimate whose values the values file gets (the consistent one when asked for)."""
    if not result.consistent:
        return result.estimate
    est = result.estimate
    values = np.array([result.consistent.get(n, v) for n, v in zip(est.names, est.values)])
    return reg.Estimate(est.names, values, est.sigma, est.actuator_sigma, est.condition, est.dropped)
