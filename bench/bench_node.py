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
                               [--settings both|default|realtime|custom]
                               [--cpu-dma-latency US] [--priority P] [--node-cpus LIST]
Relay and node alternate ``--repeat`` times (the machine is shared and noisy); the verdict is on
the medians over the repetitions. ``--settings both`` (the default) measures, in one run, first
under the machine's default settings (no CPU latency request, no pinning, normal scheduling), then
under the README's real-time settings ("Real-time deployment"): relay and node on the last CPU
(``taskset``) and this process on the others; a PM QoS CPU latency request of 0 us held for relay
and node alike (as cyclictest does: idle CPUs poll instead of halting), also given to the node as
``cpu_dma_latency_us``; this process under SCHED_FIFO 50 and the stream threads of relay and node
at the same priority (the node's ``realtime_priority``). ``--settings custom`` (implied by any of
the last three options) measures once with those options. Each setting ends with its own table and
verdict, and a summary line per setting closes the run.
Targets (at the callback): no sample lost at 1 kHz, median <= 1.5x
the relay's; with the real-time settings p99 <= 1 ms, under the default settings p99 no worse than
the relay's. The exit status is 0 whatever the verdict (make bench writes the output to
docs/benchmarks.md).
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
    if args.cpu_dma_latency >= 0:   # the node's own knob too (this process holds it for the relay)
        node_prio += ['-p', f'cpu_dma_latency_us:={args.cpu_dma_latency}']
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


SETTINGS = {
    # the machine as it comes: no CPU latency request, no pinning, normal scheduling
    'default': {'cpu_dma_latency': -1, 'node_cpus': '', 'priority': 0},
    # README "Real-time deployment": the node on a CPU of its own (taskset), its stream threads
    # under SCHED_FIFO 50 (realtime_priority) and idle CPUs polling (cpu_dma_latency_us 0)
    'realtime': {'cpu_dma_latency': 0, 'node_cpus': None, 'priority': 50},
}


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--robot', default='6UPS')
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--seconds', type=float, default=10.0)
    ap.add_argument('--repeat', type=int, default=5,
                    help='alternating relay/node runs; the verdict is on their medians')
    ap.add_argument('--settings', choices=('both', 'default', 'realtime', 'custom'), default=None,
                    help='both (default): the machine default, then the README real-time '
                         'settings, in one run; custom: the three options below (implied by '
                         'giving any of them)')
    ap.add_argument('--cpu-dma-latency', type=int, default=None, metavar='US',
                    help='custom: PM QoS CPU latency held for the whole run, as cyclictest does '
                         '(0: idle CPUs poll; -1: the machine default idle states; default 0)')
    ap.add_argument('--priority', type=int, default=None,
                    help='custom: SCHED_FIFO priority of this process and of the stream threads of '
                         'relay and node (which start at normal scheduling; 0: normal everywhere; '
                         'default 50)')
    ap.add_argument('--node-cpus', default=None, metavar='LIST', type=cpu_list_argument,
                    help='custom: CPUs (taskset list) of the relay/node process; this measuring '
                         'process takes the others (default: the last CPU; "" = no pinning)')
    ap.add_argument('--split-receiver', action='store_true',
                    help='receive in a process of its own (default: publish and receive in this '
                         'one; README "Threads and performance")')
    ap.add_argument('--skip-executor-relay', action='store_true')
    ap.add_argument('--receiver', type=int, metavar='DOMAIN', help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    custom = [v for v in (args.cpu_dma_latency, args.priority, args.node_cpus) if v is not None]
    if args.settings is None:
        args.settings = 'custom' if custom else 'both'
    elif custom and args.settings != 'custom':
        ap.error(f'--cpu-dma-latency, --priority and --node-cpus go with --settings custom, not '
                 f'{args.settings}')
    for name, what in (('node_cpus', 'taskset'), ('priority', 'chrt')):
        for _, config in (settings_of(args) if args.receiver is None else ()):
            if config[name] and not shutil.which(what):
                ap.error(f'--{name.replace("_", "-")} needs {what} (util-linux); use --settings '
                         'custom with --node-cpus "" --priority 0')
    return args


def last_cpu():
    """The last CPU (the node's, pinned), or '' where there is one CPU or no taskset."""
    return str(os.cpu_count() - 1) if (os.cpu_count() or 1) > 1 and shutil.which('taskset') else ''


def settings_of(args):
    """[(name, {cpu_dma_latency, node_cpus, priority})] this run measures, in order."""
    if args.settings == 'custom':
        config = {'cpu_dma_latency': 0 if args.cpu_dma_latency is None else args.cpu_dma_latency,
                  'node_cpus': last_cpu() if args.node_cpus is None else args.node_cpus,
                  'priority': 50 if args.priority is None else args.priority}
        return [('custom', config)]
    names = ('default', 'realtime') if args.settings == 'both' else (args.settings,)
    return [(n, {k: (last_cpu() if v is None else v) for k, v in SETTINGS[n].items()})
            for n in names]


def measure(args, config, model, states):
    """Relay and node runs under one setting: this process pinned off the node's CPUs and at the
    FIFO priority, the CPU latency request held; everything undone afterwards. Returns the
    results and a description of what took effect."""
    from pkm_dynamics.ros.realtime import CpuLatencyRequest, set_fifo_priority
    import domain_coordinator
    every_cpu = os.sched_getaffinity(0)
    pinned = pin_measuring_process(config['node_cpus'])
    refused = set_fifo_priority(config['priority'])   # the threads started from here inherit it
    priority = f'SCHED_FIFO {config["priority"]}' if config['priority'] and not refused else (
        f'normal ({refused})' if refused else 'normal')
    latency = CpuLatencyRequest(config['cpu_dma_latency'])
    held = latency.hold()
    run_args = argparse.Namespace(**{**vars(args), **config})
    env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    try:
        with domain_coordinator.domain_id() as domain:
            env['ROS_DOMAIN_ID'] = str(domain)
            results = run_all(run_args, model, states, env, domain)
    finally:
        latency.release()
        if config['priority']:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        os.sched_setaffinity(0, every_cpu)
    idle = ('machine default' if config['cpu_dma_latency'] < 0 else
            f'PM QoS {config["cpu_dma_latency"]} us {"REFUSED: " + held if held else "held"}')
    return results, f'idle states: {idle}; scheduling: {priority}; {pinned}'


def verdict(name, results):
    """Print the medians over the repetitions against the relay and the targets of ``name``;
    True if every target is met (at the callback)."""
    relay, node = summary(results, 'relay'), summary(results, 'pkm_dynamics_node')
    print(f'median of {node["runs"]} runs: relay p99 {relay["p99"]:.3f} ms, node p99 '
          f'{node["p99"]:.3f} ms; node median {node["median"]:.3f} ms = '
          f'{node["median"] / relay["median"]:.2f}x relay; lost {node["lost"]}')
    # real-time: the absolute target; machine default: a tail no worse than the relay's
    p99_target = 'p99 <= 1 ms' if name in ('realtime', 'custom') else 'p99 <= relay p99'
    met = []
    for prefix, what in (('', 'at the callback'), ('dds_', 'at DDS reception')):
        med, p99 = node[prefix + 'median'], node[prefix + 'p99']
        p99_ok = p99 <= 1.0 if name in ('realtime', 'custom') else p99 <= relay[prefix + 'p99']
        ok = node['lost'] == 0 and p99_ok and med <= 1.5 * relay[prefix + 'median']
        met.append(ok)
        print(f'  {what}: median {med:.3f} ms ({med / relay[prefix + "median"]:.2f}x relay), '
              f'p99 {p99:.3f} ms ({p99 / relay[prefix + "p99"]:.2f}x relay); targets (0 lost, '
              f'{p99_target}, median <= 1.5x relay): {"met" if ok else "NOT met"}')
    return met[0], node, relay


def main(argv=None):
    args = parse_args(argv)
    if args.receiver is not None:
        return receiver_main(args.receiver)
    model = load_model(args.robot)        # generates into the cache once, before timing
    motion = smooth_trajectory(model.definition, model.values, duration=1000 / args.rate,
                               rate=args.rate)          # the library's built-in motion, 1000 states
    states = list(zip(*(a.tolist() for a in motion.arrays())))
    gc.collect()
    gc.freeze()                           # no full-GC stalls in the measuring process either
    lines = []
    for name, config in settings_of(args):
        print(f'-- settings {name}: {config}', flush=True)
        results, described = measure(args, config, model, states)
        print(f'bench_node [{name}]: {args.robot}, {args.rate:g} Hz, {args.seconds:g} s x '
              f'{args.repeat} over platform/state ({os.cpu_count()} CPUs, load '
              f'{os.getloadavg()[0]:.2f}; {described})')
        print_table(results)
        ok, node, relay = verdict(name, results)
        lines.append(f'{name:>8}: node median {node["median"]:.3f} ms ({node["median"] / relay["median"]:.2f}x '
                     f'relay), p99 {node["p99"]:.3f} ms (relay {relay["p99"]:.3f} ms), lost '
                     f'{node["lost"]}: {"PASS" if ok else "FAIL"}')
    print('== bench_node summary (at the callback; targets: 0 lost, median <= 1.5x relay; '
          'realtime p99 <= 1 ms, default p99 <= relay p99)')
    print('\n'.join(lines), flush=True)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
