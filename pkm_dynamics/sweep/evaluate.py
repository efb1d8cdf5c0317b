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

import dataclasses
import functools
import hashlib
import math
import os
import re
import tempfile
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from pkm_dynamics.core.checks import condition_1norm_stack
from pkm_dynamics.core.errors import DefinitionError, PkmDynamicsError
from pkm_dynamics.kinematics.trajectory import Trajectory
from pkm_dynamics.bags.reader import input_states, read_bag
import ctypes
import platform
import shutil
from pkm_dynamics.loading import load_model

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
@dataclass(frozen=True)
class ModelPackage:
    """Everything a worker needs to load the same model: definition text, artifact files, hashes."""

    robot: str
    definition_text: bytes
    folder: str                     # artifact folder name (<robot>-<structure hash>[-dynparN])
    files: tuple                    # ((file name, bytes), ...)
    structure_sha256: str
    values_sha256: str
    overrides: dict                 # with_values keywords giving the model's values ({} for the definition's)
    options: dict                   # load_model options: parameters, max_condition, backend

    @property
    def digest(self):
        h = hashlib.sha256(self.definition_text)
        for name, data in self.files:
            h.update(name.encode() + b"\0" + hashlib.sha256(data).digest())
        h.update(self.values_sha256.encode())
        return h.hexdigest()


def package_model(model):
    """A :class:`ModelPackage` of ``model`` (its artifact files are checked against model.json)."""
    info = model.info
    if info.get("folded_values"):
        raise SweepError(f"{model.name}: a model with folded values (--fold-values) cannot take other values; "
                         "sweep the regular model")
    try:
        definition_text = Path(model.definition.source).read_bytes()
    except OSError:
        raise SweepError(f"{model.name}: the definition file {model.definition.source!r} is not readable; a "
                         "sweep on workers needs the definition loaded from a file") from None
    folder = Path(model.model_path)
    names = ["model.json", info["module"]]
    lib = info.get("c_library") or {}
    if lib.get("available"):
        names += [lib["file"], lib["source"]]
    files = tuple((n, (folder / n).read_bytes()) for n in names)
    data = dict(files)
    if hashlib.sha256(data[info["module"]]).hexdigest() != info["module_sha256"] or (
            lib.get("available") and hashlib.sha256(data[lib["file"]]).hexdigest() != lib["sha256"]):
        raise SweepError(f"{folder}: the artifact does not match its model.json checksums; regenerate it")
    overrides = {}
    if model.values_sha256 != model.definition.values().sha256():
        v = model.values
        overrides = {"constants": dict(v.constants), "platform": v.platform, "links": list(v.links),
                     "gravity": [float(g) for g in v.gravity]}
    options = {"parameters": info.get("parameter_form", 2), "max_condition": model.max_condition,
               "backend": model.backend}     # the same evaluator on every worker: identical numbers
    return ModelPackage(model.name, definition_text, folder.name, files, model.structure_sha256,
                        model.values_sha256, overrides, options)


_WORKER_MODELS = {}


def _install(package, root):
    """Write the package into ``root/<digest>/`` (temporary folder + rename: never half a model)."""
    final = root / package.digest[:24]
    if not final.is_dir():
        root.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=".tmp-", dir=root))
        (tmp / package.folder).mkdir()
        for name, data in package.files:
            (tmp / package.folder / name).write_bytes(data)
        (tmp / f"{package.robot}.yaml").write_bytes(package.definition_text)
        try:
            os.rename(tmp, final)
        except OSError:                  # another process installed it first
            shutil.rmtree(tmp, ignore_errors=True)
    for name, data in package.files:     # never run bytes that are not the ones sent
        if hashlib.sha256((final / package.folder / name).read_bytes()).digest() != hashlib.sha256(data).digest():
            raise SweepError(f"{final}: installed model file {name} differs from the one sent")
    return final


def package_model_load(package):
    """The base Model of ``package`` in this process (installed and loaded once per process)."""
    key = package.digest
    if key not in _WORKER_MODELS:
        root = Path(tempfile.gettempdir()) / f"pkm_dynamics_sweep-{os.getuid() if hasattr(os, 'getuid') else 0}"
        final = _install(package, root)
        model = load_model(final / f"{package.robot}.yaml", model_dir=final, generate=False, **package.options)
        if package.overrides:
            model = model.with_values(**package.overrides)
        if model.structure_sha256 != package.structure_sha256 or model.values_sha256 != package.values_sha256:
            raise SweepError(f"worker model {package.robot}: structure/values hash {model.structure_sha256[:16]}/"
                             f"{model.values_sha256[:16]} differs from the client's {package.structure_sha256[:16]}/"
                             f"{package.values_sha256[:16]}")
        _WORKER_MODELS[key] = model
    return _WORKER_MODELS[key]


# glibc's mallopt parameters (malloc.h)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
WORKER_HEAP_THRESHOLD = 16 << 20


@functools.cache
def keep_heap_memory():
    """Let glibc's heap keep freed memory up to WORKER_HEAP_THRESHOLD in this process (once).

    Why: a Dask Nanny starts its workers with ``MALLOC_TRIM_THRESHOLD_=65536`` (its
    ``pre-spawn-environ``), and setting any such variable also switches off glibc's dynamic mmap
    threshold. Every array of 128 KB or more of a design's batch call is then a fresh mmap and
    every freed 64 KB goes back to the kernel: 80 minor page faults per 3RRR design of 1001
    states (a plain process: 236 for 1000 designs), about 10 % of the worker's CPU
    (bench/sweep_scaling_probe.py, docs/scaling.md). With both thresholds at 16 MiB, each design
    reuses the heap it freed. A no-op where the C library is not glibc (no ``mallopt``).
    Returns True if applied; runs once per process (cached)."""

    if platform.libc_ver()[0] != "glibc":
        return False
    libc = ctypes.CDLL(None)
    return all(libc.mallopt(param, WORKER_HEAP_THRESHOLD) == 1 for param in (_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD))


def evaluate_chunk_remote(package, table, trajectory, metrics):
    """:func:`evaluate_chunk` on a worker: the model comes from the package (hash-checked); the
    worker's heap keeps its freed memory (:func:`keep_heap_memory`)."""
    keep_heap_memory()
    return evaluate_chunk(package_model_load(package), table, _owned_arrays(trajectory), metrics)


def _owned_arrays(trajectory):
    """The trajectory with its own aligned arrays (deserialised arrays may view unaligned frames)."""
    return dataclasses.replace(trajectory, **{f.name: np.array(getattr(trajectory, f.name), dtype=float)
                                              for f in dataclasses.fields(trajectory)})


# ---- driver -------------------------------------------------------------------------------------
def check_trajectory(trajectory):
    if not isinstance(trajectory, Trajectory):
        raise SweepError(f"trajectory: expected a pkm_dynamics.kinematics.trajectory.Trajectory (smooth_trajectory(...) or "
                         f"trajectory_from_bag(...)), got {type(trajectory).__name__}")
    t = np.asarray(trajectory.t, dtype=float)
    if len(t) < 1 or not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise SweepError("trajectory: t must be finite and non-decreasing with at least one state")
    return trajectory


def chunk_slices(n, chunk_size):
    if chunk_size is None:
        chunk_size = DEFAULT_CHUNK_SIZE
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise SweepError(f"chunk_size must be a positive integer, got {chunk_size!r}")
    return [slice(i, min(i + int(chunk_size), n)) for i in range(0, n, int(chunk_size))]


def cluster_slices(n, workers, largest=CLUSTER_CHUNK_SIZE):
    """Equal chunks of at most ``largest`` designs, a multiple of ``workers`` of them, so that the
    workers finish together. A task costs the client and scheduler a few ms of CPU (on 2 cores, CPU
    the workers lack), so there are as few as that allows (measured: shorter chunks towards the end,
    to balance the finish, cost more in tasks than they saved; docs/scaling.md)."""
    if n == 0:
        return []
    count = min(n, workers * max(1, math.ceil(n / (workers * largest))))
    base, extra = divmod(n, count)          # sizes differ by at most one design
    bounds = np.cumsum([0] + [base + (i < extra) for i in range(count)])
    return [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]


def run_chunks(model, table, slices, trajectory, metrics, client=None, progress=True, on_chunk=None):
    """Evaluate ``table[s]`` for each slice; {slice index: result DataFrame}. ``on_chunk(i, df)``
    is called as each chunk finishes (in completion order)."""
    from tqdm import tqdm   # tqdm: only for a sweep's progress bar

    results = {}
    bar = tqdm(total=sum(s.stop - s.start for s in slices.values()), unit="design", disable=not progress,
               dynamic_ncols=True, leave=False)
    try:
        if client is None:
            for i, s in slices.items():
                results[i] = evaluate_chunk(model, table.iloc[s], trajectory, metrics)
                _done(results, i, on_chunk, bar)
        else:
            _run_on_cluster(client, model, table, slices, trajectory, metrics, results, on_chunk, bar)
    finally:
        bar.close()
    return results


def _done(results, i, on_chunk, bar):
    if on_chunk is not None:
        on_chunk(i, results[i])
    bar.update(len(results[i]))


def _run_on_cluster(client, model, table, slices, trajectory, metrics, results, on_chunk, bar):
    from distributed import as_completed   # Dask: only for sweeps on a cluster

    package, traj = client.scatter([package_model(model), trajectory], broadcast=True, hash=False)   # own keys per run
    token = hashlib.sha256(os.urandom(16)).hexdigest()[:12]
    futures = {client.submit(evaluate_chunk_remote, package, table.iloc[s], traj, metrics,
                             key=f"pkm-sweep-{token}-{i}", retries=3, pure=False): i for i, s in slices.items()}
    try:
        for fut in as_completed(list(futures)):
            i = futures[fut]
            results[i] = _chunk_result(fut)
            _done(results, i, on_chunk, bar)
    finally:        # an error or an interrupt leaves no work behind on the cluster
        client.cancel([f for f in futures if not f.done()])


def _chunk_result(future):
    try:
        return future.result()
    except PkmDynamicsError:
        raise
    except Exception as exc:  # noqa: BLE001 - a worker-side failure becomes one line
        raise SweepError(f"a chunk failed on the cluster ({type(exc).__name__}: {' '.join(str(exc).split())[:200]})") \
            from None


def evaluate_designs(model, designs, trajectory, metrics=None, client=None, chunk_size=None, progress=True):
    """One result row per design (module docstring): the design columns, ``feasible``, ``reason``
    and the metric columns. ``client``: a ``dask.distributed.Client`` (None: in this process).
    ``chunk_size``: designs per task (default: 64; with a client :func:`cluster_slices`: equal
    chunks of at most 128, a multiple of the worker count)."""
    import pandas as pd   # pandas: only for sweeps

    table = design_table(designs)
    for c in table.columns:
        parse_column(model, c)
    metrics = metric_table(metrics)
    check_trajectory(trajectory)
    if chunk_size is None and client is not None:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        slices = dict(enumerate(cluster_slices(len(table), workers)))
    else:
        slices = dict(enumerate(chunk_slices(len(table), chunk_size)))
    results = run_chunks(model, table, slices, trajectory, metrics, client, progress)
    if not results:
        empty = evaluate_chunk(model, table.iloc[0:0], trajectory, metrics)
        return empty.reset_index(drop=True)
    return pd.concat([results[i] for i in sorted(results)], ignore_index=True)


def trajectory_from_bag(path):
    """The platform inputs of an MCAP log as a :class:`Trajectory` (t from the stamps, first = 0)."""
    series = input_states(read_bag(path))
    if len(series) == 0:
        raise SweepError(f"{path}: no platform states")
    t = (series.stamp_ns - series.stamp_ns[0]) * 1e-9
    return Trajectory(t=t, position=series.position, quaternion=series.quaternion,
                      linear_velocity=series.linear_velocity, angular_velocity=series.angular_velocity,
                      linear_acceleration=series.linear_acceleration,
                      angular_acceleration=series.angular_acceleration)
