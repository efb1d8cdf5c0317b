"""~/regenerate_model: generation in a child process while the stream keeps running."""
import os
import threading
import time

import numpy as np
import pytest
import yaml

from pkm_dynamics import load_model
from pkm_dynamics.definition.load import resolve_robot
from ros_helpers import state_msg, trajectory, wait_for

T0 = 1_700_000_000_000_000_000


def regenerate(h, robot='', definition_yaml='', activate=True):
    from pkm_dynamics.ros.interfaces import RegenerateModel
    req = RegenerateModel.Request(robot=robot, definition_yaml=definition_yaml, activate=activate)
    return h.call(RegenerateModel, '/pkm_dynamics/regenerate_model', req, timeout=600)


def heavier_3rrr_text(mass):
    with open(resolve_robot('3RRR')) as f:
        d = yaml.safe_load(f)
    d['platform']['mass'] = mass
    return yaml.safe_dump(d, sort_keys=False)


def test_regeneration_while_streaming_loses_nothing_and_switches(harness_factory):
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR', allow_regeneration=True)
    old = load_model('3RRR')
    new = old.with_values(platform={'mass': 7.5})
    states = trajectory(old, 200, dt=0.005)
    pub = h.pub(PlatformState, '/platform/state')
    sent, stop = [], threading.Event()
    marks = {}

    def stream():                       # 200 Hz until told to stop (+ a tail after the swap)
        k, nxt = 0, time.monotonic()
        while not stop.is_set() or k < marks.get('stop_at', 10**9):
            pub.publish(state_msg(states[k % len(states)], T0 + k * 5_000_000))
            sent.append(k)
            k += 1
            nxt += 0.005
            time.sleep(max(0.0, nxt - time.monotonic()))
            if k > 6000:
                break

    th = threading.Thread(target=stream)
    th.start()
    try:
        assert wait_for(lambda: len(h.efforts) >= 40, 10)
        marks['request'] = len(sent)
        res = regenerate(h, definition_yaml=heavier_3rrr_text(7.5))
        marks['response'] = len(sent)
        marks['stop_at'] = len(sent) + 60
        stop.set()
    finally:
        stop.set()
        th.join()
    assert res.success, res.message
    assert res.model_path and len(res.definition_sha256) == 64
    assert res.generation_seconds > 0 and res.weighted_operations > 0
    r = h.node._runner
    assert wait_for(lambda: len(h.efforts) == len(sent), 20), (
        len(h.efforts), len(sent), h.node.stats.snapshot(), marks, r.alive, r.busy_since,
        r.errors, r.last_error, r.dead_reason)
    st = h.node.stats.snapshot()
    assert st['samples_in'] == st['samples_out'] == len(sent) and st['rejected_total'] == 0
    # every sample is computed entirely with the old or entirely with the new model, old first
    d_old, d_new = old.create_data(), new.create_data()
    which = []
    for js in sorted(h.efforts, key=lambda m: (m.header.stamp.sec, m.header.stamp.nanosec)):
        k = (js.header.stamp.sec * 10**9 + js.header.stamp.nanosec - T0) // 5_000_000
        s = states[k % len(states)]
        e_old = old.inverse_dynamics(*s, data=d_old).actuator_efforts
        e_new = new.inverse_dynamics(*s, data=d_new).actuator_efforts
        assert np.max(np.abs(e_old - e_new)) > 1e-3        # the two models are distinguishable
        if np.allclose(js.effort, e_old, rtol=1e-9, atol=1e-9):
            which.append(0)
        else:
            np.testing.assert_allclose(js.effort, e_new, rtol=1e-9, atol=1e-9)
            which.append(1)
    swap = which.index(1)
    assert which == [0] * swap + [1] * (len(which) - swap)
    assert marks['request'] <= swap <= marks['response'] + 5
    assert st['model_swaps'] == 1 and st['regenerations_ok'] == 1


def test_failing_regenerations_keep_the_old_model(harness_factory, tmp_path):
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR', allow_regeneration=True)
    model = load_model('3RRR')
    marker = tmp_path / 'pwned'
    injection = heavier_3rrr_text(2.5).replace(
        'mass: 2.5', f'mass: "__import__(\'os\').system(\'touch {marker}\')"')
    assert '__import__' in injection
    broken = heavier_3rrr_text(2.5).replace('coupling_joint: 3', 'coupling_joint: 9')
    assert broken != heavier_3rrr_text(2.5)
    cases = [
        dict(definition_yaml='name: x\n'),                  # incomplete
        dict(definition_yaml='{{{ not yaml'),
        dict(definition_yaml=injection),
        dict(definition_yaml=broken),
        dict(robot='no_such_robot'),
        dict(robot='--help'),
        dict(robot=''),
    ]
    for c in cases:
        res = regenerate(h, **c)
        assert not res.success, c
        assert 'current model stays' in res.message, res.message
    assert not marker.exists()
    st = h.node.stats.snapshot()
    assert st['regenerations_failed'] == len(cases) and st['model_swaps'] == 0
    # the stream still uses the old model
    s = trajectory(model, 2)[1]
    h.pub(PlatformState, '/platform/state').publish(state_msg(s, T0))
    assert wait_for(lambda: len(h.efforts) == 1)
    ref = model.inverse_dynamics(*s, data=model.create_data())
    np.testing.assert_allclose(h.efforts[0].effort, ref.actuator_efforts, rtol=1e-9, atol=1e-9)
    h.node.publish_diagnostics()
    assert wait_for(lambda: any('last failed' in kv.value for d in h.diagnostics
                                for kv in d.status[0].values))


def test_regenerate_other_robot_by_name(harness_factory):
    from pkm_dynamics.ros.interfaces import PlatformState
    h = harness_factory(robot='3RRR', allow_regeneration=True)
    res = regenerate(h, robot='3RPR', activate=False)
    assert res.success, res.message
    assert h.node.stats.snapshot()['model_swaps'] == 0
    res = regenerate(h, robot='6UPS', activate=True)
    assert res.success and res.active, res.message
    assert h.node.get_parameter('robot').value == '6UPS'     # robot shows the active model
    ups = load_model('6UPS')
    s = trajectory(ups, 2)[1]
    h.pub(PlatformState, '/platform/state').publish(state_msg(s, T0))
    assert wait_for(lambda: len(h.efforts) == 1)
    assert list(h.efforts[0].name) == list(ups.actuator_names)
    ref = ups.inverse_dynamics(*s, data=ups.create_data())
    np.testing.assert_allclose(h.efforts[0].effort, ref.actuator_efforts, rtol=1e-9, atol=1e-9)


def test_regeneration_is_off_by_default(harness_factory):
    from pkm_dynamics.ros.interfaces import RegenerateModel
    h = harness_factory(robot='3RRR')
    res = regenerate(h, robot='3RPR')
    assert res.status == RegenerateModel.Response.DISABLED and not res.success and not res.active


def test_paths_outside_definition_dirs_and_big_definitions_are_refused(harness_factory, tmp_path):
    """A readable non-definition file never comes back in the reply."""
    from pkm_dynamics.ros.interfaces import RegenerateModel
    R = RegenerateModel.Response
    secret = tmp_path / 'id_rsa'
    secret.write_text('-----BEGIN OPENSSH PRIVATE KEY-----\nSECRETLINE_0123456789\n' * 50)
    outside = tmp_path / '3RRR.yaml'                    # a valid definition, but not allowed
    outside.write_text(heavier_3rrr_text(3.0))
    h = harness_factory(robot='3RRR', allow_regeneration=True)
    for robot in (str(secret), '/etc/passwd', str(outside), '../../../../etc/passwd'):
        res = regenerate(h, robot=robot)
        assert res.status == R.REFUSED, (robot, res.message)
        assert 'SECRETLINE' not in res.message and 'root:' not in res.message
        assert len(res.message) <= 500 and '\n' not in res.message
    # inside definition_dirs but not a definition: the reply names key paths, never its text
    h.node._p['definition_dirs'] = h.node._p['definition_dirs'] + [str(tmp_path)]
    res = regenerate(h, robot=str(secret))
    assert res.status == R.INVALID_DEFINITION, res.message
    assert 'SECRETLINE' not in res.message and 'BEGIN' not in res.message, res.message
    big = 'name: x\n' + '#' * (1 << 20)
    res = regenerate(h, definition_yaml=big)
    assert res.status == R.REFUSED and 'larger than' in res.message
    res = regenerate(h, definition_yaml='name: x\nsecret: SECRETLINE_0123\n')
    assert res.status == R.INVALID_DEFINITION and len(res.message) <= 500


def test_second_concurrent_request_is_busy_and_timeout_kills_the_child(harness_factory):
    from pkm_dynamics.ros.interfaces import RegenerateModel
    R = RegenerateModel.Response
    h = harness_factory(robot='3RRR', allow_regeneration=True, regeneration_timeout=1.0)
    first = {}
    # 6UPS with new values: a fresh generation that takes longer than 1 s
    with open(resolve_robot('6UPS')) as f:
        d = yaml.safe_load(f)
    d['platform']['mass'] = 12.345
    text = yaml.safe_dump(d, sort_keys=False)
    th = threading.Thread(target=lambda: first.update(res=regenerate(h, definition_yaml=text)))
    th.start()
    assert wait_for(lambda: h.node.stats.regeneration.startswith('running'), 10)
    second = regenerate(h, robot='3RPR')
    th.join()
    assert second.status == R.BUSY, second.message
    assert first['res'].status == R.TIMEOUT, first['res'].message
    assert not first['res'].active
    again = regenerate(h, robot='')                            # the lock was released
    assert again.status == R.REFUSED, again.message


def test_memory_limit_fails_the_child_cleanly(harness_factory):
    from pkm_dynamics.ros.interfaces import RegenerateModel
    h = harness_factory(robot='3RRR', allow_regeneration=True, regeneration_memory_mib=64)
    res = regenerate(h, robot='3RPR')
    assert res.status == RegenerateModel.Response.FAILED and not res.active, res.message
    assert len(res.message) <= 500


def test_sigterm_stops_the_node_during_a_regeneration(ros_context, ros_domain):
    """The node process exits promptly on SIGTERM while its generator child runs (the child is
    killed, the executor's shutdown does not wait for the service callback)."""
    import signal
    import subprocess
    import sys
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from pkm_dynamics.ros.interfaces import RegenerateModel
    load_model('3RRR')
    with open(resolve_robot('6UPS')) as f:
        d = yaml.safe_load(f)
    d['platform']['mass'] = 23.456
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain))
    proc = subprocess.Popen([sys.executable, '-m', 'pkm_dynamics.ros.node', '--ros-args', '-p',
                             'robot:=3RRR', '-p', 'allow_regeneration:=true'], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    node = rclpy.create_node('sigterm_client', context=ros_context)
    ex = SingleThreadedExecutor(context=ros_context)
    ex.add_node(node)
    th = threading.Thread(target=ex.spin, daemon=True)
    th.start()
    try:
        cli = node.create_client(RegenerateModel, '/pkm_dynamics/regenerate_model')
        assert cli.wait_for_service(timeout_sec=30)
        cli.call_async(RegenerateModel.Request(definition_yaml=yaml.safe_dump(d)))
        time.sleep(1.0)                                    # the generator child is running
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        code = proc.wait(timeout=15)
        assert time.monotonic() - t0 < 10 and code == 0
    finally:
        if proc.poll() is None:
            proc.kill()
        ex.shutdown()
        th.join(timeout=10)
        node.destroy_node()
