"""Soak test of pkm_dynamics_node (not part of make test): 6UPS at 1 kHz through the node, once
while it records (record_path) and once without, with lifecycle transitions (valid and invalid)
and parameter changes (accepted and refused) sent during the stream; then the simulator node
(pkm_dynamics_sim) under the same kind of traffic.

    python bench/soak.py [--minutes 10] [--rate 1000] [--robot 6UPS]
                         [--phases recording,plain,sim] [--strict]
                         [--transition-period 4] [--parameter-period 3] [--no-invalid-transitions]
                         [--probe DIR [--probe-period 20] [--tracemalloc]]

Each phase (``--minutes`` each) runs a node process on a private domain id. This process first
publishes platform/state at ``--rate`` until the node answers (its start-up is not measured),
then for the phase; a control thread sends, every ``--transition-period`` s, the next lifecycle
request of a cycle (configure/activate/deactivate in the wrong state, which the node must refuse
with success false and survive; deactivate then activate; without recording also deactivate,
cleanup, configure, activate), and every ``--parameter-period`` s a parameter change
(payload_mass and sync_tolerance, applied between two samples; a negative mass and the read-only
robot, which must be refused). Samples sent between a deactivate request and the answer to the
next activate are inside an inactive window and not expected back.

CPU starvation. The machine may be shared: a sample can be lost because no CPU was free, not
because of the node. Every second this process reads how long the node's threads and its own
waited for a CPU while runnable (the run-queue delay of /proc/<pid>/task/<tid>/schedstat), how
late its own publishing loop is, and its receiver's own lag (the time from DDS reception of an
answer to its callback). A second is *starved* when one of them is beyond STARVED_* below; a lost
sample is counted as lost under starvation when a starved second lies within STARVED_REACH_S of
it (the node's input queue holds 1 s of samples, so a loss follows a starvation by up to that).
The verdict counts only the other losses, unless ``--strict`` (``make soak``: on a quiet machine
there is no excuse).

Prints per minute: sent, answered, lost (of them under starvation), median/p99/max latency, the
node's and this process's CPU wait; per phase: the samples lost outside the inactive windows, the
node's own counters from /diagnostics (input_lost, record_errors, the recorder's queue), whether
the node is alive at the end, the node's RSS growth per hour after the warm-up (least squares over
the RSS taken every second after the first minute, or the first half of a shorter phase; target
< 5 MB/h, judged only over at least RSS_MIN_SPAN_S: over a shorter span one 1 MB step of the
allocator is already more than 5 MB/h) and its thread count at start and end (the start once its
executor answers a service, with the change of the kernel's thread names). ``--probe DIR`` runs
each node under bench/soak_probe.py and prints, after the warm-up, its RSS and heap-in-use slopes,
the Python objects that grew and the Python threads that came or went (docs/middleware.md, "What
grows, and where"). The recording phase
ends with kill -9 and counts what the recording kept (read with allow_truncated=True); the others
with SIGINT (target: exit 0). Exit status 0 only if every phase passes.
"""
import argparse
import glob
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_node import Client  # noqa: E402
from soak_probe import node_command, probe_path, probe_report  # noqa: E402
from pkm_dynamics import load_model  # noqa: E402
from pkm_dynamics.ros.messages import platform_state_msg  # noqa: E402
from pkm_dynamics.kinematics.trajectory import smooth_trajectory  # noqa: E402

RSS_GROWTH_TARGET = 5.0          # MB per hour after the warm-up
RSS_MIN_SPAN_S = 240.0           # s after the warm-up below which the growth is shown, not judged
IN_FLIGHT_S = 0.02               # a sample sent this shortly before a deactivate may meet it
READY_TIMEOUT_S = 180.0          # the node's start-up (model loading) on a loaded machine
# a starved second: the node's threads together, or this process's, waited this long for a CPU
# (the node needs about 0.4 ms of CPU per sample at 1 kHz: 40 % of one CPU), its publishing loop
# fell this far behind its schedule, or its receiver took this long from DDS to its callback
STARVED_WAIT_S = 0.2             # s of run-queue delay per second
STARVED_PUBLISH_LAG_S = 0.05
STARVED_RECEIVER_LAG_S = 0.2
STARVED_REACH_S = 2.0


def proc_status(pid):
    """(RSS in MB, thread count) of process ``pid`` (NaN, 0 once it is gone)."""
    rss, threads = float('nan'), 0
    try:
        with open(f'/proc/{pid}/status') as f:
            for line in f:
                if line.startswith('VmRSS:'):
                    rss = int(line.split()[1]) / 1024.0
                elif line.startswith('Threads:'):
                    threads = int(line.split()[1])
    except OSError:
        pass
    return rss, threads


def thread_names(pid):
    """{kernel thread name: count} of process ``pid`` (/proc/<pid>/task/*/comm; Python threads
    are all 'python' there: bench/soak_probe.py gives their Python names)."""
    names = {}
    for path in glob.glob(f'/proc/{pid}/task/*/comm'):
        try:
            with open(path) as f:
                name = f.read().strip()
        except OSError:
            continue             # a thread that just ended
        names[name] = names.get(name, 0) + 1
    return names


def threads_changed(first, last):
    """'python +1, dds.udp.7663 -1' between two thread_names(), or 'none'."""
    change = {k: last.get(k, 0) - first.get(k, 0) for k in sorted(set(first) | set(last))}
    return ', '.join(f'{k} {v:+d}' for k, v in change.items() if v) or 'none'


def cpu_wait_s(pid):
    """Seconds the threads of ``pid`` have waited for a CPU while runnable, summed (the second
    field of /proc/<pid>/task/<tid>/schedstat); NaN where the kernel does not say."""
    total, seen = 0, False
    for path in glob.glob(f'/proc/{pid}/task/*/schedstat'):
        try:
            with open(path) as f:
                total += int(f.read().split()[1])
                seen = True
        except (OSError, IndexError, ValueError):
            continue             # a thread that just ended
    return total / 1e9 if seen else float('nan')


def growth_per_hour(samples, start):
    """Least-squares slope (MB/h) of (t, rss) samples with t >= start."""
    pts = [(t, r) for t, r in samples if t >= start and r == r]
    if len(pts) < 3:
        return float('nan')
    mt = statistics.fmean(t for t, _ in pts)
    mr = statistics.fmean(r for _, r in pts)
    var = sum((t - mt) ** 2 for t, _ in pts)
    return 3600.0 * sum((t - mt) * (r - mr) for t, r in pts) / var if var else float('nan')


def starved_seconds(ticks, receiver_lag):
    """Wall-clock seconds (int, ns // 1e9) that were starved (see the module docstring).
    ``ticks``: per-second dicts with wall_ns, node_wait, own_wait (cumulative s) and lag (s);
    ``receiver_lag``: {wall second: worst receiver lag in s}."""
    starved = set()
    for prev, tick in zip(ticks, ticks[1:]):
        span = max(1e-3, (tick['wall_ns'] - prev['wall_ns']) / 1e9)
        node = (tick['node_wait'] - prev['node_wait']) / span
        own = (tick['own_wait'] - prev['own_wait']) / span
        if node >= STARVED_WAIT_S or own >= STARVED_WAIT_S or tick['lag'] >= STARVED_PUBLISH_LAG_S:
            starved.add(tick['wall_ns'] // 1_000_000_000)
    starved.update(s for s, lag in receiver_lag.items() if lag >= STARVED_RECEIVER_LAG_S)
    return starved


def under_starvation(stamp_ns, starved):
    second, reach = stamp_ns // 1_000_000_000, int(STARVED_REACH_S + 0.999)
    return any(s in starved for s in range(second - reach, second + reach + 1))


def receiver_lags(rx, rx_dds):
    """{wall second: worst lag in s from DDS reception to the receiving callback}."""
    worst = {}
    for stamp, at in rx.items():
        dds = rx_dds.get(stamp)
        if dds:
            second = dds // 1_000_000_000
            worst[second] = max(worst.get(second, 0.0), (at - dds) / 1e9)
    return worst


def latency_line(label, sent, rx, lost_starved):
    lat = sorted((rx[s] - s) / 1e6 for s in sent if s in rx)
    p99 = lat[min(len(lat) - 1, int(0.99 * len(lat)))] if lat else float('nan')
    med = statistics.median(lat) if lat else float('nan')
    worst = lat[-1] if lat else float('nan')
    return (f'{label:>8} {len(sent):8d} {len(lat):8d} {len(sent) - len(lat):6d} '
            f'{lost_starved:8d} {med:9.3f} {p99:8.3f} {worst:8.1f}')


# (parameter, value, expected to be accepted), one every parameter period, in turn
NODE_CHANGES = [('payload_mass', 0.5, True), ('sync_tolerance', 0.001, True),
                ('payload_mass', -1.0, False), ('robot', '3RRR', False),
                ('payload_mass', 0.0, True), ('sync_tolerance', 0.0, True)]


class Control:
    """Lifecycle requests and parameter changes to the node, from a thread of their own (the
    publishing loop never waits for a service); every request and its answer in ``log``."""

    def __init__(self, node, name, recording, invalid, changes=None):
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState, GetState
        from rcl_interfaces.srv import SetParameters
        self.change = node.create_client(ChangeState, f'/{name}/change_state')
        self.get_state = node.create_client(GetState, f'/{name}/get_state')
        self.params = node.create_client(SetParameters, f'/{name}/set_parameters')
        t = Transition
        deactivate, activate = ('deactivate', t.TRANSITION_DEACTIVATE, True), ('activate', t.TRANSITION_ACTIVATE, True)
        # steps, one every transition period; the requests of a step go back to back, so an
        # inactive window lasts only as long as the node takes to answer them
        self.steps = [[deactivate] + ([('deactivate', t.TRANSITION_DEACTIVATE, False)] if invalid else [])
                      + [activate]]
        if invalid:
            self.steps += [[('configure', t.TRANSITION_CONFIGURE, False)],
                           [('activate', t.TRANSITION_ACTIVATE, False)],
                           [('cleanup', t.TRANSITION_CLEANUP, False)]]
        if not recording:           # a recording is never reopened: configure refuses its file
            self.steps.append([deactivate, ('cleanup', t.TRANSITION_CLEANUP, True),
                               ('configure', t.TRANSITION_CONFIGURE, True), activate])
        self.windows = []            # (start_ns, end_ns) of the inactive windows
        self.log = []                # (t, what, expected, got)
        self.failures = []
        self.stop = threading.Event()
        self.changes = changes or NODE_CHANGES
        self.t0 = time.monotonic()

    def _call(self, client, request, timeout=10.0):
        if not client.wait_for_service(timeout_sec=timeout):
            return None
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        return future.result() if done.wait(timeout) else None

    def serving(self, timeout=READY_TIMEOUT_S):
        """Whether the node's executor answers a service (lifecycle get_state) within
        ``timeout``: a node streams from its constructor on (autostart), before its executor and
        that executor's threads exist, so the soak's first thread count waits for this."""
        from lifecycle_msgs.srv import GetState
        return self._call(self.get_state, GetState.Request(), timeout) is not None

    def transition(self, label, transition_id, expected, t0):
        from lifecycle_msgs.srv import ChangeState
        req = ChangeState.Request()
        req.transition.id = transition_id
        before = time.time_ns()
        if label == 'deactivate' and expected:
            self.windows.append([before - int(IN_FLIGHT_S * 1e9), None])
        res = self._call(self.change, req)
        got = None if res is None else bool(res.success)
        if label == 'activate' and expected and self.windows and self.windows[-1][1] is None:
            self.windows[-1][1] = time.time_ns()
        self._record(t0, f'lifecycle {label}', expected, got)

    def parameter(self, name, value, expected, t0):
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        res = self._call(self.params, req)
        got = None if res is None else bool(res.results[0].successful)
        self._record(t0, f'parameter {name}={value!r}', expected, got)

    def _record(self, t0, what, expected, got):
        self.log.append((time.monotonic() - t0, what, expected, got))
        if got is not expected:
            self.failures.append(f'{time.monotonic() - t0:7.1f} s {what}: expected '
                                 f'{"success" if expected else "refusal"}, got '
                                 f'{"no answer" if got is None else "success" if got else "refusal"}')

    def run(self, t0, transition_period, parameter_period, proc):
        self.t0 = t0                 # monotonic s: the log's times count from here
        changes = self.changes
        k_t = k_p = 0
        next_t, next_p = t0 + transition_period, t0 + parameter_period
        while not self.stop.wait(0.05) and proc.poll() is None:
            now = time.monotonic()
            if now >= next_t:
                for request in self.steps[k_t % len(self.steps)]:
                    self.transition(*request, t0)
                k_t, next_t = k_t + 1, now + transition_period
            elif now >= next_p:
                self.parameter(*changes[k_p % len(changes)], t0)
                k_p, next_p = k_p + 1, now + parameter_period
        if self.windows and self.windows[-1][1] is None:     # left inactive: finish the window
            self.transition('activate', 3, True, t0)
            if self.windows[-1][1] is None:
                self.windows[-1][1] = time.time_ns()


class NodeDiagnostics:
    """The last /diagnostics key/values of the node (its own counters: input_lost, record_*)."""

    PEAKS = ('record_pending', 'record_pending_bytes')      # also their largest value seen

    def __init__(self, node, name):
        from diagnostic_msgs.msg import DiagnosticArray
        self.values, self.peaks = {}, {}
        self._prefix = f'{name}:'
        node.create_subscription(DiagnosticArray, '/diagnostics', self._on_array, 10)

    def _on_array(self, msg):
        for status in msg.status:
            if status.name.startswith(self._prefix):
                self.values = {kv.key: kv.value for kv in status.values}
                for key in self.PEAKS:
                    if self.values.get(key, '').isdigit():
                        self.peaks[key] = max(self.peaks.get(key, 0), int(self.values[key]))


def publish(pub, states, rate, seconds, sent, on_tick, alive):
    """Publish at ``rate`` for ``seconds``; ``on_tick(k, lag_s)`` once a second with how late the
    loop is; stop early (within a second) once ``alive()`` is false."""
    period, t0 = 1.0 / rate, time.monotonic()
    per_second = max(1, int(rate))
    for k in range(int(seconds * rate)):
        if k % per_second == 0:
            if not alive():
                return
            on_tick(k, max(0.0, time.monotonic() - (t0 + k * period)))
        stamp = time.time_ns()
        pub.publish(platform_state_msg(states[k % len(states)], stamp))
        if sent is not None:
            sent.append(stamp)
        delay = t0 + (k + 1) * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)


def wait_until_answering(client, states, rate, proc):
    """Publish until the node answers (it loaded its model and is active), not counted; False
    if it does not within READY_TIMEOUT_S or exits."""
    end = time.monotonic() + READY_TIMEOUT_S
    while not client.rx and time.monotonic() < end and proc.poll() is None:
        publish(client.pub, states, rate, 0.5, None, lambda *_: None, lambda: proc.poll() is None)
    answering = bool(client.rx)
    time.sleep(0.5)
    client.rx.clear()
    client.rx_dds.clear()
    return answering


def run_phase(args, states, recording):
    import domain_coordinator
    bag = os.path.join(tempfile.mkdtemp(prefix='pkm_soak_'), 'soak.mcap') if recording else ''
    label = 'recording' if recording else 'no recording'
    cmd = node_command(args, 'pkm_dynamics.ros.node', 'recording' if recording else 'plain') + [
        '--ros-args', '-p', f'robot:={args.robot}']
    if recording:
        cmd += ['-p', f'record_path:={bag}']
    with domain_coordinator.domain_id() as domain:
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
        proc = subprocess.Popen(cmd, env=env)
        client = Client(domain, 'soak_client')
        diagnostics = NodeDiagnostics(client.node, 'pkm_dynamics')
        control = Control(client.node, 'pkm_dynamics', recording, args.invalid_transitions)
        result = {'alive': False, 'label': label}
        try:
            if not (wait_until_answering(client, states, args.rate, proc) and control.serving()):
                print(f'{label}: the node did not answer within {READY_TIMEOUT_S:g} s', flush=True)
            else:
                result.update(stream(args, client, control, proc, label, states, diagnostics,
                                     'recording' if recording else 'plain'))
                result['alive'] = proc.poll() is None
        finally:
            result.update(end_phase(proc, recording, label, result))
            client.stop()
    if recording:
        report_recording(bag)
    return result


def end_phase(proc, recording, label, result):
    """Stop the node: kill -9 while recording (what does the recording keep?), else SIGINT."""
    if proc.poll() is not None:
        print(f'{label}: the node DIED (exit status {proc.returncode})')
        return {'alive': False, 'exit': proc.returncode}
    if recording:
        time.sleep(1.5)                      # the node flushes its recording once a second
        proc.kill()
        proc.wait()
        return {}
    proc.send_signal(signal.SIGINT)
    try:
        return {'exit': proc.wait(timeout=30)}
    except subprocess.TimeoutExpired:
        proc.kill()
        return {'exit': 'hung'}


def stream(args, client, control, proc, label, states, diagnostics, phase):
    sent, ticks = [], []
    t0 = time.monotonic()

    def tick(k, lag):
        rss, threads = proc_status(proc.pid)
        ticks.append({'t': k / args.rate, 'wall_ns': time.time_ns(), 'rss': rss,
                      'threads': threads, 'thread_names': thread_names(proc.pid),
                      'node_wait': cpu_wait_s(proc.pid),
                      'own_wait': cpu_wait_s(os.getpid()), 'lag': lag})
    print(f'soak: {args.robot} at {args.rate:g} Hz for {args.minutes:g} min, {label}, lifecycle '
          f'request every {args.transition_period:g} s, parameter change every '
          f'{args.parameter_period:g} s', flush=True)
    ctl = threading.Thread(target=control.run, args=(t0, args.transition_period,
                                                     args.parameter_period, proc), daemon=True)
    ctl.start()
    publish(client.pub, states, args.rate, args.minutes * 60, sent, tick, lambda: proc.poll() is None)
    control.stop.set()
    ctl.join(timeout=30)
    time.sleep(2.0)
    tick(len(sent), 0.0)
    return report(args, sent, client, ticks, control, diagnostics.values, diagnostics.peaks, phase)


def report(args, sent, client, ticks, control, node_values, node_peaks, phase):
    """Print the phase's tables; the numbers the verdict needs."""
    rx, rx_dds = dict(client.rx), dict(client.rx_dds)     # the receiver may still be adding
    windows = [(a, b if b is not None else float('inf')) for a, b in control.windows]
    outside = [s for s in sent if not any(a <= s <= b for a, b in windows)]
    starved = starved_seconds(ticks, receiver_lags(rx, rx_dds))
    lost = [s for s in outside if s not in rx]
    lost_starved = {s for s in lost if under_starvation(s, starved)}
    per_minute = int(60 * args.rate)
    print(f'{"minute":>8} {"sent":>8} {"answered":>8} {"lost":>6} {"starved":>8} '
          f'{"median ms":>9} {"p99 ms":>8} {"max ms":>8}')
    for m in range(0, len(outside), per_minute):
        chunk = outside[m:m + per_minute]
        print(latency_line(str(m // per_minute + 1), chunk, rx,
                           sum(1 for s in chunk if s in lost_starved)), flush=True)
    print(latency_line('total', outside, rx, len(lost_starved)) + '   (outside the inactive windows)')
    span = max(1e-9, (ticks[-1]['wall_ns'] - ticks[0]['wall_ns']) / 1e9) if len(ticks) > 1 else float('nan')
    print(f'CPU wait per second: node {(ticks[-1]["node_wait"] - ticks[0]["node_wait"]) / span * 1e3:.0f} ms, '
          f'this process {(ticks[-1]["own_wait"] - ticks[0]["own_wait"]) / span * 1e3:.0f} ms; '
          f'worst publishing lag {max(t["lag"] for t in ticks) * 1e3:.0f} ms; starved seconds '
          f'{len(starved)} of {len(ticks)}; load average {os.getloadavg()[0]:.2f}')
    inside = len(sent) - len(outside)
    print(f'inactive windows: {len(windows)}, {inside} samples sent inside')
    refused = sum(1 for *_, exp, got in control.log if exp is False and got is False)
    print(f'control: {len(control.log)} requests, {refused} refused as expected, '
          f'{len(control.failures)} not as expected')
    for line in control.failures[:10]:
        print('   ', line)
    keys = ('samples_in', 'samples_out', 'input_lost', 'record_errors', 'record_written',
            'record_pending', 'record_pending_bytes', 'record_dropped')
    print('node /diagnostics: ' + (', '.join(f'{k} {node_values[k]}' for k in keys if k in node_values)
                                   or 'none received')
          + ''.join(f', largest {k} {v}' for k, v in node_peaks.items()))
    return {'lost': len(lost), 'lost_starved': len(lost_starved), 'control_failures':
            len(control.failures), **rss_report(args, ticks, phase)}


def rss_report(args, ticks, phase):
    start = 60.0 if args.minutes > 1.5 else args.minutes * 30.0
    if args.probe:
        warm = [t['wall_ns'] for t in ticks if t['t'] >= start]
        probe_report(probe_path(args, phase), warm[0] if warm else ticks[-1]['wall_ns'])
    growth = growth_per_hour([(t['t'], t['rss']) for t in ticks], start)
    judged = args.minutes * 60.0 - start >= RSS_MIN_SPAN_S
    shown = [t for t in ticks if int(t['t']) % 10 == 0 or t is ticks[-1]]
    print('node RSS MB: ' + ', '.join(f'{t["t"]:.0f}s {t["rss"]:.1f}' for t in shown))
    threads = [t['threads'] for t in ticks if t['threads']]
    print(f'RSS growth after {start:.0f} s: {growth:+.2f} MB/h (target < {RSS_GROWTH_TARGET:g}'
          f'{"" if judged else f"; not judged: under {RSS_MIN_SPAN_S:.0f} s after the warm-up"}); '
          f'threads {threads[0] if threads else "?"} at start -> {threads[-1] if threads else "?"} '
          f'at end (max {max(threads, default=0)}; by name: '
          f'{threads_changed(ticks[0].get("thread_names", {}), ticks[-1].get("thread_names", {}))})')
    return {'growth': growth, 'growth_judged': judged,
            'threads': (threads[0], threads[-1]) if threads else None}


def report_recording(bag):
    from pkm_dynamics.bags.reader import read_bag
    from pkm_dynamics.core.errors import PkmDynamicsError
    try:
        b = read_bag(bag, allow_truncated=True)
    except (PkmDynamicsError, OSError) as exc:
        print(f'after kill -9: the recording cannot be read: {exc}')
        return
    print(f'after kill -9: {os.path.getsize(bag)} bytes, complete={b.complete}, '
          f'/platform/state {b.count("/platform/state")}, '
          f'/pkm_dynamics/joint_efforts {b.count("/pkm_dynamics/joint_efforts")} messages kept')


def verdict(r, strict):
    """(PASS/FAIL, the one-line summary of a phase)."""
    counted = r.get('lost', 0) if strict else r.get('lost', 0) - r.get('lost_starved', 0)
    growth, judged = r.get('growth', float('nan')), r.get('growth_judged', False)
    rss_ok = growth < RSS_GROWTH_TARGET if judged else True
    ok = ('lost' in r and counted == 0 and r['alive'] and rss_ok and r['control_failures'] == 0
          and r.get('exit', 0) == 0)
    threads = r.get('threads') or ('?', '?')
    return ok, (f'{r["label"]}: lost outside the inactive windows {r.get("lost", "?")} (under CPU '
                f'starvation {r.get("lost_starved", "?")}{", counted: --strict" if strict else ""}), '
                f'node alive at the end: {"yes" if r["alive"] else "NO"}, RSS growth '
                f'{growth:+.2f} MB/h{"" if judged else " (not judged: short run)"}, threads '
                f'{threads[0]} -> {threads[1]}, exit {r.get("exit", "kill -9")}: '
                f'{"PASS" if ok else "FAIL"}')


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--robot', default='6UPS')
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--minutes', type=float, default=10.0, help='per phase')
    ap.add_argument('--phases', default='recording,plain,sim',
                    help='comma-separated: recording (the node with record_path), plain (without), '
                         'sim (pkm_dynamics_sim)')
    ap.add_argument('--strict', action='store_true',
                    help='count the samples lost under CPU starvation too (a quiet machine)')
    ap.add_argument('--transition-period', type=float, default=4.0)
    ap.add_argument('--parameter-period', type=float, default=3.0)
    ap.add_argument('--no-invalid-transitions', dest='invalid_transitions', action='store_false')
    ap.add_argument('--probe', default='', metavar='DIR',
                    help='run each node under bench/soak_probe.py: RSS, thread names and the live '
                         'objects that grew, every --probe-period s, in DIR/<phase>.jsonl')
    ap.add_argument('--probe-period', type=float, default=20.0)
    ap.add_argument('--tracemalloc', action='store_true',
                    help='with --probe: also the source lines whose allocations grew (slower)')
    args = ap.parse_args(argv)
    phases = [p.strip() for p in args.phases.split(',') if p.strip()]
    unknown = set(phases) - {'recording', 'plain', 'sim'}
    if unknown or not phases:
        ap.error(f'--phases: unknown {sorted(unknown)} (recording, plain, sim)')
    model = load_model(args.robot)
    motion = smooth_trajectory(model.definition, model.values, duration=2000 / args.rate,
                               rate=args.rate)          # the library's built-in motion, 2000 states
    states = list(zip(*(a.tolist() for a in motion.arrays())))
    lines = []
    for phase in phases:
        if phase == 'sim':
            from soak_sim import run_sim_phase
            r = run_sim_phase(args, Control)
        else:
            r = run_phase(args, states, phase == 'recording')
        ok, line = verdict(r, args.strict) if phase != 'sim' else (r['ok'], r['line'])
        print('== ' + line, flush=True)
        lines.append((ok, line))
    print(f'== soak summary ({args.robot}, {args.rate:g} Hz, {args.minutes:g} min per phase'
          f'{", strict" if args.strict else ""}): '
          f'{"PASS" if all(ok for ok, _ in lines) else "FAIL"}')
    for ok, line in lines:
        print(f'   {line}')
    return 0 if all(ok for ok, _ in lines) else 1


if __name__ == '__main__':
    raise SystemExit(main())
