"""The benchmarks still run end to end (tiny sizes; their numbers are not checked here, benchmarks
print them: README "Threads and performance", docs/scaling.md)."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.slow
@pytest.mark.parametrize('mode', [[], ['--split-receiver']], ids=['one-process', 'split-receiver'])
def test_bench_node_runs(mode):
    out = subprocess.run([sys.executable, str(ROOT / 'bench' / 'bench_node.py'), *mode, '--robot', '3RRR',
                          '--seconds', '0.5', '--repeat', '1', '--skip-executor-relay',
                          '--cpu-dma-latency', '-1', '--priority', '0', '--node-cpus', ''], capture_output=True, text=True, timeout=300,
                         env=dict(os.environ))
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert 'median of 1 runs' in out.stdout and 'lost 0' in out.stdout


@pytest.mark.slow
def test_bench_sweep_runs():
    out = subprocess.run([sys.executable, str(ROOT / 'bench' / 'bench_sweep.py'), '--designs', '40',
                          '--duration', '0.2', '--repeat', '1'], capture_output=True, text=True,
                         timeout=300)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert 'results identical to serial: True' in out.stdout


def test_benchmarks_import_no_test_helpers():
    """A benchmark runs from a checkout without the test tree on its path: it imports the
    library and its ROS package only (the motion: pkm_dynamics.kinematics.trajectory; the messages:
    pkm_dynamics.ros.messages)."""
    import ast
    test_modules = ({p.stem for p in (ROOT / 'test').rglob('*.py')}
                    | {p.parent.name for p in (ROOT / 'test').rglob('__init__.py')})   # and test packages
    for path in (ROOT / 'bench').glob('*.py'):
        tree = ast.parse(path.read_text())
        imported = {alias.name.split('.')[0] for node in ast.walk(tree)
                    if isinstance(node, ast.Import) for alias in node.names}
        imported |= {node.module.split('.')[0] for node in ast.walk(tree)
                     if isinstance(node, ast.ImportFrom) and node.module}
        assert not imported & test_modules, (path.name, imported & test_modules)
        assert "'test'" not in path.read_text(), path.name


@pytest.mark.slow
def test_soak_short_mode():
    """bench/soak.py for half a minute per phase (recording, not recording, the simulator),
    lifecycle requests valid and invalid every 4 s and parameter changes every 3 s during the
    1 kHz stream: every phase passes (0 lost outside the inactive windows but under CPU
    starvation, the node alive, the requests answered as expected, exit 0 on SIGINT; the RSS
    growth is printed, not judged, on so short a run) and the summary says PASS."""
    out = subprocess.run([sys.executable, str(ROOT / 'bench' / 'soak.py'), '--minutes', '0.5'],
                         capture_output=True, text=True, timeout=600, env=dict(os.environ))
    verdicts = [line for line in out.stdout.splitlines() if line.startswith('== ')]
    assert len(verdicts) == 4 and out.returncode == 0, '\n'.join(out.stdout.splitlines()[-40:])
    assert all(line.endswith('PASS') for line in verdicts), verdicts
    assert verdicts[-1].startswith('== soak summary')
    for phase in ('recording', 'no recording', 'sim'):
        line = next(v for v in verdicts if v.startswith(f'== {phase}:'))
        assert 'MB/h' in line and 'threads' in line and 'alive at the end: yes' in line


def _bench_module(name):
    import importlib
    sys.path.insert(0, str(ROOT / 'bench'))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(ROOT / 'bench'))


def test_bench_node_measures_default_and_realtime_settings_in_one_run():
    """Without options bench_node measures the machine default, then the README's real-time
    settings (pinned node, FIFO 50, PM QoS 0 us); any explicit option is a custom run; each
    setting is judged by its own p99 target (realtime: 1 ms; default: the relay's p99)."""
    bench = _bench_module('bench_node')
    names = [(n, c) for n, c in bench.settings_of(bench.parse_args([]))]
    assert [n for n, _ in names] == ['default', 'realtime']
    assert names[0][1] == {'cpu_dma_latency': -1, 'node_cpus': '', 'priority': 0}
    assert names[1][1] == {'cpu_dma_latency': 0, 'node_cpus': bench.last_cpu(), 'priority': 50}
    assert [n for n, _ in bench.settings_of(bench.parse_args(['--priority', '0']))] == ['custom']
    with pytest.raises(SystemExit):
        bench.parse_args(['--settings', 'default', '--priority', '0'])

    def row(label, median, p99):
        keys = {k: v for k in bench.COLUMNS for v in [median if 'median' in k else p99]}
        return {'label': label, 'lost': 0, 'cpu_us': 1.0, **keys}
    results = [row('relay', 0.4, 3.0), row('pkm_dynamics_node', 0.5, 2.5)]
    assert bench.verdict('default', results)[0] is True        # p99 no worse than the relay's
    assert bench.verdict('realtime', results)[0] is False      # p99 above 1 ms
    results[1] = row('pkm_dynamics_node', 0.5, 3.5)
    assert bench.verdict('default', results)[0] is False


def test_soak_tells_cpu_starvation_from_a_loss_of_its_own():
    """A second is starved when the node's threads (or the soak's) waited >= 0.2 s for a CPU or
    the publishing loop or the receiver lagged; a loss within 2 s of one counts as starved, any
    other loss is the node's."""
    soak = _bench_module('soak')
    second = 1_000_000_000
    ticks = [{'wall_ns': (100 + k) * second, 'node_wait': 0.05 * k + (0.5 if k >= 5 else 0.0),
              'own_wait': 0.0, 'lag': 0.0} for k in range(20)]
    starved = soak.starved_seconds(ticks, {})
    assert starved == {105}
    assert soak.under_starvation(107 * second, starved)
    assert not soak.under_starvation(110 * second, starved)
    assert soak.starved_seconds(ticks[:3], {112: 0.5}) == {112}
    assert soak.growth_per_hour([(t, 100.0 + t / 3600.0) for t in range(0, 600, 10)], 60) == \
        pytest.approx(1.0)
    assert soak.cpu_wait_s(os.getpid()) >= 0.0
