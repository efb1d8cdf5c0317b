"""pkm_dynamics/ros/process_memory.py: the node processes fix glibc's mmap threshold, so that a
large buffer freed once (a recording's chunk, about 0.6 MB a second) does not make every later
buffer of that size come from, and fragment, a malloc arena. Each case runs in a process of its
own (the setting is process-wide)."""
import json
import subprocess
import sys

import pytest

from pkm_dynamics.ros.process_memory import heap_kib

pytestmark = pytest.mark.skipif(heap_kib() is None, reason="glibc malloc only")

SCENARIO = """
import json, sys
from pkm_dynamics.ros.process_memory import fix_mmap_threshold, heap_kib
fixed = fix_mmap_threshold() if sys.argv[1] == 'fixed' else None
if sys.argv[1] == 'node':
    from pkm_dynamics.ros.stream import run_node_process
    def refuse():
        raise ValueError('not started')
    assert run_node_process('memory_probe', refuse, []) == 2
big = bytearray(4 << 20)           # mapped (over the threshold), then freed:
del big                            # glibc's own rule raises its threshold to 4 MiB here
before = heap_kib()['mapped']
chunk = bytearray(600 << 10)       # a recording chunk's size
print(json.dumps({'fixed': fixed, 'mapped_kib': heap_kib()['mapped'] - before}))
"""


def _run(mode):
    out = subprocess.run([sys.executable, "-c", SCENARIO, mode], capture_output=True, text=True,
                         timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    return json.loads(out.stdout)


def test_a_fixed_threshold_maps_every_large_buffer_after_a_large_free():
    dynamic, fixed = _run("dynamic"), _run("fixed")
    assert dynamic["mapped_kib"] == 0, dynamic      # glibc's default: from the arena
    assert fixed["fixed"] is True
    assert fixed["mapped_kib"] >= 600, fixed        # mapped: given back to the OS when freed


def test_the_node_executables_fix_it():
    """run_node_process (the main of pkm_dynamics_node and pkm_dynamics_sim), here with a node
    that refuses to start: the threshold is fixed all the same."""
    pytest.importorskip("rclpy")
    fixed = _run("node")
    assert fixed["mapped_kib"] >= 600, fixed
