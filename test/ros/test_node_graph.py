"""What a ROS user sees of the node in the graph and through its lifecycle: unique node names,
remap rules that reach every input, repeated configure/cleanup without leaks, lifecycle
requests in the wrong state answered with success: false, exit statuses, `ros2 param dump`,
temporary files, regeneration across a cleanup, and the shutdown log."""
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from pkm_dynamics import load_model
from ros_helpers import state_msg, trajectory, wait_for, wait_matched

T0 = 1_700_000_000_000_000_000
HERE = Path(__file__).resolve().parent
INPUTS = ('platform/state', 'platform/pose', 'platform/twist', 'platform/accel')


def _context(domain, *ros_args):
    import rclpy
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx, domain_id=domain, args=['test', '--ros-args', *ros_args])
    return ctx


def _observer(ctx):
    """A node outside the node under test's global arguments (`-r __node:=...` renames every
    node of a context that uses them)."""
    import rclpy
    return rclpy.create_node('graph_observer', context=ctx, use_global_arguments=False)


def _names(observer):
    return sorted(n for n, ns in observer.get_node_names_and_namespaces() if n != 'graph_observer')


def _node(ctx, **params):
    from rclpy.parameter import Parameter
    from pkm_dynamics.ros.node import PkmDynamicsNode
    load_model(params.get('robot', '3RRR'))
    return PkmDynamicsNode(context=ctx, parameter_overrides=[Parameter(k, value=v)
                                                             for k, v in params.items()])


def _spin(ctx, *nodes):
    from conftest import Spinner
    spinner = Spinner(ctx)
    for n in nodes:
        spinner.add(n)
    return spinner.start()


def test_stream_nodes_take_unique_names_from_a_renamed_node(ros_domain):
    """Under `-r __node:=dyn1` (what a launch file's name= passes) every node of the process has
    a name of its own, all in the main node's namespace."""
    import rclpy
    ctx = _context(ros_domain, '-r', '__node:=dyn1', '-r', '__ns:=/arm1')
    node = observer = None
    try:
        node, observer = _node(ctx, robot='3RRR'), _observer(ctx)
        expected = ['dyn1', 'dyn1_stream', 'dyn1_stream_parts']
        assert wait_for(lambda: _names(observer) == expected, 10), _names(observer)
        assert {ns for n, ns in observer.get_node_names_and_namespaces()
                if n.startswith('dyn1')} == {'/arm1'}
        subs = observer.get_subscriptions_info_by_topic('/arm1/platform/state')
        assert [(s.node_name, s.node_namespace) for s in subs] == [('dyn1_stream', '/arm1')]
    finally:
        for n in (node, observer):
            if n is not None:
                getattr(n, 'close', n.destroy_node)()
        rclpy.shutdown(context=ctx)


def test_node_targeted_remaps_apply_to_every_input(ros_domain):
    """`-r pkm_dynamics:platform/state:=/robot1/state` targets the main node, and the inputs
    (subscriptions of the stream nodes) follow it: every input listens on the remapped name only,
    and a sample sent there is answered."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from pkm_dynamics.ros.interfaces import PlatformState
    remaps = []
    for topic in INPUTS:
        remaps += ['-r', f'pkm_dynamics:{topic}:=/robot1/{topic.split("/")[1]}']
    ctx = _context(ros_domain, *remaps)
    node = observer = spinner = None
    try:
        node, observer = _node(ctx, robot='3RRR'), _observer(ctx)
        for topic in INPUTS:
            remapped = '/robot1/' + topic.split('/')[1]
            assert wait_for(lambda: len(observer.get_subscriptions_info_by_topic(remapped)) == 1,
                            10), remapped
            assert observer.get_subscriptions_info_by_topic('/' + topic) == [], topic
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        efforts = []
        sub = observer.create_subscription(JointState, '/pkm_dynamics/joint_efforts',
                                           efforts.append, qos)
        pub = observer.create_publisher(PlatformState, '/robot1/state', qos)
        spinner = _spin(ctx, node, observer)
        wait_matched([pub, sub])
        pub.publish(state_msg(trajectory(load_model('3RRR'), 1)[0], T0))
        assert wait_for(lambda: len(efforts) == 1, 10)
    finally:
        if spinner is not None:
            spinner.stop()
        for n in (node, observer):
            if n is not None:
                getattr(n, 'close', n.destroy_node)()
        rclpy.shutdown(context=ctx)


def _own_threads():
    """Threads other than the MultiThreadedExecutor's pool (it grows lazily to num_threads)."""
    return sorted(t.name for t in threading.enumerate()
                  if not t.name.startswith('ThreadPoolExecutor'))


def test_configure_cleanup_ten_times_leaves_one_of_everything(ros_context, spinner):
    """Cleanup removes the stream's subscriptions and keeps its lane threads (idle; a thread
    made per configure grew RSS, see the cycles under traffic below); ten configure/cleanup
    cycles leave one node of each name, one thread per lane and one subscription per input."""
    from rclpy.lifecycle import TransitionCallbackReturn as R
    node = spinner.add(_node(ros_context, robot='3RRR', autostart=False))
    observer = spinner.add(_observer(ros_context))
    spinner.start()

    def subscriptions():
        return {t: len(observer.get_subscriptions_info_by_topic('/' + t)) for t in INPUTS}

    assert node.trigger_configure() == R.SUCCESS
    configured = _own_threads()
    assert {'pkm_dynamics_stream', 'pkm_dynamics_stream_parts'} <= set(configured)
    for k in range(10):
        assert node.trigger_cleanup() == R.SUCCESS, k
        assert wait_for(lambda: set(subscriptions().values()) == {0}, 5), subscriptions()
        assert _own_threads() == configured, k
        assert not node._runner.alive, k
        assert node.trigger_configure() == R.SUCCESS, k
    expected = ['pkm_dynamics', 'pkm_dynamics_stream', 'pkm_dynamics_stream_parts']
    assert wait_for(lambda: _names(observer) == expected, 5), _names(observer)
    assert wait_for(lambda: subscriptions() == {t: 1 for t in INPUTS}, 5), subscriptions()
    assert _own_threads() == configured
    assert node.trigger_activate() == R.SUCCESS and node.lifecycle_state == 'active'


def test_lifecycle_cycles_keep_rss_flat():
    """Deactivate-cleanup-configure-activate cycles keep RSS flat. Creating and destroying an
    rclpy node costs 0.1 MB that rcl/rmw keep (two stream nodes: 0.2-0.35 MB per cycle), so the
    bound (1.5 MB over cycles 10..40, 50 kB per cycle) catches a node made per cycle and stays
    well above the noise (about 0.1 MB). Measured in a process of its own."""
    out = subprocess.run([sys.executable, str(HERE / 'lifecycle_cycles.py'), '40'],
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    at = {r['cycle']: r for r in rows}
    growth_kib = at[40]['rss_kib'] - at[10]['rss_kib']
    assert growth_kib < 1536, growth_kib
    own = [[t for t in r['threads'] if not t.startswith('ThreadPoolExecutor')] for r in rows]
    assert own[9] == own[-1], (own[9], own[-1])


def test_lifecycle_cycles_under_1khz_traffic_keep_serving_and_rss_flat():
    """The same cycles while platform/state streams at 1 kHz (bench/soak.py's traffic): every
    cycle's lanes are alive with no executor death and no callback error, samples are answered
    after the last activate, and RSS stays within the bound of the cycles without traffic."""
    load_model('3RRR')          # generated here if needed: the node itself never generates
    out = subprocess.run([sys.executable, str(HERE / 'lifecycle_cycles.py'), '40', '3RRR',
                          '--rate', '1000'], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    final, cycles = rows[-1], rows[:-1]
    bad = [r for r in cycles if not r['alive'] or r['dead_reason'] or r['errors']]
    assert not bad, bad[0]
    assert 'InvalidHandle' not in out.stderr
    assert final['answered_after_last_activate'] > 500, final
    at = {r['cycle']: r for r in cycles}
    growth_kib = at[40]['rss_kib'] - at[10]['rss_kib']
    assert growth_kib < 1536, growth_kib
    own = [[t for t in r['threads'] if not t.startswith('ThreadPoolExecutor')] for r in cycles]
    assert own[9] == own[-1], (own[9], own[-1])


@pytest.mark.slow
def test_lifecycle_cycles_with_seconds_of_traffic_keep_rss_flat():
    """30 cycles with 2 s of 1 kHz traffic each (the soak's pattern, shortened). A lane thread
    made anew per cycle put the stream's allocations into another glibc malloc arena each time:
    +3.2 MB over cycles 10..30, flat with MALLOC_ARENA_MAX=2 (measured); the lanes keep their
    threads, and the bound is 1.5 MB."""
    load_model('3RRR')
    out = subprocess.run([sys.executable, str(HERE / 'lifecycle_cycles.py'), '30', '3RRR',
                          '--rate', '1000', '--hold', '2'], capture_output=True, text=True,
                         timeout=400)
    assert out.returncode == 0, out.stderr[-2000:]
    at = {r['cycle']: r for r in map(json.loads, out.stdout.splitlines()) if 'cycle' in r}
    assert all(r['alive'] and not r['dead_reason'] for r in at.values())
    growth_kib = at[30]['rss_kib'] - at[10]['rss_kib']
    assert growth_kib < 1536, growth_kib


def test_configures_on_several_threads_keep_rss_flat():
    """Cycles whose transitions run on four different threads (the executor workers that serve
    the lifecycle services). Loading the model compiles its generated module, and glibc keeps
    that peak in the malloc arena of the loading thread: about 5 MB for 6UPS per thread that
    ever loaded (measured), +15 MB here when each configure loaded on its own thread. The node
    loads on one thread of its own; the bound is 4 MB over the twelve cycles."""
    load_model('6UPS')
    out = subprocess.run([sys.executable, str(HERE / 'lifecycle_cycles.py'), '12', '6UPS',
                          '--threads', '4'], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    at = {r['cycle']: r for r in map(json.loads, out.stdout.splitlines())}
    growth_kib = at[12]['rss_kib'] - at[1]['rss_kib']
    assert growth_kib < 4096, growth_kib


class _Caller:
    """A client node with NodeHarness's service call (the node under test may be in another
    process)."""

    def __init__(self, ctx, spinner, node=None):
        import rclpy
        from conftest import NodeHarness
        self.call = NodeHarness.call.__get__(self)
        self.client, self._clients = rclpy.create_node('lifecycle_client', context=ctx), {}
        self.node = node if node is not None else self.client
        spinner.add(self.client)


def _change_state(h, name, label='', transition_id=0):
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    req = ChangeState.Request(transition=Transition(id=transition_id, label=label))
    return h.call(ChangeState, f'/{name}/change_state', req).success


def _get_state(h, name, timeout=60.0):
    from lifecycle_msgs.srv import GetState
    return h.call(GetState, f'/{name}/get_state', GetState.Request(),
                  timeout=timeout).current_state.label


def _wait_state(h, name, state, timeout=90.0):
    """Ask until ``state`` is reported: a request sent while the server has not yet matched
    the client's reply reader is never answered (DDS discovery), so each try is short."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            if _get_state(h, name, timeout=5.0) == state:
                return True
        except AssertionError:
            pass
        time.sleep(0.2)
    return False


# the transitions a primary state does not have, by label and by id (1 configure, 2 cleanup,
# 3 activate, 4 deactivate, 5/6/7 shutdown from unconfigured/inactive/active)
INVALID = {'unconfigured': (['cleanup', 'activate', 'deactivate'], [2, 3, 4, 6, 7]),
           'inactive': (['configure', 'deactivate'], [1, 4, 5, 7]),
           'active': (['configure', 'cleanup', 'activate'], [1, 2, 3, 5, 6])}


def _refuse_every_invalid_transition(h, name, node):
    from rclpy.lifecycle import TransitionCallbackReturn as R
    for state, step in (('unconfigured', node.trigger_configure),
                        ('inactive', node.trigger_activate), ('active', None)):
        labels, ids = INVALID[state]
        for label in labels:
            assert _change_state(h, name, label=label) is False, (state, label)
            assert _get_state(h, name) == state, (state, label)
        for tid in ids:
            assert _change_state(h, name, transition_id=tid) is False, (state, tid)
            assert _get_state(h, name) == state, (state, tid)
        if step is not None:
            assert step() == R.SUCCESS
    assert _change_state(h, name, label='deactivate') is True     # valid ones still work
    assert _get_state(h, name) == 'inactive'


def test_invalid_lifecycle_requests_answer_false_and_the_node_runs_on(harness_factory):
    """Every transition that is invalid in the current state (configure on the active node,
    ...), by label and by id, answers success: false; rclpy 7.1.6 raises RCLError in the
    change_state callback there (rclpy#1209), which must not reach the executor."""
    from pkm_dynamics.ros.interfaces import EvaluateInverseDynamics
    h = harness_factory(robot='3RRR', autostart=False)
    _refuse_every_invalid_transition(h, 'pkm_dynamics', h.node)
    req = EvaluateInverseDynamics.Request(state=state_msg(trajectory(load_model('3RRR'), 1)[0], T0))
    assert h.call(EvaluateInverseDynamics, '/pkm_dynamics/evaluate', req).status == 0


def test_invalid_lifecycle_requests_never_end_the_sim_node(ros_context, spinner):
    from test_sim_node import _make_sim
    sim = spinner.add(_make_sim(ros_context, autostart=False))
    h = _Caller(ros_context, spinner, sim)
    spinner.start()
    _refuse_every_invalid_transition(h, 'plant/pkm_dynamics_sim', sim)
    assert spinner.thread.is_alive()


def _env(domain):
    return dict(os.environ, ROS_DOMAIN_ID=str(domain))


@pytest.mark.parametrize('module,name,sig', [('node', 'pkm_dynamics', signal.SIGTERM),
                                              ('sim_node', 'pkm_dynamics_sim', signal.SIGINT)])
def test_executables_survive_invalid_requests_and_exit_zero_when_asked(
        ros_context, ros_domain, spinner, module, name, sig):
    """The process after an invalid request: still serving, and a requested stop exits 0."""
    load_model('3RRR')
    proc = subprocess.Popen([sys.executable, '-m', f'pkm_dynamics.ros.{module}', '--ros-args',
                             '-p', 'robot:=3RRR', '--log-level', 'info'], env=_env(ros_domain),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        h = _Caller(ros_context, spinner)
        spinner.start()
        assert _wait_state(h, name, 'active')
        assert _change_state(h, name, transition_id=1) is False       # configure
        assert _change_state(h, name, transition_id=3) is False       # activate
        assert _change_state(h, name, label='configure') is False
        time.sleep(0.5)
        assert proc.poll() is None and _get_state(h, name) == 'active'
        proc.send_signal(sig)
        assert proc.wait(timeout=30) == 0, proc.stderr.read()[-2000:]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


EXECUTOR_DIES = '''
import sys, threading
import rclpy
from rclpy.node import Node
from pkm_dynamics.ros.stream import run_node_process

class Failing(Node):
    def __init__(self):
        super().__init__("failing")
        self.create_timer(0.05, self.tick)
        self.n = 0
        self.close = self.destroy_node

    def tick(self):
        self.n += 1
        if self.n == 3:
            if sys.argv[1] == "raise":
                raise RuntimeError("a callback raised into the executor")
            rclpy.shutdown()

sys.exit(run_node_process("failing", Failing))
'''


@pytest.mark.parametrize('how,status', [('raise', 1), ('shutdown', 0)])
def test_exit_status_says_whether_the_stop_was_requested(ros_domain, how, status):
    """The executables' main loop (stream.run_node_process): an executor that ends by itself
    exits 1 (a launch file's respawn sees the failure); rclpy shut down exits 0."""
    out = subprocess.run([sys.executable, '-c', EXECUTOR_DIES, how], env=_env(ros_domain),
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == status, out.stderr[-2000:]
    if status:
        assert 'stopped unrequested' in out.stderr and 'a callback raised' in out.stderr


def test_param_dump_lists_every_parameter(harness_factory):
    """`ros2 param dump /pkm_dynamics` (ros2cli ros2param/verb/dump.py) calls list_parameters,
    then get_parameters with every listed name, and prints the values it gets back; a single
    parameter without a value makes get_parameters answer nothing, and the dump prints
    `ros__parameters: {}`. The same two service calls stand in for the CLI (not installed)."""
    from rcl_interfaces.msg import ParameterType
    from rcl_interfaces.srv import GetParameters, ListParameters
    from pkm_dynamics.ros.params import PARAMETERS
    h = harness_factory(robot='3RRR')
    names = sorted(h.call(ListParameters, '/pkm_dynamics/list_parameters',
                          ListParameters.Request()).result.names)
    assert set(PARAMETERS) <= set(names)
    values = h.call(GetParameters, '/pkm_dynamics/get_parameters',
                    GetParameters.Request(names=names)).values
    assert len(values) == len(names)
    assert all(v.type != ParameterType.PARAMETER_NOT_SET for v in values), [
        n for n, v in zip(names, values) if v.type == ParameterType.PARAMETER_NOT_SET]
    joint_names = values[names.index('joint_names')]
    assert joint_names.type == ParameterType.PARAMETER_STRING_ARRAY
    assert list(joint_names.string_array_value) == []


def test_no_temporary_files_outlive_the_node(ros_context, tmp_path, monkeypatch):
    """No pkm_dynamics_requests_* folder outlives the node: it is made only for a definition
    sent as text, and removed with the node."""
    import tempfile
    from pkm_dynamics.ros import regen
    from pkm_dynamics.ros.interfaces import RegenerateModel
    from test_node_regenerate import heavier_3rrr_text
    monkeypatch.setattr(tempfile, 'tempdir', str(tmp_path))
    node = _node(ros_context, robot='3RRR', allow_regeneration=True)
    assert list(tmp_path.iterdir()) == []

    def refuse(*args, **kwargs):
        assert len(list(tmp_path.glob('pkm_dynamics_requests_*/*.yaml'))) == 1
        raise regen.RegenError('stood in for a failed generation')
    monkeypatch.setattr(regen, 'generate', refuse)
    req = RegenerateModel.Request(definition_yaml=heavier_3rrr_text(4.0), activate=True)
    res = node._regen.handle(req, RegenerateModel.Response)
    assert not res.success and 'stood in' in res.message
    node.close()
    assert list(tmp_path.iterdir()) == []


def test_regenerate_with_activate_across_a_cleanup_is_refused_clearly(harness_factory,
                                                                      monkeypatch):
    """A cleanup during the generation: the reply says the model is not activated and why
    (REFUSED), never an exception text; the node configures again."""
    from rclpy.lifecycle import TransitionCallbackReturn as R
    from pkm_dynamics.ros import regen
    from pkm_dynamics.ros.interfaces import RegenerateModel
    h = harness_factory(robot='3RRR', allow_regeneration=True)

    def generate_then_cleanup(*args, **kwargs):
        assert h.node.trigger_deactivate() == R.SUCCESS
        assert h.node.trigger_cleanup() == R.SUCCESS
        return {'model_path': 'stood-in', 'definition_sha256': '0' * 64}
    monkeypatch.setattr(regen, 'generate', generate_then_cleanup)
    req = RegenerateModel.Request(robot='3RRR', activate=True)
    res = h.call(RegenerateModel, '/pkm_dynamics/regenerate_model', req)
    assert not res.success and res.status == res.REFUSED and not res.active, res.message
    assert 'cleaned up' in res.message and 'Error' not in res.message, res.message
    assert h.node.lifecycle_state == 'unconfigured'
    assert h.node.trigger_configure() == R.SUCCESS


def test_shutdown_is_logged(ros_context, capfd):
    node = _node(ros_context, robot='3RRR')
    node.close()
    err = capfd.readouterr().err
    assert re.search(r'shutting down: \d+ samples in, \d+ out, \d+ rejected', err), err[-1000:]
    assert 'stopped' in err


def test_readme_parameter_table_is_the_declared_parameters():
    """The README's parameter table lists exactly the declared parameters, and every sentence
    that sends the reader to a parameter of the node names a declared one."""
    from pkm_dynamics.ros.params import PARAMETERS
    text = (HERE.parents[1] / 'README.md').read_text()
    table = text.split('### Parameters', 1)[1].split('\n\n', 1)[0]
    rows = [line for line in table.splitlines() if line.startswith('| `')]
    documented = [name for row in rows for name in re.findall(r'`([a-z_]+)`', row.split('|')[1])]
    assert sorted(documented) == sorted(PARAMETERS)
    assert len(documented) == len(set(documented))
    prose = ' '.join(text.split())
    for sentence in re.split(r'(?<=[.;])\s', prose):
        if re.search(r"node's parameter|see the parameter table", sentence):
            named = set(re.findall(r'`([a-z_]+)`', sentence))
            assert named & set(PARAMETERS), sentence
