"""Benchmark of pkm_dynamics_node: 6UPS at 1 kHz for 10 s over platform/state.

Runs, one after the other and each in its own process on a private domain id:
  1. a trivial relay node (subscribe, copy, publish: the middleware baseline) on the same
     subscription path as the node (a stream node on its own SingleThreadedExecutor),
  2. pkm_dynamics_node with robot 6UPS,
  3. for information, a plain rclpy relay served by the MultiThreadedExecutor.
This process publishes PlatformState at the rate (stamp = wall clock at publish) and takes
~/joint_efforts (``--split-receiver``: a receiver process of its own takes them, so that its
callbacks never wait for the publishing thread's GIL). It prints samples lost, input-to-output latency median/p99/max, the ratio to
the relay, and the CPU time per sample of the node process (/proc/<pid>/stat) and of this
measuring process. Latency is taken twice: when the output reached this process's DDS reader
(MessageInfo received_timestamp, so the measuring process's own Python and GIL delays are left
out) and when its callback ran (as before: includes them).

    python bench/bench_node.py [--robot 6UPS] [--rate 1000] [--seconds 10] [--repeat 5]
                               [--cpu-dma-latency US] [--priority P] [--node-cpus LIST]
Relay and node alternate ``--repeat`` times (the machine is shared and noisy); the verdict is on
the medians over the repetitions. By default the run holds a PM QoS CPU latency request of 0 us
(``--cpu-dma-latency``, as cyclictest does: idle CPUs poll instead of halting; -1 leaves the
machine's idle states alone) for relay and node alike, and runs relay and node on the last CPU
(``taskset``) and itself on the others (``--node-cpus ''``: no pinning), and runs itself under
SCHED_FIFO 50 with the stream threads of relay and node at the same priority (``--priority``; the
node's realtime_priority; 0: normal scheduling). README "Threads and performance" has the figures.
Targets: no sample lost at 1 kHz, p99 <= 1 ms, median <= 1.5x the relay's.
"""
import argparse
import gc
import json
import os
import shutil
import statistics
import struct
import subprocess
import sys
import threading
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState

from pkm_dynamics import load_model
from pkm_dynamics.ros.messages import platform_state_msg
from pkm_dynamics.ros.interfaces import PlatformState
from pkm_dynamics.ros.stream import StreamRunner
from pkm_dynamics.kinematics.trajectory import smooth_trajectory

TICK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid):
    with open(f'/proc/{pid}/stat') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICK


def stamp_of_cdr(data):
    """header.stamp (ns) of a serialized message that starts with a std_msgs/Header: the CDR
    encapsulation (4 bytes), int32 sec, uint32 nanosec; any other encoding is deserialized."""
    if data[:2] == b'\x00\x01':                      # CDR, little endian
        sec, nanosec = struct.unpack_from('<iI', data, 4)
    else:
        stamp = deserialize_message(data, JointState).header.stamp
        sec, nanosec = stamp.sec, stamp.nanosec
    return sec * 1_000_000_000 + nanosec


class SerializedStates:
    """PlatformState messages serialized once; ``at(k, stamp_ns)`` is message k with its stamp
    patched in (the measuring process then spends no Python per message on building them)."""

    def __init__(self, states):
        self._cdr = [serialize_message(platform_state_msg(s, 0)) for s in states]
        probe = 1_734_000_000_123_456_789
        back = deserialize_message(self.at(0, probe), PlatformState).header.stamp
        if any(c[:2] != b'\x00\x01' for c in self._cdr) or (back.sec, back.nanosec) != divmod(
                probe, 1_000_000_000):
            raise RuntimeError('the middleware does not serialize little-endian CDR')

    def at(self, k, stamp_ns):
        buf = bytearray(self._cdr[k % len(self._cdr)])
        struct.pack_into('<iI', buf, 4, *divmod(stamp_ns, 1_000_000_000))
        return bytes(buf)


class Client:
    """The measuring side: publishes platform/state, receives ~/joint_efforts with the callback
    time per input stamp in ``rx`` and the DDS reception time in ``rx_dds`` (a stream node with
    its own executor, as in the node; raw, only the stamp is read)."""

    def __init__(self, domain, name, receive=True, publish=True):
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node(name, context=self.ctx)
        self.rx, self.rx_dds = {}, {}
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.receiver = StreamRunner(self.node)
        if receive:
            self.receiver.subscribe(JointState, '/pkm_dynamics/joint_efforts', self._on_js, qos,
                                    with_info=True, raw=True)
        self.receiver.start()
        self.pub = (self.node.create_publisher(PlatformState, '/platform/state', qos) if publish
                    else None)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.thread = threading.Thread(target=self.ex.spin, daemon=True)
        self.thread.start()

    def _on_js(self, data, info):
        now = time.time_ns()
        stamp = stamp_of_cdr(data)
        self.rx[stamp] = now
        self.rx_dds[stamp] = info['received_timestamp']

    def stop(self):
        self.receiver.close()
        self.ex.shutdown()
        self.thread.join(timeout=10)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


class RemoteReceiver:
    """The receiving half of the measuring side in a process of its own (``--receiver DOMAIN``),
    so that its callbacks never wait for the publishing thread's GIL; same ``rx``/``rx_dds``."""

    def __init__(self, domain, env):
        self.proc = subprocess.Popen([sys.executable, os.path.abspath(__file__), '--receiver',
                                      str(domain)], env=env, stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True)
        self.rx, self.rx_dds = {}, {}

    def ask(self, command):
        self.proc.stdin.write(command + '\n')
        self.proc.stdin.flush()
        return self.proc.stdout.readline().strip()

    def fetch(self):
        data = json.loads(self.ask('dump'))
        self.rx = {int(k): v for k, v in data['rx'].items()}
        self.rx_dds = {int(k): v for k, v in data['rx_dds'].items()}

    def stop(self):
        try:
            self.ask('quit')
        except (BrokenPipeError, OSError):
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def receiver_main(domain):
    """``--receiver DOMAIN``: receive ~/joint_efforts; answer 'count', 'clear', 'dump', 'quit'."""
    client = Client(domain, 'bench_receiver', publish=False)
    gc.collect()
    gc.freeze()                 # as in the parent: no full-GC stall in the receiving process
    try:
        for line in sys.stdin:
            command = line.strip()
            if command == 'count':
                print(len(client.rx), flush=True)
            elif command == 'clear':
                client.rx.clear()
                client.rx_dds.clear()
                print('ok', flush=True)
            elif command == 'dump':
                print(json.dumps({'rx': client.rx, 'rx_dds': client.rx_dds}), flush=True)
            else:
                print('bye', flush=True)
                break
    finally:
        client.stop()
    return 0


def run(label, cmd, states, rate, seconds, domain, env, node_cpus='', split=False):
    if node_cpus:                         # the node's process and all its threads on these CPUs
        cmd = ['taskset', '-c', node_cpus] + cmd
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    client = Client(domain, 'bench_client', receive=not split)
    receiver = RemoteReceiver(domain, env) if split else client
    cdr = SerializedStates(states)
    node, pub = client.node, client.pub
    try:
        end = time.monotonic() + 60
        while (pub.get_subscription_count() < 1 or node.count_publishers(
                '/pkm_dynamics/joint_efforts') < 1 or node.count_subscribers(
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
                pub.publish(cdr.at(k, stamp))
                if record:
                    sent.append(stamp)
                delay = t0 + (k + 1) * period - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
        publish_for(0.5, False)
        time.sleep(0.3)
        if split:
            receiver.ask('clear')
        else:
            receiver.rx.clear()
            receiver.rx_dds.clear()
        c0, w0, b0 = cpu_seconds(proc.pid), time.monotonic(), measuring_cpu(receiver)
        publish_for(seconds, True)
        wall = time.monotonic() - w0
        end = time.monotonic() + 3
        while (int(receiver.ask('count')) if split else len(receiver.rx)) < len(sent) and \
                time.monotonic() < end:
            time.sleep(0.05)
        c1, b1 = cpu_seconds(proc.pid), measuring_cpu(receiver)
        if split:
            receiver.fetch()
    finally:
        if split:
            receiver.stop()
        client.stop()
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
    rx, rx_dds = receiver.rx, receiver.rx_dds
    series = [((s - sent[0]) / 1e9, (rx[s] - s) / 1e6) for s in sent if s in rx]
    wire = sorted((rx_dds[s] - s) / 1e6 for s in sent if s in rx)
    slow = [t for t, v in series if v > 5.0]
    if slow:
        starts = [t for i, t in enumerate(slow) if i == 0 or t - slow[i - 1] > 0.05]
        print(f'  {label}: {len(slow)} samples > 5 ms in {len(starts)} stall(s) starting at '
              f'{", ".join(f"{t:.2f}" for t in starts[:12])} s', flush=True)
    lat = sorted(v for _, v in series)
    lost = len(sent) - len(lat)
    nan = float('nan')
    res = dict(label=label, sent=len(sent), lost=lost, rate=len(sent) / wall,
               cpu_us=(c1 - c0) / max(1, len(sent)) * 1e6,
               bench_cpu_us=(b1 - b0) / max(1, len(sent)) * 1e6)
    for prefix, values in (('', lat), ('dds_', wire)):
        res[prefix + 'median'] = statistics.median(values) if values else nan
        res[prefix + 'p90'] = quantile(values, 0.90)
        res[prefix + 'p99'] = quantile(values, 0.99)
        res[prefix + 'max'] = values[-1] if values else nan
    return res


def quantile(ordered, q):
    """The q-quantile of a sorted list (the value at rank int(q n)); NaN if empty."""
    return ordered[min(len(ordered) - 1, int(q * len(ordered)))] if ordered else float('nan')


def measuring_cpu(receiver):
    """CPU seconds of the measuring side: this process, plus the receiver process if split."""
    own = time.process_time()
    return own + cpu_seconds(receiver.proc.pid) if isinstance(receiver, RemoteReceiver) else own


def run_all(args, model, states, env, domain):
    """``args.repeat`` alternating relay and node runs (so both see the same machine), then the
    executor relay once; a list of result dicts."""
    py = sys.executable
    results = []
    # relay and node start at normal scheduling (not this process's inherited SCHED_FIFO), and
    # only their stream threads take the priority, as the node's realtime_priority does
    normal = ['chrt', '--other', '0'] if args.priority else []
    prio = ['--priority', str(args.priority)] if args.priority else []
    node_prio = ['-p', f'realtime_priority:={args.priority}'] if args.priority else []
    for rep in range(args.repeat):
        for label, cmd in (
                ('relay', normal + [py, '-m', 'pkm_dynamics.ros.relay', str(model.dof)] + prio),
                ('pkm_dynamics_node', normal + [py, '-m', 'pkm_dynamics.ros.node', '--ros-args',
                                                '-p', f'robot:={args.robot}'] + node_prio)):
            r = run(label, cmd, states, args.rate, args.seconds, domain, env, args.node_cpus,
                    args.split_receiver)
            # the run's rclpy Context sits in reference cycles: without a collection its DDS
            # participant (8 threads, discovery) lived on into every later run (measured: the
            # measuring process's CPU per sample grew by ~70 us per repetition)
            gc.collect()
            r['rep'] = rep + 1
            results.append(r)
    if not args.skip_executor_relay:
        r = run('relay (executor)', normal + [py, '-m', 'pkm_dynamics.ros.relay', str(model.dof),
                                     '--executor'], states, args.rate, args.seconds, domain, env,
                args.node_cpus, args.split_receiver)
        r['rep'] = 1
        results.append(r)
    return results


def pin_measuring_process(node_cpus):
    """Keep this process (and the threads it starts later) off the node's CPUs; a description."""
    if not node_cpus:
        return 'no CPU pinning'
    ours = set(range(os.cpu_count())) - parse_cpu_list(node_cpus)
    if not ours:
        return f'node on CPUs {node_cpus}, this process unpinned (no CPU left)'
    os.sched_setaffinity(0, ours)
    return f'node on CPU {node_cpus}, this process on {",".join(map(str, sorted(ours)))}'


def parse_cpu_list(text):
    """{CPU numbers} of a taskset list such as '1' or '0,2-3'."""
    cpus = set()
    for part in text.split(','):
        lo, _, hi = part.partition('-')
        cpus.update(range(int(lo), int(hi or lo) + 1))
    return cpus


def cpu_list_argument(text):
    """argparse type of --node-cpus: '' or a taskset list of CPUs this machine has."""
    if text:
        try:
            cpus = parse_cpu_list(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f'not a CPU list like 1 or 0,2-3: {text[:40]!r}') from None
        if not cpus or max(cpus) >= os.cpu_count():
            raise argparse.ArgumentTypeError(f'CPUs {text[:40]!r}: this machine has 0-{os.cpu_count() - 1}')
    return text


COLUMNS = ('median', 'p90', 'p99', 'max', 'dds_median', 'dds_p99', 'dds_max')


def print_table(results):
    print(f'{"":18} {"rep":>3} {"sent":>6} {"lost":>5} {"rate Hz":>8} {"median ms":>10} '
          f'{"p90 ms":>7} {"p99 ms":>7} {"max ms":>8} {"| at DDS: median":>16} {"p99":>7} '
          f'{"max":>8} {"CPU us/sample":>14} {"bench CPU":>10}')
    for r in results:
        print(f'{r["label"]:18} {r["rep"]:3d} {r["sent"]:6d} {r["lost"]:5d} {r["rate"]:8.1f} '
              f'{r["median"]:10.3f} {r["p90"]:7.3f} {r["p99"]:7.3f} {r["max"]:8.3f} '
              f'{r["dds_median"]:16.3f} {r["dds_p99"]:7.3f} {r["dds_max"]:8.3f} '
              f'{r["cpu_us"]:14.1f} {r["bench_cpu_us"]:10.1f}')


def summary(results, label):
    """Median over the repetitions of every statistic of ``label`` (lost: the sum)."""
    rows = [r for r in results if r['label'] == label]
    out = {k: statistics.median(r[k] for r in rows) for k in COLUMNS + ('cpu_us',)}
    out['lost'] = sum(r['lost'] for r in rows)
    out['runs'] = len(rows)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--robot', default='6UPS')
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--seconds', type=float, default=10.0)
    ap.add_argument('--repeat', type=int, default=5,
                    help='alternating relay/node runs; the verdict is on their medians')
    ap.add_argument('--cpu-dma-latency', type=int, default=0, metavar='US',
                    help='PM QoS CPU latency held for the whole run, as cyclictest does '
                         '(0: idle CPUs poll; -1: the machine default idle states)')
    ap.add_argument('--priority', type=int, default=50,
                    help='SCHED_FIFO priority of this process and of the stream threads of relay '
                         'and node (which start at normal scheduling; 0: normal everywhere)')
    last = str(os.cpu_count() - 1) if (os.cpu_count() or 1) > 1 and shutil.which('taskset') else ''
    ap.add_argument('--node-cpus', default=last, metavar='LIST', type=cpu_list_argument,
                    help='CPUs (taskset list) of the relay/node process; this measuring process takes '
                         'the others (default: the last CPU; "" = no pinning)')
    ap.add_argument('--split-receiver', action='store_true',
                    help='receive in a process of its own (default: publish and receive in this '
                         'one; README "Threads and performance")')
    ap.add_argument('--skip-executor-relay', action='store_true')
    ap.add_argument('--receiver', type=int, metavar='DOMAIN', help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.receiver is not None:
        return receiver_main(args.receiver)
    if args.node_cpus and not shutil.which('taskset'):
        ap.error('--node-cpus needs taskset (util-linux); give --node-cpus "" to run unpinned')
    if args.priority and not shutil.which('chrt'):
        ap.error('--priority needs chrt (util-linux) to start relay and node at normal scheduling; '
                 'give --priority 0')
    pinned = pin_measuring_process(args.node_cpus)
    from pkm_dynamics.ros.realtime import set_fifo_priority
    refused = set_fifo_priority(args.priority)     # before any thread exists: all inherit it
    priority = f'SCHED_FIFO {args.priority}' if args.priority and not refused else (
        f'normal ({refused})' if refused else 'normal')
    import domain_coordinator

    from pkm_dynamics.ros.realtime import CpuLatencyRequest
    model = load_model(args.robot)        # generates into the cache once, before timing
    motion = smooth_trajectory(model.definition, model.values, duration=1000 / args.rate,
                               rate=args.rate)          # the library's built-in motion, 1000 states
    states = list(zip(*(a.tolist() for a in motion.arrays())))
    gc.collect()
    gc.freeze()                           # no full-GC stalls in the measuring process either
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    latency = CpuLatencyRequest(args.cpu_dma_latency)
    refused = latency.hold()
    try:
        with domain_coordinator.domain_id() as domain:
            env['ROS_DOMAIN_ID'] = str(domain)
            results = run_all(args, model, states, env, domain)
    finally:
        latency.release()
    idle = ('machine default' if args.cpu_dma_latency < 0 else
            f'PM QoS {args.cpu_dma_latency} us {"REFUSED: " + refused if refused else "held"}')
    print(f'bench_node: {args.robot}, {args.rate:g} Hz, {args.seconds:g} s x {args.repeat} over '
          f'platform/state ({os.cpu_count()} CPUs, load {os.getloadavg()[0]:.2f}; idle states: '
          f'{idle}; scheduling: {priority}; {pinned})')
    print_table(results)
    relay, node = summary(results, 'relay'), summary(results, 'pkm_dynamics_node')
    print(f'median of {node["runs"]} runs: relay p99 {relay["p99"]:.3f} ms, node p99 '
          f'{node["p99"]:.3f} ms; node median {node["median"]:.3f} ms = '
          f'{node["median"] / relay["median"]:.2f}x relay; lost {node["lost"]}')
    for prefix, what in (('', 'at the callback'), ('dds_', 'at DDS reception')):
        med, p99 = node[prefix + 'median'], node[prefix + 'p99']
        ok = node['lost'] == 0 and p99 <= 1.0 and med <= 1.5 * relay[prefix + 'median']
        print(f'  {what}: median {med:.3f} ms ({med / relay[prefix + "median"]:.2f}x relay), '
              f'p99 {p99:.3f} ms ({p99 / relay[prefix + "p99"]:.2f}x relay); targets (0 lost, '
              f'p99 <= 1 ms, median <= 1.5x relay): {"met" if ok else "NOT met"}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
