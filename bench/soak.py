"""Soak test of pkm_dynamics_node (not part of make test): 6UPS at 1 kHz for 10 minutes through
the node while it records (record_path), then kill -9 and count what the recording kept.

    python bench/soak.py [--minutes 10] [--rate 1000] [--robot 6UPS]
Prints per minute: sent, answered, lost, median/p99 latency, node RSS; then the RSS growth after
the first minute (target <= 5 MB; for runs of one minute: over the second half), and after the
kill -9 the messages the recording kept (read with allow_truncated=True).
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_node import Client, state_msg, trajectory  # noqa: E402
from pkm_dynamics import load_model  # noqa: E402


def rss_mb(pid):
    with open(f'/proc/{pid}/status') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1]) / 1024.0
    return float('nan')


def _summary(label, sent, rx):
    lat = sorted((rx[s] - s) / 1e6 for s in sent if s in rx)
    p99 = lat[min(len(lat) - 1, int(0.99 * len(lat)))] if lat else float('nan')
    med = statistics.median(lat) if lat else float('nan')
    worst = lat[-1] if lat else float('nan')
    late = sum(1 for x in lat if x > 5.0)
    return (f'{label:>8} {len(sent):8d} {len(lat):8d} {len(sent) - len(lat):6d} {med:9.3f} {p99:8.3f} '
            f'{worst:8.1f} {late:7d}')


def publish(pub, states, rate, seconds, sent, on_tick):
    period, t0 = 1.0 / rate, time.monotonic()
    for k in range(int(seconds * rate)):
        stamp = time.time_ns()
        pub.publish(state_msg(states[k % len(states)], stamp))
        sent.append(stamp)
        on_tick(k)
        delay = t0 + (k + 1) * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--robot', default='6UPS')
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--minutes', type=float, default=10.0)
    args = ap.parse_args()
    import domain_coordinator
    model = load_model(args.robot)
    states = trajectory(model, 2000, dt=1.0 / args.rate)
    bag = os.path.join(tempfile.mkdtemp(prefix='pkm_soak_'), 'soak.mcap')
    with domain_coordinator.domain_id() as domain:
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
        proc = subprocess.Popen([sys.executable, '-m', 'pkm_dynamics.ros.node', '--ros-args', '-p',
                                 f'robot:={args.robot}', '-p', f'record_path:={bag}'], env=env)
        client = Client(domain, 'soak_client')
        pub, rx = client.pub, client.rx
        from diagnostic_msgs.msg import DiagnosticArray
        counters = {}
        client.node.create_subscription(DiagnosticArray, '/diagnostics', lambda m: counters.update(
            {kv.key: kv.value for st in m.status for kv in st.values}), 10)
        try:
            end = time.monotonic() + 60
            while pub.get_subscription_count() < 1 and time.monotonic() < end:
                time.sleep(0.05)
            run(args, pub, states, rx, proc.pid)
            time.sleep(1.2)                      # one more /diagnostics
            print(f'node /diagnostics: samples_in {counters.get("samples_in")}, input_lost '
                  f'{counters.get("input_lost")}, rejected_total {counters.get("rejected_total")}, '
                  f'record_errors {counters.get("record_errors")}')
        finally:
            time.sleep(1.5)                      # the node flushes its recording once a second
            proc.kill()                          # kill -9: what did the recording keep?
            proc.wait()
            client.stop()
    report_recording(bag)


def run(args, pub, states, rx, pid):
    sent, minute, rss = [], [], []
    per_minute = int(60 * args.rate)
    sample_every = int(10 * args.rate)

    def tick(k):
        if k % sample_every == 0:
            rss.append((k / args.rate, rss_mb(pid)))
    print(f'soak: {args.robot} at {args.rate:g} Hz for {args.minutes:g} min, recording')
    print(f'{"minute":>8} {"sent":>8} {"answered":>8} {"lost":>6} {"median ms":>9} {"p99 ms":>8} '
          f'{"max ms":>8} {">5 ms":>7}')
    publish(pub, states, args.rate, args.minutes * 60, sent, tick)
    time.sleep(2.0)
    for m in range(0, len(sent), per_minute):
        minute.append(_summary(str(m // per_minute + 1), sent[m:m + per_minute], rx))
        print(minute[-1], flush=True)
    print(_summary('total', sent, rx))
    rss.append((len(sent) / args.rate, rss_mb(pid)))
    start = 60.0 if args.minutes > 1.5 else args.minutes * 30.0
    base = [r for t, r in rss if t >= start]
    print('node RSS MB: ' + ', '.join(f'{t:.0f}s {r:.1f}' for t, r in rss))
    print(f'RSS growth after {start:.0f} s: {base[-1] - base[0]:+.2f} MB (target <= 5 MB)')


def report_recording(bag):
    from pkm_dynamics.bags.reader import read_bag
    b = read_bag(bag, allow_truncated=True)
    print(f'after kill -9: {os.path.getsize(bag)} bytes, complete={b.complete}, '
          f'/platform/state {b.count("/platform/state")}, '
          f'/pkm_dynamics/joint_efforts {b.count("/pkm_dynamics/joint_efforts")} messages kept')


if __name__ == '__main__':
    raise SystemExit(main())
