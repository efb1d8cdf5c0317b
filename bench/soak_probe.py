"""Run a node executable's ``main()`` with a probe thread that writes, every ``--period`` s, one
JSON line to ``OUT``: the process's RSS, its threads (Python names from threading.enumerate and
the kernel's names from /proc/self/task/*/comm), the live objects per type that grew most since
the first line (gc.get_objects, after a collection: the objects made after the node's start-up,
which froze the others), glibc's heap in use, mapped and free (process_memory.heap_kib) and, with ``--tracemalloc``, the source lines
whose live Python allocations grew most since the first line (tracemalloc snapshots).

    python bench/soak_probe.py OUT.jsonl [--period 20] [--tracemalloc] [--top 15] \\
        MODULE [node arguments...]

``MODULE``: pkm_dynamics.ros.node or pkm_dynamics.ros.sim_node. bench/soak.py runs the node
under this probe with ``--probe DIR`` (one OUT per phase); the first line is written once the
node runs (its start-up is not what the soak measures). What it tells: a Python-level leak shows
as a type or a line growing with the minutes or the lifecycle cycles; a thread that lives on as a
name that appears and stays; growth of RSS without either is native (rcl/rmw, the allocator).
"""
import argparse
import collections
import gc
import glob
import json
import os
import sys
import threading
import time
import tracemalloc

from pkm_dynamics.ros.process_memory import heap_kib


def rss_kib():
    return rss_parts_kib().get('VmRSS', -1)


def rss_parts_kib():
    """{'VmRSS', 'RssAnon', 'RssFile', 'RssShmem'} KiB of this process (/proc/self/status):
    anonymous memory (the heaps, Python's arenas, thread stacks), mapped files, shared memory
    (the DDS shared-memory transport's segments)."""
    parts = {}
    with open('/proc/self/status') as f:
        for line in f:
            key = line.split(':', 1)[0]
            if key in ('VmRSS', 'RssAnon', 'RssFile', 'RssShmem'):
                parts[key] = int(line.split()[1])
    return parts


def native_threads():
    """{kernel thread name: count} of this process (/proc/self/task/*/comm)."""
    names = collections.Counter()
    for path in glob.glob('/proc/self/task/*/comm'):
        try:
            with open(path) as f:
                names[f.read().strip()] += 1
        except OSError:
            continue               # a thread that just ended
    return dict(sorted(names.items()))


def object_counts():
    gc.collect()
    return collections.Counter(type(o).__qualname__ for o in gc.get_objects())


class Probe:
    def __init__(self, out, period, trace, top):
        self._out, self._period, self._trace, self._top = out, period, trace, top
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True, name='soak_probe')

    def start(self):
        self._thread.start()

    def _run(self):
        t0 = time.monotonic()
        first_counts = first_snapshot = None
        with open(self._out, 'w') as out:
            while not self._stop.wait(self._period if first_counts is not None else 5.0):
                counts = object_counts()
                row = {'t': round(time.monotonic() - t0, 1), 'wall_ns': time.time_ns(),
                       'rss_kib': rss_kib(), 'rss_parts_kib': rss_parts_kib(),
                       'malloc_kib': heap_kib(),
                       'threads': sorted(t.name for t in threading.enumerate()),
                       'native_threads': native_threads()}
                if first_counts is None:
                    first_counts = counts
                grown = (counts - first_counts).most_common(self._top)
                row['objects_grown'] = {name: n for name, n in grown}
                row['objects_total'] = sum(counts.values())
                if self._trace:
                    snapshot = tracemalloc.take_snapshot().filter_traces(
                        [tracemalloc.Filter(False, tracemalloc.__file__)])
                    if first_snapshot is None:
                        first_snapshot = snapshot
                    stats = snapshot.compare_to(first_snapshot, 'lineno')[:self._top]
                    row['traced_kib'] = round(tracemalloc.get_traced_memory()[0] / 1024, 1)
                    row['lines_grown'] = [f'{s.size_diff / 1024:+.1f} KiB {s.count_diff:+d} '
                                          f'{s.traceback[0].filename}:{s.traceback[0].lineno}'
                                          for s in stats if s.size_diff > 0]
                out.write(json.dumps(row) + '\n')
                out.flush()


def probe_path(args, phase):
    return os.path.join(args.probe, f'{phase}.jsonl') if args.probe else ''


def probe_report(path, warm_ns):
    """The probe's lines (bench/soak_probe.py) after the warm-up: the slopes of RSS and of the
    heap in use, the Python objects made after start-up, and the Python threads that came or went."""
    from soak import growth_per_hour     # the soak's own slope (soak imports this module)
    try:
        with open(path) as f:
            rows = [json.loads(line) for line in f if line.strip()]
    except (OSError, ValueError):
        return
    rows = [r for r in rows if r.get('wall_ns', 0) >= warm_ns]
    if len(rows) < 3:
        print(f'probe: {len(rows)} lines after the warm-up in {path}: too few for a slope')
        return
    t = [(r['wall_ns'] - rows[0]['wall_ns']) / 1e9 for r in rows]
    rss = growth_per_hour([(ti, r['rss_kib'] / 1024) for ti, r in zip(t, rows)], 0.0)
    heap = growth_per_hour([(ti, r['malloc_kib']['in_use'] / 1024) for ti, r in zip(t, rows)
                            if r.get('malloc_kib')], 0.0)
    parts = ', '.join(
        f'{k} {growth_per_hour([(ti, r["rss_parts_kib"][k] / 1024) for ti, r in zip(t, rows)], 0.0):+.2f}'
        for k in ('RssAnon', 'RssFile', 'RssShmem') if k in rows[0].get('rss_parts_kib', {}))
    came = sorted(set(rows[-1]['threads']) - set(rows[0]['threads']))
    went = sorted(set(rows[0]['threads']) - set(rows[-1]['threads']))
    grown = ', '.join(f'{k} {v:+d}' for k, v in list(rows[-1]['objects_grown'].items())[:6])
    print(f'probe after the warm-up ({t[-1]:.0f} s, {len(rows)} lines): RSS {rss:+.2f} MB/h '
          f'({parts or "no parts"}), heap in '
          f'use {heap:+.2f} MB/h; Python objects made after start-up {rows[0]["objects_total"]} -> '
          f'{rows[-1]["objects_total"]} (most grown since the first line: {grown or "none"}); '
          f'Python threads came {came or "none"}, went {went or "none"}')
    if rows[-1].get('lines_grown'):
        print('probe: source lines whose live allocations grew most: '
              + '; '.join(rows[-1]['lines_grown'][:8]))


def node_command(args, module, phase):
    """The command line that starts a node executable; with ``--probe DIR``, under
    bench/soak_probe.py, writing DIR/<phase>.jsonl."""
    if not args.probe:
        return [sys.executable, '-m', module]
    os.makedirs(args.probe, exist_ok=True)
    out = probe_path(args, phase)
    print(f'{phase}: probe lines in {out}', flush=True)
    return ([sys.executable, os.path.join(os.path.dirname(os.path.abspath(__file__)), 'soak_probe.py'),
             out, '--period', str(args.probe_period)]
            + (['--tracemalloc'] if args.tracemalloc else []) + [module])


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('out')
    ap.add_argument('--period', type=float, default=20.0)
    ap.add_argument('--tracemalloc', action='store_true')
    ap.add_argument('--top', type=int, default=15)
    ap.add_argument('module')
    args, rest = ap.parse_known_args(argv)
    if args.tracemalloc:
        tracemalloc.start(1)
    import importlib
    module = importlib.import_module(args.module)
    Probe(args.out, args.period, args.tracemalloc, args.top).start()
    return module.main([args.module] + rest)   # rcl reads argv[0] as the program name


if __name__ == '__main__':
    raise SystemExit(main())
