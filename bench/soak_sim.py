"""The simulator phase of bench/soak.py: pkm_dynamics_sim at ``--rate`` for ``--minutes``, with the
soak's lifecycle requests (valid and invalid) and run-time parameter changes (accepted and
refused), zero effort commands at 100 Hz (the platform then falls under gravity until the
simulation stops at a limit, an IK failure or the robot's reach, and holds) and ``~/reset``
every 5 s (back to home: it integrates again). Prints the states published per second outside the
inactive windows, the node's RSS growth per hour after the warm-up and its threads; passes when
the node is alive at the end, every request was answered as expected, no second outside the
inactive windows went without a state (unless CPU-starved, see soak.py), the RSS growth is under
target (judged as in soak.py) and SIGINT ends it with exit status 0. Every gap between two states
longer than GAP_NS outside the inactive windows is listed with the requests and resets around it.
"""
import os
import signal
import subprocess
import threading
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from soak import (cpu_wait_s, proc_status, rss_report, starved_seconds, thread_names,
                  under_starvation)
from soak_probe import node_command

SIM_CHANGES = [('rate', 500.0, True), ('rate', -1.0, False), ('command_timeout', 0.2, True),
               ('robot', '3RRR', False), ('command_timeout', -5.0, False), ('rate', None, True)]
RESET_PERIOD_S = 5.0
COMMAND_RATE = 100.0
GAP_NS = 200_000_000     # a gap between two states longer than this is listed with what was sent


class SimClient:
    """Counts the simulator's platform/state per wall second, sends zero effort commands, and
    calls ~/reset."""

    def __init__(self, domain, dof):
        from std_msgs.msg import Float64MultiArray
        from std_srvs.srv import Trigger
        from pkm_dynamics.ros.interfaces import PlatformState
        self.ctx = Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node('soak_sim_client', context=self.ctx)
        self.per_second = {}
        self.last_state_ns, self.gaps = None, []    # gaps: (wall ns, wall ns) > GAP_NS apart
        self.node.create_subscription(PlatformState, '/platform/state', self._on_state, 10, raw=True)
        self.commands = self.node.create_publisher(Float64MultiArray, '/effort_commands', 10)
        self.zero = Float64MultiArray(data=[0.0] * dof)
        self.reset = self.node.create_client(Trigger, '/pkm_dynamics_sim/reset')
        self.resets = 0
        self.reset_log = []          # (wall ns sent, wall ns answered or None)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.thread = threading.Thread(target=self.ex.spin, daemon=True)
        self.thread.start()

    def _on_state(self, _data):
        now = time.time_ns()
        second = now // 1_000_000_000
        self.per_second[second] = self.per_second.get(second, 0) + 1
        if self.last_state_ns is not None and now - self.last_state_ns > GAP_NS:
            self.gaps.append((self.last_state_ns, now))
        self.last_state_ns = now

    def call_reset(self):
        from std_srvs.srv import Trigger
        if self.reset.service_is_ready():
            entry = [time.time_ns(), None]
            self.reset_log.append(entry)
            self.reset.call_async(Trigger.Request()).add_done_callback(
                lambda future: self._on_reset(future, entry))

    def _on_reset(self, future, entry):
        entry[1] = time.time_ns()
        if future.result() is not None and future.result().success:
            self.resets += 1

    def stop(self):
        self.ex.shutdown()
        self.thread.join(timeout=10)
        self.node.destroy_node()
        rclpy.shutdown(context=self.ctx)


def drive(args, client, proc, ticks):
    """Zero commands at COMMAND_RATE, ~/reset every RESET_PERIOD_S, a tick per second."""
    t0 = time.monotonic()
    end, next_reset, k = t0 + args.minutes * 60.0, t0 + RESET_PERIOD_S, 0
    while time.monotonic() < end and proc.poll() is None:
        now = time.monotonic()
        if k % int(COMMAND_RATE) == 0:
            rss, threads = proc_status(proc.pid)
            ticks.append({'t': now - t0, 'wall_ns': time.time_ns(), 'rss': rss, 'threads': threads,
                          'thread_names': thread_names(proc.pid),
                          'node_wait': cpu_wait_s(proc.pid), 'own_wait': cpu_wait_s(os.getpid()),
                          'lag': max(0.0, now - (t0 + k / COMMAND_RATE))})
        client.commands.publish(client.zero)
        if now >= next_reset:
            client.call_reset()
            next_reset = now + RESET_PERIOD_S
        k += 1
        delay = t0 + k / COMMAND_RATE - time.monotonic()
        if delay > 0:
            time.sleep(delay)


def silent_seconds(client, ticks, windows, starved):
    """Wall seconds of the phase outside the inactive windows without a single state, and how
    many of them were starved."""
    if len(ticks) < 2:
        return [], 0
    first, last = ticks[0]['wall_ns'] // 10**9 + 1, ticks[-1]['wall_ns'] // 10**9 - 1
    silent = [s for s in range(first, last) if not client.per_second.get(s)
              and not any(a - 10**9 <= s * 10**9 <= b + 10**9 for a, b in windows)]
    return silent, sum(1 for s in silent if under_starvation(s * 10**9, starved))


def gap_context(client, ticks, control, windows, reach_s=1.0, most=20):
    """One line per gap between two states longer than GAP_NS outside the inactive windows (at
    most ``most``): when it began in the phase, how long it lasted, and the requests answered
    and the resets sent from ``reach_s`` before it to its end."""
    if not ticks:
        return []
    start_ns = ticks[0]['wall_ns']
    wall0_ns = time.time_ns() - time.monotonic_ns()     # control.log: monotonic s from control.t0
    lines = []
    for a, b in client.gaps:
        if any(w0 <= b and a <= w1 for w0, w1 in windows):
            continue
        lo, hi = a - reach_s * 1e9, b
        near = [f'{what}: {"ok" if got else "refused" if got is False else "unanswered"}'
                for at, what, _, got in control.log
                if lo <= wall0_ns + (control.t0 + at) * 1e9 <= hi]
        near += [f'reset sent {(sent - a) / 1e9:+.2f} s, answered after '
                 f'{(done - sent) / 1e9:.2f} s' if done else f'reset sent {(sent - a) / 1e9:+.2f} s, '
                 'unanswered' for sent, done in client.reset_log if lo <= sent <= hi]
        lines.append(f'gap of {(b - a) / 1e9:.2f} s without a state at {(a - start_ns) / 1e9:.1f} s; '
                     f'around it: {"; ".join(near) or "nothing sent"}')
    return lines[:most]


def run_sim_phase(args, control_class):
    import domain_coordinator
    from pkm_dynamics import load_model
    dof = load_model(args.robot).dof
    changes = [(n, float(args.rate) if v is None else v, ok) for n, v, ok in SIM_CHANGES]
    cmd = node_command(args, 'pkm_dynamics.ros.sim_node', 'sim') + [
        '--ros-args', '-p', f'robot:={args.robot}', '-p', f'rate:={float(args.rate)}']
    result = {'label': 'sim', 'alive': False}
    with domain_coordinator.domain_id() as domain:
        env = dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST', ROS_DOMAIN_ID=str(domain))
        proc = subprocess.Popen(cmd, env=env)
        client = SimClient(domain, dof)
        control = control_class(client.node, 'pkm_dynamics_sim', False, args.invalid_transitions,
                                changes)
        ticks = []
        try:
            end = time.monotonic() + 180
            while not client.per_second and time.monotonic() < end and proc.poll() is None:
                time.sleep(0.1)
            control.serving(max(0.0, end - time.monotonic()))   # its executor's threads run
            print(f'soak: pkm_dynamics_sim {args.robot} at {args.rate:g} Hz for {args.minutes:g} '
                  f'min, lifecycle and parameter traffic, ~/reset every {RESET_PERIOD_S:g} s',
                  flush=True)
            ctl = threading.Thread(target=control.run, args=(
                time.monotonic(), args.transition_period, args.parameter_period, proc), daemon=True)
            ctl.start()
            drive(args, client, proc, ticks)
            control.stop.set()
            ctl.join(timeout=30)
            result['alive'] = proc.poll() is None
        finally:
            result.update(stop_sim(proc))
            client.stop()
    return sim_report(args, result, client, ticks, control)


def stop_sim(proc):
    if proc.poll() is not None:
        return {'alive': False, 'exit': proc.returncode}
    proc.send_signal(signal.SIGINT)
    try:
        return {'exit': proc.wait(timeout=30)}
    except subprocess.TimeoutExpired:
        proc.kill()
        return {'exit': 'hung'}


def sim_report(args, result, client, ticks, control):
    windows = [(a, b if b is not None else float('inf')) for a, b in control.windows]
    starved = starved_seconds(ticks, {}) if ticks else set()
    silent, silent_starved = silent_seconds(client, ticks, windows, starved)
    counts = sorted(client.per_second.values())
    median = counts[len(counts) // 2] if counts else 0
    print(f'sim: states per second median {median} (rate {args.rate:g} Hz: a tick waits for the '
          f'last; a loaded machine slows the simulation, never coarsens it), seconds without a '
          f'state outside the inactive windows {len(silent)} (under CPU starvation '
          f'{silent_starved}), resets answered {client.resets}, inactive windows {len(windows)}')
    print(f'control: {len(control.log)} requests, {len(control.failures)} not as expected')
    for line in gap_context(client, ticks, control, windows):
        print('   ', line)
    for line in control.failures[:10]:
        print('   ', line)
    no_ticks = {'growth': float('nan'), 'growth_judged': False, 'threads': None}
    rss = rss_report(args, ticks, 'sim') if ticks else no_ticks
    counted = len(silent) - (0 if args.strict else silent_starved)
    rss_ok = rss['growth'] < 5.0 if rss['growth_judged'] else True
    ok = (result['alive'] and counted == 0 and not control.failures and rss_ok
          and result.get('exit') == 0 and bool(ticks))
    threads = rss['threads'] or ('?', '?')
    line = (f'sim: seconds without a state {len(silent)} (under CPU starvation {silent_starved}), '
            f'node alive at the end: {"yes" if result["alive"] else "NO"}, RSS growth '
            f'{rss["growth"]:+.2f} MB/h{"" if rss["growth_judged"] else " (not judged: short run)"}, '
            f'threads {threads[0]} -> {threads[1]}, exit {result.get("exit")}: '
            f'{"PASS" if ok else "FAIL"}')
    return {'ok': ok, 'line': line}
