"""Soak test of pkm_dynamics_node (not part of make test): 6UPS at 1 kHz through the node, once
while it records (record_path) and once without, with lifecycle transitions (valid and invalid)
and parameter changes (accepted and refused) sent during the stream.

    python bench/soak.py [--minutes 10] [--rate 1000] [--robot 6UPS] [--recording both|on|off]
                         [--transition-period 4] [--parameter-period 3] [--no-invalid-transitions]

Each phase (``--minutes`` each) runs a node process on a private domain id. While this process
publishes platform/state at ``--rate``, a control thread sends, every ``--transition-period`` s,
the next lifecycle request of a cycle (configure/activate/deactivate in the wrong state, which the
node must refuse with success false and survive; deactivate then activate; without recording
also deactivate, cleanup, configure, activate), and every ``--parameter-period`` s a parameter
change (payload_mass and sync_tolerance, applied between two samples; a negative mass and the
read-only robot, which must be refused). Samples sent between a deactivate request and the
answer to the next activate are inside an inactive window and not expected back.

Prints per minute: sent, answered, lost, median/p99/max latency; per phase: the samples lost
outside the inactive windows (target 0), whether the node is alive at the end (target: yes), the
node's RSS growth per hour after the warm-up (a least-squares slope over the RSS taken every 10 s,
or 20 times per phase if shorter, after the first minute, or after the first half of a shorter
phase; target < 5 MB/h) and its thread count. The recording phase ends with kill -9 and counts
what the recording kept (read with allow_truncated=True); the other with SIGINT (target: exit 0).
Exit status 0 only if every target is met.
"""
import argparse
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
from pkm_dynamics import load_model  # noqa: E402
from pkm_dynamics.ros.messages import platform_state_msg  # noqa: E402
from pkm_dynamics.kinematics.trajectory import smooth_trajectory  # noqa: E402

RSS_GROWTH_TARGET = 5.0          # MB per hour after the warm-up
IN_FLIGHT_S = 0.02               # a sample sent this shortly before a deactivate may meet it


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


def growth_per_hour(samples, start):
    """Least-squares slope (MB/h) of (t, rss) samples with t >= start."""
    pts = [(t, r) for t, r, _ in samples if t >= start and r == r]
    if len(pts) < 3:
        return float('nan')
    mt = statistics.fmean(t for t, _ in pts)
    mr = statistics.fmean(r for _, r in pts)
    var = sum((t - mt) ** 2 for t, _ in pts)
    return 3600.0 * sum((t - mt) * (r - mr) for t, r in pts) / var if var else float('nan')


def _summary(label, sent, rx):
    lat = sorted((rx[s] - s) / 1e6 for s in sent if s in rx)
    p99 = lat[min(len(lat) - 1, int(0.99 * len(lat)))] if lat else float('nan')
    med = statistics.median(lat) if lat else float('nan')
    worst = lat[-1] if lat else float('nan')
    return f'{label:>8} {len(sent):8d} {len(lat):8d} {len(sent) - len(lat):6d} {med:9.3f} {p99:8.3f} {worst:8.1f}'


class Control:
    """Lifecycle requests and parameter changes to the node, from a thread of their own (the
    publishing loop never waits for a service); every request and its answer in ``log``."""

    def __init__(self, node, name, recording, invalid):
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState
        from rcl_interfaces.srv import SetParameters
        self.change = node.create_client(ChangeState, f'/{name}/change_state')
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

    def _call(self, client, request, timeout=10.0):
        if not client.wait_for_service(timeout_sec=timeout):
            return None
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _: done.set())
        return future.result() if done.wait(timeout) else None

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
        changes = [('payload_mass', 0.5, True), ('sync_tolerance', 0.001, True),
                   ('payload_mass', -1.0, False), ('robot', '3RRR', False),
                   ('payload_mass', 0.0, True), ('sync_tolerance', 0.0, True)]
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


def publish(pub, states, rate, seconds, sent, on_tick, alive):
    """Publish at ``rate`` for ``seconds``; stop early (within a second) once ``alive()`` is false."""
    period, t0 = 1.0 / rate, time.monotonic()
    for k in range(int(seconds * rate)):
        if k % int(rate) == 0 and not alive():
            return
        stamp = time.time_ns()
        pub.publish(platform_state_msg(states[k % len(states)], stamp))
        sent.append(stamp)
        on_tick(k)
        delay = t0 + (k + 1) * period - time.monotonic()
        if delay > 0:
            time.sleep(delay)


def run_phase(args, states, recording):
    import domain_coordinator
    bag = os.path.join(tempfile.mkdtemp(prefix='pkm_soak_'), 'soak.mcap') if recording else ''
    label = 'recording' if recording else 'no recording'
    cmd = [sys.executable, '-m', 'pkm_dynamics.ros.node', '--ros-args', '-p', f'robot:={args.robot}']
    if recording:
        cmd += ['-p', f'record_path:={bag}']
    with domain_coordinator.domain_id() as domain:
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
        proc = subprocess.Popen(cmd, env=env)
        client = Client(domain, 'soak_client')
        control = Control(client.node, 'pkm_dynamics', recording, args.invalid_transitions)
        result = {'alive': False}
        try:
            end = time.monotonic() + 60
            while client.pub.get_subscription_count() < 1 and time.monotonic() < end:
                time.sleep(0.05)
            result = stream(args, client, control, proc, label, states)
            result['alive'] = proc.poll() is None
        finally:
            if proc.poll() is not None:
                result['alive'], result['exit'] = False, proc.returncode
                print(f'{label}: the node DIED (exit status {proc.returncode})')
            elif recording:
                time.sleep(1.5)                      # the node flushes its recording once a second
                proc.kill()                          # kill -9: what did the recording keep?
                proc.wait()
            else:
                proc.send_signal(signal.SIGINT)
                try:
                    result['exit'] = proc.wait(timeout=30)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    result['exit'] = 'hung'
            client.stop()
    if recording:
        report_recording(bag)
    return result


def stream(args, client, control, proc, label, states):
    sent, rss = [], []
    sample_every = int(min(10.0, args.minutes * 3.0) * args.rate)   # >= 20 RSS samples per phase
    t0 = time.monotonic()

    def tick(k):
        if k % sample_every == 0:
            rss.append((k / args.rate,) + proc_status(proc.pid))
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
    rss.append((len(sent) / args.rate,) + proc_status(proc.pid))
    return report(args, sent, client.rx, rss, control)


def report(args, sent, rx, rss, control):
    per_minute = int(60 * args.rate)
    print(f'{"minute":>8} {"sent":>8} {"answered":>8} {"lost":>6} {"median ms":>9} {"p99 ms":>8} {"max ms":>8}')
    windows = [(a, b if b is not None else float('inf')) for a, b in control.windows]
    outside = [s for s in sent if not any(a <= s <= b for a, b in windows)]
    for m in range(0, len(outside), per_minute):
        print(_summary(str(m // per_minute + 1), outside[m:m + per_minute], rx), flush=True)
    print(_summary('total', outside, rx) + '   (outside the inactive windows)')
    lost = sum(1 for s in outside if s not in rx)
    inside = len(sent) - len(outside)
    answered_inside = sum(1 for s in sent if s in rx) - (len(outside) - lost)
    print(f'inactive windows: {len(windows)}, {inside} samples sent inside ({answered_inside} answered '
          f'anyway, in flight)')
    refused = sum(1 for *_, exp, got in control.log if exp is False and got is False)
    print(f'control: {len(control.log)} requests, {refused} refused as expected, '
          f'{len(control.failures)} not as expected')
    for line in control.failures[:10]:
        print('   ', line)
    start = 60.0 if args.minutes > 1.5 else args.minutes * 30.0
    growth = growth_per_hour(rss, start)
    print('node RSS MB: ' + ', '.join(f'{t:.0f}s {r:.1f}' for t, r, _ in rss))
    threads = [n for *_, n in rss if n]
    print(f'RSS growth after {start:.0f} s: {growth:+.2f} MB/h (target < {RSS_GROWTH_TARGET:g}); threads '
          f'{threads[0] if threads else "?"} -> {threads[-1] if threads else "?"} (max {max(threads, default=0)})')
    return {'lost': lost, 'growth': growth, 'control_failures': len(control.failures),
            'threads': (threads[0], threads[-1]) if threads else None}


def report_recording(bag):
    from pkm_dynamics.bags.reader import read_bag
    b = read_bag(bag, allow_truncated=True)
    print(f'after kill -9: {os.path.getsize(bag)} bytes, complete={b.complete}, '
          f'/platform/state {b.count("/platform/state")}, '
          f'/pkm_dynamics/joint_efforts {b.count("/pkm_dynamics/joint_efforts")} messages kept')


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--robot', default='6UPS')
    ap.add_argument('--rate', type=float, default=1000.0)
    ap.add_argument('--minutes', type=float, default=10.0, help='per phase')
    ap.add_argument('--recording', choices=('both', 'on', 'off'), default='both')
    ap.add_argument('--transition-period', type=float, default=4.0)
    ap.add_argument('--parameter-period', type=float, default=3.0)
    ap.add_argument('--no-invalid-transitions', dest='invalid_transitions', action='store_false')
    args = ap.parse_args(argv)
    model = load_model(args.robot)
    motion = smooth_trajectory(model.definition, model.values, duration=2000 / args.rate,
                               rate=args.rate)          # the library's built-in motion, 2000 states
    states = list(zip(*(a.tolist() for a in motion.arrays())))
    phases = {'both': (True, False), 'on': (True,), 'off': (False,)}[args.recording]
    verdicts = []
    for recording in phases:
        r = run_phase(args, states, recording)
        ok = (r['lost'] == 0 and r['alive'] and r['growth'] < RSS_GROWTH_TARGET
              and r['control_failures'] == 0 and r.get('exit', 0) == 0)
        verdicts.append(ok)
        print(f'== {"recording" if recording else "no recording"}: lost outside the inactive windows '
              f'{r["lost"]}, node alive at the end: {"yes" if r["alive"] else "NO"}, RSS growth '
              f'{r["growth"]:+.2f} MB/h, exit {r.get("exit", "kill -9")}: {"PASS" if ok else "FAIL"}',
              flush=True)
    return 0 if all(verdicts) else 1


if __name__ == '__main__':
    raise SystemExit(main())
