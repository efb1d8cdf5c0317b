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
    """bench/soak.py for half a minute per phase (recording, then not), lifecycle requests valid
    and invalid every 4 s and parameter changes every 3 s during the 1 kHz stream: every target
    met (0 lost outside the inactive windows, the node alive, RSS growth < 5 MB/h, the requests
    answered as expected, exit 0 on SIGINT)."""
    out = subprocess.run([sys.executable, str(ROOT / 'bench' / 'soak.py'), '--minutes', '0.5'],
                         capture_output=True, text=True, timeout=600, env=dict(os.environ))
    verdicts = [line for line in out.stdout.splitlines() if line.startswith('== ')]
    assert len(verdicts) == 2 and out.returncode == 0, '\n'.join(out.stdout.splitlines()[-40:])
    assert all(line.endswith('PASS') for line in verdicts), verdicts
