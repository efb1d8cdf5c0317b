"""Dimensional synthesis at scale: evaluate many dimensionings of one structure on a task trajectory.

A generated model takes every value at run time (robot-definition.md, "Structure and values"), so
one compiled model serves every design: per design, :meth:`Model.with_values` (and
:meth:`Model.with_payload`) builds the design's model, and one batch call of
:meth:`Model.inverse_dynamics` on the whole trajectory (C evaluator, each state's IK warm-started
from the previous one, the first from the design's home solution, in a fresh ``Data``) gives the
per-state results, from which the metrics are computed.

Design columns (``designs`` is a pandas DataFrame or a dict of equal-length arrays):

- ``<constant>``: a named constant of the definition (``l1``, ``rb``, ...);
- ``platform.mass``, ``platform.com_x|y|z``, ``platform.inertia_xx|yy|zz|xy|xz|yz`` (about the
  CoM, body frame), and the same for the leg links, ``links[i].mass`` ... with ``i`` the 0-based
  index of ``links`` in the definition (the key paths of definition errors);
- ``gravity_x|y|z`` (m/s², frame 0);
- ``payload_mass``, ``payload_com_x|y|z`` (frame P), ``payload_inertia_xx|...|yz`` (about its CoM):
  a rigid payload on the platform (:meth:`Model.with_payload`).

Components that a design does not name keep the model's values. An unknown column is a
:class:`SweepError` naming it. A design that cannot be built or evaluated (home IK fails:
DefinitionError; IKError or SingularityError at a state) is a row with ``feasible = False`` and the
reason (``state k: ...`` for a failure along the path), never an exception.

Metrics: a metric is a function of the per-state results (:class:`PathResults`) that returns a
number, or one number per actuator if decorated with :func:`per_actuator` (columns
``<name>_<actuator>``). :data:`STANDARD_METRICS` gives ``peak_effort``, ``rms_effort``,
``peak_velocity``, ``min_position``, ``max_position`` per actuator, ``energy`` = ∫ Σ|τ_a q̇_a| dt
(trapezoid rule over ``t``) and ``max_condition`` = max over the states of κ₁(J_s^qa) =
‖J‖₁‖J⁻¹‖₁ (the norm of the model's singularity guard; J mixes m and rad for robots with
rotational DOF, so κ depends on those units).

With a ``dask.distributed`` ``client`` the designs go to the workers in chunks; the model artifact
travels as its verified bytes (:class:`ModelPackage`) and every worker checks the structure and
values hashes of the model it loads before evaluating.
"""

from dataclasses import dataclass
import math
import re
from types import SimpleNamespace

import numpy as np

from pkm_dynamics.core.checks import condition_1norm_stack
from pkm_dynamics.core.errors import DefinitionError, PkmDynamicsError

DEFAULT_CHUNK_SIZE = 64
# The largest chunk on a cluster: each task costs the client/scheduler a few ms of CPU (on a 2-core
# machine, CPU the workers lack); measured with bench/bench_sweep.py, 3RRR, 1000 designs, 2 workers:
# guided chunks of 64 shrinking to 16 gave 0.90 M states/s, equal chunks of 125 1.06-1.09 M/s, of
# 250 1.04 M/s (docs/scaling.md).
CLUSTER_CHUNK_SIZE = 128
REASON_CHARS = 300
INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
_INERTIA_INDEX = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
_BODY_COLUMN = re.compile(r"^(platform|links\[(\d+)\])\.(mass|com_([xyz])|inertia_(xx|yy|zz|xy|xz|yz))$")
_VECTOR_COLUMN = re.compile(r"^(gravity|payload)_(mass|([xyz])|com_([xyz])|inertia_(xx|yy|zz|xy|xz|yz))$")


class SweepError(PkmDynamicsError):
    """A sweep cannot run: unknown design column, bad table, metric or trajectory, unreachable cluster."""

    reason = "sweep"


# ---- design columns ---------------------------------------------------------------------------
@dataclass(frozen=True)
class Column:
    """Where one design column goes: ``kind`` constant|body|gravity|payload, with its target."""

    name: str
    kind: str
    body: str = ""          # 'platform' or 'links[i]'
    link: int = -1
    field: str = ""         # 'mass', 'com', 'inertia' (body, payload) or '' (constant, gravity)
    index: object = None    # axis 0..2 or inertia key


def parse_column(model, name):
    """The :class:`Column` of ``name`` for ``model``, or SweepError saying what names exist."""
    if not isinstance(name, str):
        raise SweepError(f"design column {name!r}: column names must be strings")
    if name in model.definition.constants:
        return Column(name, "constant")
    axes = "xyz"
    m = _BODY_COLUMN.match(name)
    if m:
        link = int(m.group(2)) if m.group(2) is not None else -1
        if m.group(2) is not None and link >= len(model.definition.links):
            raise SweepError(f"design column {name!r}: the definition has {len(model.definition.links)} links "
                             f"(links[0] .. links[{len(model.definition.links) - 1}])")
        field = m.group(3).split("_")[0]
        index = axes.index(m.group(4)) if m.group(4) else m.group(5)
        return Column(name, "body", m.group(1), link, field, index)
    m = _VECTOR_COLUMN.match(name)
    if m and m.group(1) == "gravity" and m.group(3):
        return Column(name, "gravity", index=axes.index(m.group(3)))
    if m and m.group(1) == "payload" and not m.group(3):
        field = m.group(2).split("_")[0]
        index = axes.index(m.group(4)) if m.group(4) else m.group(5)
        return Column(name, "payload", field=field, index=index)
    known = ", ".join(model.definition.constants) or "none"
    raise SweepError(f"design column {name!r}: unknown (constants of {model.name}: {known}; or platform.mass, "
                     "platform.com_x, platform.inertia_xx, links[i].mass, gravity_z, payload_mass, payload_com_x, "
                     "payload_inertia_xx, ...)")


def design_table(designs):
    """``designs`` as a pandas DataFrame with a fresh 0..n-1 index (SweepError if unusable)."""
    import pandas as pd   # pandas: only for sweeps

    if isinstance(designs, pd.DataFrame):
        table = designs.reset_index(drop=True)
    elif isinstance(designs, dict):
        lengths = {k: np.size(v) for k, v in designs.items()}
        if len(set(lengths.values())) > 1:
            raise SweepError(f"designs: the arrays have different lengths ({lengths})")
        table = pd.DataFrame({k: np.atleast_1d(v) for k, v in designs.items()})
    else:
        raise SweepError(f"designs: expected a pandas DataFrame or a dict of equal-length arrays, got "
                         f"{type(designs).__name__}")
    for name in table.columns:
        if not (pd.api.types.is_numeric_dtype(table[name]) and not pd.api.types.is_bool_dtype(table[name])):
            raise SweepError(f"design column {name!r}: expected numbers, got dtype {table[name].dtype}")
    reserved = {"feasible", "reason"}
    if reserved & set(table.columns):
        raise SweepError(f"design column {sorted(reserved & set(table.columns))[0]!r}: reserved for the results")
    return table


def _inertia6(matrix):
    return [float(matrix[_INERTIA_INDEX[k]]) for k in INERTIA_KEYS]


def _body_override(body, entries):
    """{mass, com, inertia} of a BodyValues with the named entries replaced."""
    out = {"mass": body.mass, "com": [float(c) for c in body.com], "inertia": _inertia6(body.inertia)}
    for col, value in entries:
        if col.field == "mass":
            out["mass"] = value
        elif col.field == "com":
            out["com"][col.index] = value
        else:
            out["inertia"][INERTIA_KEYS.index(col.index)] = value
    return out


def design_model(base, columns, row, payload_models=None):
    """The Model of one design: ``base`` with the row's values (``columns``: parsed, same order).

    ``payload_models``: a dict reused over the designs of a chunk. When the platform's values do
    not depend on the design (no platform column, literal platform in the definition), the
    payload model ``base.with_payload(...)`` is built once per distinct payload and the design's
    other values go on top: the same values as payload last, with one Model construction less.
    """
    constants, bodies, gravity, payload = {}, {}, None, []
    for col, value in zip(columns, row):
        value = float(value)
        if col.kind == "constant":
            constants[col.name] = value
        elif col.kind == "body":
            bodies.setdefault(col.body, []).append((col, value))
        elif col.kind == "gravity":
            gravity = [float(g) for g in base.values.gravity] if gravity is None else gravity
            gravity[col.index] = value
        else:
            payload.append((col, value))
    links = None
    if any(k != "platform" for k in bodies):
        links = [None] * len(base.values.links)
        for k, entries in bodies.items():
            if k != "platform":
                links[entries[0][0].link] = _body_override(base.values.links[entries[0][0].link], entries)
    platform = _body_override(base.values.platform, bodies["platform"]) if "platform" in bodies else None
    if payload and platform is None and payload_models is not None and _literal_platform(base.definition):
        key = tuple(v for _, v in payload)
        if key not in payload_models:
            payload_models[key] = _with_payload(base, payload)
        return payload_models[key].with_values(constants=constants or None, links=links, gravity=gravity)
    model = base.with_values(constants=constants or None, platform=platform, links=links, gravity=gravity)
    return _with_payload(model, payload) if payload else model


def _with_payload(model, payload):
    p = _body_override(_ZERO_BODY, payload)
    return model.with_payload(p["mass"], com=p["com"], inertia=p["inertia"])


def _literal_platform(definition):
    body = definition.platform
    return all(e.is_literal for e in (body.mass,) + tuple(body.com) + tuple(body.inertia))


_ZERO_BODY = SimpleNamespace(mass=0.0, com=np.zeros(3), inertia=np.zeros((3, 3)))    # payload defaults


# ---- metrics ----------------------------------------------------------------------------------
@dataclass
class PathResults:
    """Per-state results of one design along the trajectory (N states, n actuators)."""

    t: np.ndarray                    # (N,) s
    actuator_names: list
    actuator_types: list             # 'R' (N·m, rad) or 'P' (N, m)
    efforts: np.ndarray              # (N, n)
    positions: np.ndarray            # (N, n)
    velocities: np.ndarray           # (N, n)
    accelerations: np.ndarray        # (N, n)
    platform_wrench: np.ndarray      # (N, dof)
    inverse_jacobian: np.ndarray     # (N, n, n) J_s^qa
    leg_joint_positions: np.ndarray  # (N, legs, joints)
    model: object                    # the design's Model (values, definition)


def per_actuator(fn):
    """Mark a metric as returning one number per actuator (columns ``<name>_<actuator>``)."""
    fn.per_actuator = True
    return fn


@per_actuator
def peak_effort(p):
    return np.max(np.abs(p.efforts), axis=0)


@per_actuator
def rms_effort(p):
    return np.sqrt(np.mean(p.efforts ** 2, axis=0))


@per_actuator
def peak_velocity(p):
    return np.max(np.abs(p.velocities), axis=0)


@per_actuator
def min_position(p):
    return np.min(p.positions, axis=0)


@per_actuator
def max_position(p):
    return np.max(p.positions, axis=0)


def energy(p):
    """∫ Σ_a |τ_a q̇_a| dt (trapezoid rule; 0 for a single state)."""
    power = np.sum(np.abs(p.efforts * p.velocities), axis=1)
    return float(np.sum(0.5 * (power[1:] + power[:-1]) * np.diff(p.t))) if len(p.t) > 1 else 0.0


def max_condition(p):
    """max over the states of κ₁(J_s^qa) = ‖J‖₁ ‖J⁻¹‖₁."""
    j = np.asarray(p.inverse_jacobian, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = condition_1norm_stack(j)
    return float(np.max(kappa)) if np.all(np.isfinite(kappa)) else math.inf


STANDARD_METRICS = {f.__name__: f for f in (peak_effort, rms_effort, peak_velocity, min_position, max_position,
                                            energy, max_condition)}


def metric_table(metrics):
    """{name: fn} of ``metrics`` (None: the standard set; a dict, or a list of functions by __name__)."""
    if metrics is None:
        return dict(STANDARD_METRICS)
    if isinstance(metrics, dict):
        table = dict(metrics)
    else:
        try:
            table = {getattr(f, "__name__", repr(f)): f for f in metrics}
        except TypeError:
            raise SweepError(f"metrics: expected a dict of name -> function or a list of functions, got "
                             f"{type(metrics).__name__}") from None
    for name, fn in table.items():
        if not callable(fn) or not isinstance(name, str) or name in ("feasible", "reason"):
            raise SweepError(f"metric {name!r}: expected a function of the per-state results under a new name")
    return table


def metric_columns(metrics, actuator_names):
    cols = []
    for name, fn in metrics.items():
        cols += [f"{name}_{a}" for a in actuator_names] if getattr(fn, "per_actuator", False) else [name]
    return cols


def metric_values(metrics, path):
    out = []
    n = len(path.actuator_names)
    for name, fn in metrics.items():
        value = np.asarray(fn(path), dtype=float)
        shape = (n,) if getattr(fn, "per_actuator", False) else ()
        if value.shape != shape:
            raise SweepError(f"metric {name!r} returned shape {value.shape}, expected {shape} "
                             f"({'per actuator' if shape else 'one number'})")
        out += value.ravel().tolist()       # floats (a list of NumPy scalars costs 1 µs each)
    return out


# ---- evaluation of one chunk (runs in the caller or on a worker) ------------------------------
def _reason(exc):
    text = "; ".join(exc.problems) if isinstance(exc, DefinitionError) else str(exc)
    text = f"{exc.reason}: {' '.join(text.split())}"
    return text if len(text) <= REASON_CHARS else text[:REASON_CHARS - 3] + "..."


def path_results(model, trajectory, r):
    """The PathResults of a batch result. The (N, n) arrays are copied column-major: a reduction over
    the states (axis 0, what a metric does) then runs along contiguous memory, about 5x faster for
    n = 3 than on the row-major views of the batch result (and summed pairwise)."""
    f = np.asfortranarray
    return PathResults(t=np.asarray(trajectory.t, dtype=float), actuator_names=model.actuator_names,
                       actuator_types=model.actuator_types, efforts=f(r.actuator_efforts),
                       positions=f(r.actuator_positions), velocities=f(r.actuator_velocities),
                       accelerations=r.actuator_accelerations, platform_wrench=r.platform_wrench,
                       inverse_jacobian=np.ascontiguousarray(r.inverse_jacobian),
                       leg_joint_positions=r.leg_joint_positions, model=model)


def prepared_states(base, trajectory):
    """The trajectory checked and converted once for every design of ``base``'s structure
    (Model.prepare_batch), or None if that fails: each design then makes the plain batch call,
    which fails in the same way, after the design's own checks, as without preparation."""
    try:
        return base.prepare_batch(*trajectory.arrays())
    except PkmDynamicsError:
        return None


def evaluate_design(base, columns, row, trajectory, metrics, payload_models=None, states=None):
    """(feasible, reason, metric values or None) of one design. ``states``: prepared_states(base,
    trajectory) (None: the plain batch call on the trajectory; the same results)."""
    try:
        model = design_model(base, columns, row, payload_models)
        data = model.create_data()
        r = (model.inverse_dynamics(*trajectory.arrays(), data=data) if states is None
             else model.inverse_dynamics_prepared(states, data))
    except PkmDynamicsError as exc:
        return False, _reason(exc), None
    if not (np.all(np.isfinite(r.actuator_efforts)) and np.all(np.isfinite(r.inverse_jacobian))):
        return False, "non_finite: the model gave a non-finite effort or Jacobian", None
    return True, "", metric_values(metrics, path_results(model, trajectory, r))


def evaluate_chunk(base, table, trajectory, metrics):
    """The result rows (DataFrame) of the designs in ``table`` (a DataFrame slice)."""
    import pandas as pd   # pandas: only for sweeps

    columns = [parse_column(base, c) for c in table.columns]
    names = metric_columns(metrics, base.actuator_names)
    feasible, reasons, values = [], [], []
    nan_row = [math.nan] * len(names)
    payload_models = {}
    states = prepared_states(base, trajectory) if len(table) else None
    for row in zip(*(table[c].to_numpy() for c in table.columns)):      # (itertuples: 10x slower)
        ok, why, vals = evaluate_design(base, columns, row, trajectory, metrics, payload_models, states)
        feasible.append(ok)
        reasons.append(why)
        values.append(vals if ok else nan_row)
    out = {c: table[c].to_numpy() for c in table.columns}      # one DataFrame of whole columns: no inserts
    out["feasible"] = np.array(feasible, dtype=bool)
    out["reason"] = pd.array(reasons, dtype=object)
    out.update(zip(names, np.array(values, dtype=float).reshape(len(table), len(names)).T))
    return pd.DataFrame(out, index=table.index)


# ---- the model on a worker ----------------------------------------------------------------------
