"""Running a sweep: the designs of :mod:`pkm_dynamics.sweep.designs` in chunks, in this process or
on a ``dask.distributed`` cluster (the model artifact travels as its verified bytes,
:class:`ModelPackage`, and every worker checks the structure and values hashes of the model it
loads before evaluating). The names of ``designs`` are re-exported here, next to the one entry
point of a sweep, :func:`evaluate_designs`."""

import ctypes
import dataclasses
from dataclasses import dataclass
import functools
import hashlib
import math
import os
from pathlib import Path
import platform
import shutil
import tempfile

import numpy as np

from pkm_dynamics.bags.reader import input_states, read_bag
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.kinematics.trajectory import Trajectory
from pkm_dynamics.loading import load_model
from pkm_dynamics.sweep.designs import (  # noqa: F401 (re-exported)
    _reason, CLUSTER_CHUNK_SIZE, Column, DEFAULT_CHUNK_SIZE, design_model, design_table, energy, evaluate_chunk,
    evaluate_design, INERTIA_KEYS, max_condition, max_position, metric_columns, metric_table, metric_values,
    min_position, parse_column, path_results, PathResults, peak_effort, peak_velocity, per_actuator, prepared_states,
    REASON_CHARS, rms_effort, STANDARD_METRICS, SweepError)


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
        raise SweepError("trajectory: expected a pkm_dynamics.kinematics.trajectory.Trajectory "
                         f"(smooth_trajectory(...) or trajectory_from_bag(...)), got {type(trajectory).__name__}")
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
