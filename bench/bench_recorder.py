"""Memory of a recording: the RSS of this process while the node's Recorder (record_path) writes a
1 kHz stream of 6UPS-sized messages (a 180-byte state in, a 300-byte JointState out), flushed
once per recorded second as the node does, as fast as it can; printed every recorded minute and
as growth per recorded hour after the first minute, for the default chunks (4 MiB, lz4) and, in
the same run, for 64 KiB zstd chunks (docs/middleware.md, "Memory of a recording").

    python bench/bench_recorder.py [--seconds 300]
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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seconds', type=int, default=300, help='recorded seconds per setting')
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
    os.rmdir(folder)


if __name__ == '__main__':
    raise SystemExit(main())
