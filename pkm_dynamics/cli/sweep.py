"""CLI commands ``sweep`` and ``sweep-plot`` (registered by cli.py).

    pkm-dynamics sweep ROBOT [--grid NAME=START:STOP:COUNT ...] [--random N --seed S --range NAME=LO:HI ...]
                       [--trajectory builtin|BAG.mcap] [--workers N | --scheduler ADDRESS] --out results.parquet|.csv
    pkm-dynamics sweep-plot results.parquet --x l1 --y l2 --color peak_effort_leg1_q1 --out map.png

Designs: the full factorial of the ``--grid`` columns (``COUNT`` values from ``START`` to ``STOP``
inclusive), and ``--random N`` rows uniform in the ``--range`` boxes (seeded by ``--seed``); given
both, every random row is combined with every grid point. Column names: pkm_dynamics.sweep.evaluate.

Resumable: chunk results are written atomically (temporary file + rename), each with the SHA-256
of its bytes (an edited chunk is recomputed), into the folder ``<out>.chunks-<key>/`` next to
``--out``, ``key`` a hash of the designs, the trajectory, the chunk size, the metrics and the
model's structure, values and evaluator; a rerun with the same arguments skips the chunks already
there, so a kill -9 loses at most the chunks in flight. The output file is assembled from the
chunks at the end (also atomically).

Bad ranges, unknown names, an unreadable trajectory and a scheduler that does not answer give exit
2 and one line (SweepError).
"""

import asyncio
import hashlib
import io
import json
import logging
import math
import os
from pathlib import Path
import socket
import sys
import time

import numpy as np

from pkm_dynamics.core.optional import require
from pkm_dynamics.core.version import __version__
from pkm_dynamics.kinematics.trajectory import smooth_trajectory
from pkm_dynamics.loading import load_model
from pkm_dynamics.sweep.evaluate import SweepError

SWEEP_FORMAT = 1
SCHEDULER_TIMEOUT_S = 5
MAX_DESIGNS = 10_000_000


def add_commands(subparsers, commands):
    s = subparsers.add_parser("sweep", help="evaluate many dimensionings of a robot on a trajectory "
                                            "(resumable, serial or on a Dask cluster)")
    s.add_argument("robot", help="robot name in config/robots or a definition YAML path")
    s.add_argument("--model-dir", help="folder of precompiled models")
    s.add_argument("--parameters", type=int, choices=(1, 2, 3), default=2, help="dynamics parameter form")
    s.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:COUNT",
                   help="a grid column (repeatable; full factorial)")
    s.add_argument("--random", type=int, metavar="N", help="N random designs in the --range boxes")
    s.add_argument("--seed", type=int, default=0, help="seed of --random (default 0)")
    s.add_argument("--range", action="append", default=[], metavar="NAME=LO:HI", help="a random column (repeatable)")
    s.add_argument("--trajectory", default="builtin", help="'builtin' (smooth motion around home) or an MCAP log")
    s.add_argument("--duration", type=float, default=2.0, help="s, builtin trajectory (default 2)")
    s.add_argument("--rate", type=float, default=500.0, help="Hz, builtin trajectory (default 500)")
    s.add_argument("--amplitude-scale", type=float, default=1.0,
                   help="builtin trajectory amplitude (1: 2 cm and 5 deg per free coordinate)")
    where = s.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, help="local Dask worker processes (default: CPU count; 1 = serial)")
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://host:8786")
    s.add_argument("--chunk-size", type=int, default=64, help="designs per chunk (default 64)")
    s.add_argument("--out", required=True, help="results file (.parquet or .csv)")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    commands["sweep"] = cmd_sweep

    p = subparsers.add_parser("sweep-plot", help="heat map (grid) or scatter of a sweep result, infeasible marked")
    p.add_argument("results", help="a sweep result (.parquet or .csv)")
    p.add_argument("--x", required=True, help="design column on the x axis")
    p.add_argument("--y", required=True, help="design column on the y axis")
    p.add_argument("--color", required=True, help="result column for the colour (e.g. peak_effort_leg1_q1)")
    p.add_argument("--out", required=True, help="PNG file to write")
    p.add_argument("--title", help="figure title")
    commands["sweep-plot"] = cmd_sweep_plot


# ---- designs from the arguments ------------------------------------------------------------------
def _split(spec, option, parts):
    name, sep, rest = spec.partition("=")
    fields = rest.split(":")
    if not sep or not name or len(fields) != parts:
        form = "NAME=START:STOP:COUNT" if parts == 3 else "NAME=LO:HI"
        raise SweepError(f"{option} {spec!r}: expected {form}")
    try:
        numbers = [float(f) for f in fields[:2]]
    except ValueError:
        raise SweepError(f"{option} {spec!r}: bounds must be numbers") from None
    if not all(math.isfinite(x) for x in numbers):
        raise SweepError(f"{option} {spec!r}: bounds must be finite")
    return name.strip(), numbers, fields[2:]


def grid_columns(specs):
    """[(name, values)] of the --grid options."""
    out = []
    for spec in specs:
        name, (start, stop), (count,) = _split(spec, "--grid", 3)
        try:
            n = int(count)
        except ValueError:
            raise SweepError(f"--grid {spec!r}: COUNT must be an integer >= 1") from None
        if n < 1 or (n == 1 and start != stop) or n > MAX_DESIGNS:
            raise SweepError(f"--grid {spec!r}: COUNT must be >= 1 (1 only with START = STOP) and at most "
                             f"{MAX_DESIGNS}")
        out.append((name, np.linspace(start, stop, n)))
    return out


def range_columns(specs):
    out = []
    for spec in specs:
        name, (lo, hi), _ = _split(spec, "--range", 2)
        if not lo < hi:
            raise SweepError(f"--range {spec!r}: LO must be < HI")
        out.append((name, lo, hi))
    return out


def designs_from_args(args):
    """The design table (DataFrame) the arguments describe."""
    import pandas as pd   # pandas: only for sweeps

    grid, ranges = grid_columns(args.grid), range_columns(args.range)
    if args.random is not None and (args.random < 1 or not ranges):
        raise SweepError("--random N needs N >= 1 and at least one --range NAME=LO:HI")
    if args.seed < 0:
        raise SweepError(f"--seed must be >= 0, got {args.seed}")
    if ranges and args.random is None:
        raise SweepError("--range needs --random N (the number of random designs)")
    if not grid and not ranges:
        raise SweepError("no designs: give --grid NAME=START:STOP:COUNT and/or --random N with --range NAME=LO:HI")
    names = [g[0] for g in grid] + [r[0] for r in ranges]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise SweepError(f"design column {dup[0]!r} is given more than once")
    n_grid = int(np.prod([len(v) for _, v in grid])) if grid else 1
    n_random = args.random or 1
    if n_grid * n_random > MAX_DESIGNS:
        raise SweepError(f"{n_grid * n_random} designs: at most {MAX_DESIGNS} per sweep")
    cols = {}
    if grid:
        mesh = np.meshgrid(*[v for _, v in grid], indexing="ij")
        cols.update({name: np.repeat(m.ravel(), n_random) for (name, _), m in zip(grid, mesh)})
    rng = np.random.default_rng(args.seed)
    for name, lo, hi in ranges:
        cols[name] = np.tile(rng.uniform(lo, hi, n_random), n_grid)
    return pd.DataFrame(cols)


def load_trajectory(args, model):
    from pkm_dynamics.sweep.evaluate import trajectory_from_bag   # pandas/Dask: only for sweeps

    if args.trajectory == "builtin":
        try:
            return smooth_trajectory(model.definition, model.values, duration=args.duration, rate=args.rate,
                                     amplitude_scale=args.amplitude_scale)
        except ValueError as exc:
            raise SweepError(f"--trajectory builtin: {exc}") from None
    if not args.trajectory.endswith(".mcap"):
        raise SweepError(f"--trajectory {args.trajectory!r}: expected 'builtin' or an .mcap log")
    return trajectory_from_bag(args.trajectory)


# ---- the chunk store ------------------------------------------------------------------------------
def sweep_key(model, table, trajectory, chunk_size, metric_names):
    """Hash of everything the chunk results depend on."""
    h = hashlib.sha256()

    head = {"format": SWEEP_FORMAT, "version": __version__, "module": model.info.get("module_sha256"),
            "structure": model.structure_sha256, "values": model.values_sha256,
            "form": model.info.get("parameter_form", 2), "backend": model.backend, "chunk_size": chunk_size,
            "max_condition": model.max_condition, "metrics": metric_names, "columns": list(table.columns)}
    h.update(json.dumps(head, sort_keys=True).encode())
    h.update(np.ascontiguousarray(table.to_numpy(dtype=float)).tobytes())
    for a in (trajectory.t,) + tuple(trajectory.arrays()):
        h.update(np.ascontiguousarray(a, dtype=float).tobytes())
    return h.hexdigest()


class ChunkStore:
    """Chunk files ``chunk-<i>.parquet`` in one folder, each written atomically, each with the
    SHA-256 of its bytes in ``chunk-<i>.sha256`` (written after it): a chunk whose results were
    edited, or whose checksum is missing (killed between the two writes), is recomputed."""

    def __init__(self, out, key):
        self.folder = out.parent / f"{out.name}.chunks-{key[:16]}"

    def path(self, i):
        return self.folder / f"chunk-{i:06d}.parquet"

    def checksum_path(self, i):
        return self.path(i).with_suffix(".sha256")

    def load(self, i, expected):
        """The stored chunk ``i`` if its bytes match its checksum and it holds exactly the designs
        ``expected``; otherwise None (recomputed)."""
        import pandas as pd   # pandas: only for sweeps

        try:
            data = self.path(i).read_bytes()
            if hashlib.sha256(data).hexdigest() != self.checksum_path(i).read_text(encoding="ascii").strip():
                return None
            df = pd.read_parquet(io.BytesIO(data))
        except Exception:  # noqa: BLE001 - a missing, unreadable or edited chunk is recomputed
            return None
        cols = list(expected.columns)
        if len(df) != len(expected) or list(df.columns[:len(cols)]) != cols or not np.array_equal(
                df[cols].to_numpy(dtype=float), expected.to_numpy(dtype=float), equal_nan=True):
            return None
        return df

    def save(self, i, df):
        buf = io.BytesIO()
        df.to_parquet(buf, index=False)
        data = buf.getvalue()
        self.folder.mkdir(parents=True, exist_ok=True)
        _atomic_write(self.path(i), lambda p: p.write_bytes(data))
        _atomic_write(self.checksum_path(i), lambda p: p.write_text(hashlib.sha256(data).hexdigest() + "\n",
                                                                    encoding="ascii"))


def _atomic_write(path, write):
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


# ---- the cluster ----------------------------------------------------------------------------------
def open_client(workers, scheduler):
    """(client, cluster) for the options: (None, None) = serial."""
    logging.getLogger("distributed").setLevel(logging.ERROR)
    if scheduler is not None:
        require("distributed")
        from distributed import Client   # Dask: only for sweeps on a cluster

        if "://" not in scheduler:
            raise SweepError(f"--scheduler {scheduler!r}: expected an address like tcp://host:8786")
        try:
            check_scheduler(scheduler)
            return Client(scheduler, timeout=f"{SCHEDULER_TIMEOUT_S}s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise _no_scheduler(scheduler, exc) from None
    workers = (os.cpu_count() or 1) if workers is None else workers
    if workers <= 1:
        return None, None
    require("distributed")
    import dask   # Dask: only for sweeps on a cluster
    from distributed import Client, LocalCluster   # Dask: only for sweeps on a cluster

    # no sampling profiler in the workers (a stack sample every 10 ms, holding the GIL of the evaluation)
    with dask.config.set({"distributed.worker.profile.enabled": False}):
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                               host="127.0.0.1", silence_logs=logging.ERROR)     # this machine only: loopback
    return Client(cluster), cluster


def _no_scheduler(scheduler, exc):
    return SweepError(f"--scheduler {scheduler}: no Dask scheduler answers within {SCHEDULER_TIMEOUT_S} s "
                      f"({type(exc).__name__}: {' '.join(str(exc).split())[:160]})")


def check_scheduler(address):
    """Raise SweepError unless a Dask scheduler completes the handshake and names itself one within
    SCHEDULER_TIMEOUT_S. Why a probe of its own: the Client bounds only the TCP connect, so a peer that
    accepts and stays silent blocks it, and one that answers other bytes (HTTP) has them read as
    frame lengths (a MemoryError from an exabyte allocation)."""
    from distributed import Security   # Dask: only for sweeps on a cluster
    from distributed.comm import connect, get_address_host_port   # Dask: only for sweeps on a cluster

    deadline = time.monotonic() + SCHEDULER_TIMEOUT_S

    async def identity():
        comm = await connect(address, timeout=max(0.1, deadline - time.monotonic()),
                             **Security().get_connection_args("client"))
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    try:
        try:      # a refused port fails at once (Dask's connect retries it until the timeout)
            socket.create_connection(get_address_host_port(address), timeout=SCHEDULER_TIMEOUT_S).close()
        except ValueError:     # an address without host and port (inproc://): Dask's connect decides
            pass
        reply = asyncio.run(asyncio.wait_for(identity(), max(0.1, deadline - time.monotonic())))
    except Exception as exc:  # noqa: BLE001 - whatever the peer sends is one line, never a traceback
        if isinstance(exc, MemoryError):        # frame lengths read from bytes of another protocol
            exc = MemoryError("the peer's bytes are not the Dask protocol")
        elif isinstance(exc, TimeoutError) and not str(exc):
            exc = TimeoutError("no Dask handshake from the peer")
        raise _no_scheduler(address, exc) from None
    kind = reply.get("type") if isinstance(reply, dict) else None
    if kind != "Scheduler":
        what = f"a {kind[:40]}" if isinstance(kind, str) else "not a scheduler"
        raise SweepError(f"--scheduler {address}: the peer answers the Dask protocol but is {what} "
                         "(expected the scheduler's address)")


def close_client(client, cluster):
    if client is not None:
        client.close()
    if cluster is not None:
        cluster.close()


# ---- commands -------------------------------------------------------------------------------------
def cmd_sweep(args):
    import pandas as pd   # pandas: only for sweeps

    from pkm_dynamics.sweep.evaluate import (chunk_slices, metric_columns, metric_table,   # pandas/Dask: sweeps only
                                             parse_column, run_chunks)

    out = Path(args.out)
    if out.suffix not in (".parquet", ".csv"):
        raise SweepError(f"--out {args.out}: expected a .parquet or .csv file")
    if args.workers is not None and args.workers < 1:
        raise SweepError(f"--workers must be >= 1, got {args.workers}")
    model = load_model(args.robot, model_dir=args.model_dir, parameters=args.parameters)
    table = designs_from_args(args)
    for name in table.columns:
        parse_column(model, name)
    trajectory = load_trajectory(args, model)
    metrics = metric_table(None)
    slices = dict(enumerate(chunk_slices(len(table), args.chunk_size)))
    store = ChunkStore(out, sweep_key(model, table, trajectory, args.chunk_size,
                                      metric_columns(metrics, model.actuator_names)))
    done = {i: df for i, s in slices.items() if (df := store.load(i, table.iloc[s])) is not None}
    pending = {i: s for i, s in slices.items() if i not in done}
    n_pending = sum(s.stop - s.start for s in pending.values())
    client, cluster = open_client(args.workers, args.scheduler) if pending else (None, None)
    sys.stderr.write(f"sweep {model.name}: {len(table)} designs x {len(trajectory)} states in {len(slices)} chunks, "
                     f"{len(done)} already done ({store.folder})\n")
    t0 = time.perf_counter()
    if pending:
        try:
            done.update(run_chunks(model, table, pending, trajectory, metrics, client=client,
                                   progress=not args.no_progress, on_chunk=store.save))
        finally:
            close_client(client, cluster)
    elapsed = time.perf_counter() - t0
    result = pd.concat([done[i] for i in sorted(done)], ignore_index=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    _atomic_write(out, (lambda p: result.to_csv(p, index=False)) if out.suffix == ".csv"
                  else (lambda p: result.to_parquet(p, index=False)))
    rate = f" ({n_pending * len(trajectory) / elapsed:,.0f} state evaluations/s)" if n_pending and elapsed > 0 else ""
    print(f"{len(result)} designs ({int(result['feasible'].sum())} feasible), {n_pending} evaluated in "
          f"{elapsed:.1f} s{rate} -> {out}")
    return 0


def read_results(path):
    import pandas as pd   # pandas: only for sweeps

    path = Path(path)
    try:
        if path.suffix == ".csv":
            return pd.read_csv(path)
        if path.suffix == ".parquet":
            return pd.read_parquet(path)
    except FileNotFoundError:
        raise SweepError(f"{path}: no such file") from None
    except Exception as exc:  # noqa: BLE001 - a damaged file is one line, never its contents
        raise SweepError(f"{path}: not a readable sweep result ({type(exc).__name__})") from None
    raise SweepError(f"{path}: expected a .parquet or .csv sweep result")


def cmd_sweep_plot(args):
    s = plot_sweep(read_results(args.results), args.x, args.y, args.color, args.out, title=args.title)
    print(f"{s['kind']} of {s['designs']} designs ({s['infeasible']} infeasible marked) -> {args.out}")
    return 0


def _is_grid(xs, ys):
    pairs = set(zip(xs, ys))
    return len(set(xs)) > 1 and len(set(ys)) > 1 and len(pairs) == len(set(xs)) * len(set(ys))


def _edges(values):
    v = np.asarray(values, dtype=float)
    mid = (v[1:] + v[:-1]) / 2
    return np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])


def plot_sweep(results, x, y, color, out, title=None, dpi=110, mark=None):
    """Heat map (x, y on a full grid; a cell shows the smallest ``color`` of its feasible designs over
    the other columns) or scatter; infeasible designs (cells) marked with grey crosses. ``mark``:
    an (x, y, label) point to highlight (e.g. an optimum)."""
    import matplotlib   # matplotlib: only when a picture is drawn

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt   # matplotlib: only when a picture is drawn

    missing = [c for c in (x, y, color, "feasible") if c not in results.columns]
    if missing:
        columns = ", ".join(map(str, results.columns))[:300]
        raise SweepError(f"column {missing[0]!r} is not in the results (columns: {columns})")
    for option, column in (("--x", x), ("--y", y), ("--color", color)):
        if not _numeric(results[column]):
            numeric = [str(c) for c in results.columns if _numeric(results[c])]
            raise SweepError(f"{option} {column!r}: not a number column (a {results[column].dtype} column); "
                             f"number columns: {', '.join(numeric)[:300]}")
    feasible = results["feasible"].astype(bool).to_numpy()
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    if _is_grid(results[x].to_numpy(), results[y].to_numpy()):
        kind = "heat map"
        best = results[feasible].groupby([y, x])[color].min()
        xs, ys = np.unique(results[x].to_numpy()), np.unique(results[y].to_numpy())
        grid = best.reindex(pd_index(ys, xs, y, x)).to_numpy().reshape(len(ys), len(xs))
        mesh = ax.pcolormesh(_edges(xs), _edges(ys), np.ma.masked_invalid(grid), shading="flat", cmap="viridis")
        bad_y, bad_x = np.nonzero(~np.isfinite(grid))
        ax.scatter(xs[bad_x], ys[bad_y], marker="x", color="0.5", label="infeasible")
    else:
        kind = "scatter"
        mesh = ax.scatter(results[x][feasible], results[y][feasible], c=results[color][feasible], s=14, cmap="viridis")
        ax.scatter(results[x][~feasible], results[y][~feasible], marker="x", color="0.5", s=14, label="infeasible")
    if mark is not None:
        ax.scatter([mark[0]], [mark[1]], marker="*", s=160, color="red", edgecolor="white", label=mark[2], zorder=3)
    fig.colorbar(mesh, ax=ax, label=color)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    if (~feasible).any() or mark is not None:
        ax.legend(loc="upper right", fontsize="small")
    ax.set_title(title or f"{color} ({int(feasible.sum())} of {len(results)} designs feasible)", fontsize="medium")
    fig.tight_layout()
    try:
        fig.savefig(out, dpi=dpi)
    finally:
        plt.close(fig)
    return {"kind": kind, "designs": len(results), "infeasible": int((~feasible).sum())}


def _numeric(series):
    import pandas as pd   # pandas: only for sweeps

    return pd.api.types.is_numeric_dtype(series)


def pd_index(ys, xs, y, x):
    import pandas as pd   # pandas: only for sweeps

    return pd.MultiIndex.from_product([ys, xs], names=[y, x])
