"""Memory of a recording: the RSS of this process while the node's Recorder (record_path) writes a
1 kHz stream of 6UPS-sized messages (a 180-byte state in, a 300-byte JointState out), flushed
once per recorded second as the node does, as fast as it can; printed every recorded minute and
as growth per recorded hour after the first minute, for the default chunks (4 MiB, lz4) and, in
the same run, for 64 KiB zstd chunks (docs/middleware.md, "Memory of a recording"). Then what a
recording costs the stream thread: the time ``Recorder.write`` takes in the caller's thread at
1 kHz in real time (a raw 180-byte state and a 300-byte message per sample, the node's pattern)
while the writer thread encodes, compresses and writes, median/p99/max, and the same loop without
a recorder (the caller's own jitter) for comparison.

    python bench/bench_recorder.py [--seconds 300] [--latency-seconds 20]
"""
import argparse
import os
import sys
import tempfile

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..'))
from pkm_dynamics.ros.recorder import DEFAULT_CHUNK_SIZE, Recorder  # noqa: E402


def rss_mb():
    with open('/proc/self/status') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return float('nan')


def record(path, seconds, **options):
    """(recorded second, RSS MB) every recorded minute of a 1 kHz recording into ``path``."""
    rec = Recorder(path, {'robot': 'bench'}, flush_interval=None, clock=lambda: 0, **options)
    state, efforts = os.urandom(60) + bytes(120), os.urandom(100) + bytes(200)
    samples = []
    try:
        for s in range(seconds):
            if s % 60 == 0:
                samples.append((s, rss_mb()))
            for k in range(1000):
                t = s * 1_000_000_000 + k * 1_000_000
                rec.write('/platform/state', state, t, 'pkm_dynamics/msg/PlatformState')
                rec.write('/pkm_dynamics/joint_efforts', efforts, t, 'sensor_msgs/msg/JointState')
            rec.flush()
        samples.append((seconds, rss_mb()))
    finally:
        rec.close()
    return samples


def caller_latency(path, seconds, recording=True):
    """(median, p99, max) in us of one sample's recorder calls in the caller's thread, at 1 kHz;
    ``recording`` False times the same loop with the calls left out."""
    import statistics
    import time
    rec = Recorder(path, {'robot': 'bench'}) if recording else None
    pool = [os.urandom(480) for _ in range(997)]
    took = []
    t0 = time.monotonic()
    try:
        for k in range(int(seconds * 1000)):
            start = time.perf_counter()
            if rec is not None:
                rec.write('/platform/state', pool[k % 997][:180], None, 'pkm_dynamics/msg/PlatformState')
                rec.write('/pkm_dynamics/joint_efforts', pool[(k + 5) % 997][:300], None,
                          'sensor_msgs/msg/JointState')
            took.append((time.perf_counter() - start) * 1e6)
            delay = t0 + (k + 1) / 1000 - time.monotonic()
            if delay > 0:
                time.sleep(delay)
    finally:
        if rec is not None:
            rec.close()
    took.sort()
    return statistics.median(took), took[int(0.99 * len(took))], took[-1]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=int, default=300, help='recorded seconds per setting')
    ap.add_argument('--latency-seconds', type=float, default=20.0,
                    help='seconds of the caller-thread timing (0: skip)')
    args = ap.parse_args(argv)
    folder = tempfile.mkdtemp(prefix='pkm_bench_recorder_')
    for label, options in ((f'{DEFAULT_CHUNK_SIZE >> 20} MiB lz4 (default)', {}),
                           ('64 KiB zstd', {'chunk_size': 64 * 1024, 'compression': 'zstd'})):
        path = os.path.join(folder, f'{len(os.listdir(folder))}.mcap')
        samples = record(path, args.seconds, **options)
        after = [(s, r) for s, r in samples if s >= 60] or samples
        per_hour = (after[-1][1] - after[0][1]) * 3600.0 / max(1, after[-1][0] - after[0][0])
        print(f'{label:>22}: RSS ' + ', '.join(f'{s}s {r:.1f}' for s, r in samples) +
              f' MB; growth {per_hour:+.1f} MB per recorded hour after 60 s', flush=True)
        os.remove(path)
    if args.latency_seconds > 0:
        for label, recording in (('Recorder.write per sample', True), ('the loop alone', False)):
            path = os.path.join(folder, 'latency.mcap')
            med, p99, worst = caller_latency(path, args.latency_seconds, recording)
            print(f'{label:>26}: median {med:.1f} us, p99 {p99:.1f} us, max {worst:.1f} us in the '
                  f'caller\'s thread at 1 kHz (load {os.getloadavg()[0]:.2f})', flush=True)
            if os.path.exists(path):
                os.remove(path)
    os.rmdir(folder)


if __name__ == '__main__':
    raise SystemExit(main())
