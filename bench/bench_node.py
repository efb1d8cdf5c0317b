"""Benchmark of pkm_dynamics_node: 6UPS at 1 kHz for 10 s over platform/state.

Runs, one after the other and each in its own process on a private domain id:
  1. a trivial relay node (subscribe, copy, publish: the middleware baseline) on the same
     subscription path as the node (a stream node on its own SingleThreadedExecutor),
  2. pkm_dynamics_node with robot 6UPS,
  3. for information, a plain rclpy relay served by the MultiThreadedExecutor.
This process publishes PlatformState at the rate (stamp = wall clock at publish), receives
~/joint_efforts, and prints samples lost, input-to-output latency median/p99/max, the ratio to
the relay, and the CPU time of the node process per sample (/proc/<pid>/stat).

    python bench/bench_node.py [--robot 6UPS] [--rate 1000] [--seconds 10]
Targets (issue 9): no sample lost at 1 kHz, p99 <= 1 ms, median <= 1.5x the relay's.
"""
import argparse
import os
import statistics
import subprocess
import sys
import threading
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'test', 'ros'))
from ros_helpers import state_msg, trajectory  # noqa: E402
from pkm_dynamics import load_model  # noqa: E402
from pkm_dynamics.ros.interfaces import PlatformState  # noqa: E402
from pkm_dynamics.ros.stream import StreamRunner  # noqa: E402

TICK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid):
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


class Client:
    """The measuring side: publishes platform/state, receives ~/joint_efforts with the receive
    time per input stamp in ``rx`` (a stream node with its own executor, as in the node)."""

    def __init__(self, domain, name):
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.rx = {}
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.receiver = StreamRunner(self.node)
        self.receiver.subscribe(JointState, '/pkm_dynamics/joint_efforts', self._on_js, qos)
        self.receiver.start()
        self.pub = self.node.create_publisher(PlatformState, '/platform/state', qos)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.thread = threading.Thread(target=self.ex.spin, daemon=True)
        self.thread.start()

    def _on_js(self, m):
        self.rx[m.header.stamp.sec * 10**9 + m.header.stamp.nanosec] = time.time_ns()

    def stop(self):
        self.receiver.stop()
        self.ex.shutdown()
        self.thread.join(timeout=10)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def run(label, cmd, states, rate, seconds, domain, env):
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    client = Client(domain, 'bench_client')
    node, pub, rx = client.node, client.pub, client.rx
    try:
        end = time.monotonic() + 60
        while (pub.get_subscription_count() < 1 or node.count_publishers(
                '/pkm_dynamics/joint_efforts') < 1) and time.monotonic() < end:
            if proc.poll() is not None:
                raise RuntimeError(f'{label} exited: {proc.stdout.read()}')
            time.sleep(0.05)
        # warm-up: 0.5 s at the rate, not counted
        period = 1.0 / rate
        sent = []

        def publish_for(duration, record):
            t0 = time.monotonic()
            n = int(duration * rate)
            for k in range(n):
                stamp = time.time_ns()
                pub.publish(state_msg(states[k % len(states)], stamp))
                if record:
                    sent.append(stamp)
                delay = t0 + (k + 1) * period - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
        publish_for(0.5, False)
        time.sleep(0.3)
        rx.clear()
        c0, w0 = cpu_seconds(proc.pid), time.monotonic()
        publish_for(seconds, True)
        wall = time.monotonic() - w0
        end = time.monotonic() + 3
        while len([s for s in sent if s in rx]) < len(sent) and time.monotonic() < end:
            time.sleep(0.05)
        c1 = cpu_seconds(proc.pid)
    finally:
        client.stop()
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
    series = [((s - sent[0]) / 1e9, (rx[s] - s) / 1e6) for s in sent if s in rx]
    slow = [t for t, v in series if v > 5.0]
    if slow:
        starts = [t for i, t in enumerate(slow) if i == 0 or t - slow[i - 1] > 0.05]
        print(f'  {label}: {len(slow)} samples > 5 ms in {len(starts)} stall(s) starting at '
              f'{", ".join(f"{t:.2f}" for t in starts[:12])} s', flush=True)
    lat = sorted(v for _, v in series)
    lost = len(sent) - len(lat)
    res = dict(label=label, sent=len(sent), lost=lost, rate=len(sent) / wall,
               median=statistics.median(lat) if lat else float('nan'),
               p99=lat[min(len(lat) - 1, int(0.99 * len(lat)))] if lat else float('nan'),
               max=lat[-1] if lat else float('nan'),
               cpu_us=(c1 - c0) / max(1, len(sent)) * 1e6)
    return res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--robot', default='6UPS')
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--seconds', type=float, default=10.0)
    args = ap.parse_args()
    import domain_coordinator
    import gc
    model = load_model(args.robot)        # generates into the cache once, before timing
    states = trajectory(model, 1000, dt=1.0 / args.rate)
    gc.collect()
    gc.freeze()                           # no full-GC stalls in the measuring process either
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    py = sys.executable
    results = []
    with domain_coordinator.domain_id() as domain:
        env['ROS_DOMAIN_ID'] = str(domain)
        results.append(run('relay', [py, '-m', 'pkm_dynamics.ros.relay', str(model.dof)],
                           states, args.rate, args.seconds, domain, env))
        results.append(run('pkm_dynamics_node', [py, '-m', 'pkm_dynamics.ros.node', '--ros-args',
                                                 '-p', f'robot:={args.robot}'],
                           states, args.rate, args.seconds, domain, env))
        results.append(run('relay (executor)', [py, '-m', 'pkm_dynamics.ros.relay', str(model.dof),
                                                '--executor'],
                           states, args.rate, args.seconds, domain, env))
    print(f'bench_node: {args.robot}, {args.rate:g} Hz, {args.seconds:g} s over platform/state '
          f'({os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f})')
    print(f'{"":18} {"sent":>6} {"lost":>5} {"rate Hz":>8} {"median ms":>10} {"p99 ms":>8} '
          f'{"max ms":>8} {"CPU us/sample":>14}')
    for r in results:
        print(f'{r["label"]:18} {r["sent"]:6d} {r["lost"]:5d} {r["rate"]:8.1f} {r["median"]:10.3f} '
              f'{r["p99"]:8.3f} {r["max"]:8.3f} {r["cpu_us"]:14.1f}')
    pairs = [(results[0], results[1])]
    for relay, node in pairs:
        print(f'{node["label"]}: ratio node/relay median {node["median"] / relay["median"]:.2f}x, '
              f'p99 {node["p99"] / relay["p99"]:.2f}x')
        ok = node['lost'] == 0 and node['p99'] <= 1.0 and node['median'] <= 1.5 * relay['median']
        print(f'  targets (0 lost, p99 <= 1 ms, median <= 1.5x relay): {"met" if ok else "NOT met"}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
