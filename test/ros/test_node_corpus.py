"""The node corpus (test/corpus/ros/*.yaml): bad messages and service requests, fed to a running
node. Each case names the counter that must move (ros_message) or the status the reply must have
(ros_service); after every case the node must still answer a good sample."""
from pathlib import Path

import pytest
import yaml

from pkm_dynamics import load_model
from ros_helpers import state_msg, trajectory, wait_for
from ros_yaml import set_message_fields

CORPUS = Path(__file__).resolve().parents[1] / 'corpus' / 'ros'
CASES = {p.stem: yaml.safe_load(p.read_text()) for p in sorted(CORPUS.glob('*.yaml'))}


def _group(case):
    inp = case['input']
    return inp['robot'], tuple(sorted((inp.get('params') or {}).items()))


GROUPS = sorted({_group(c) for c in CASES.values()})


def _types():
    from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
    from trajectory_msgs.msg import MultiDOFJointTrajectory
    from pkm_dynamics.ros.interfaces import EvaluateInverseDynamics, PlatformState, RegenerateModel
    topics = {'platform/state': PlatformState, 'platform/pose': PoseStamped,
              'platform/twist': TwistStamped, 'platform/accel': AccelStamped,
              'platform/trajectory': MultiDOFJointTrajectory}
    return topics, {'evaluate': EvaluateInverseDynamics, 'regenerate_model': RegenerateModel}


def _counter(snapshot, name):
    if name in snapshot:
        return snapshot[name]
    return snapshot['rejected'][name[len('rejected_'):]]


def _alive(h, model, k):
    """A good sample is still answered (the node neither crashed nor stalled)."""
    from pkm_dynamics.ros.interfaces import PlatformState
    n = len(h.efforts)
    s = trajectory(model, 2)[1]
    h.pub(PlatformState, '/platform/state').publish(state_msg(s, 10**18 + k))
    return wait_for(lambda: len(h.efforts) > n, 10)


def _wire(typ, m):
    """What a case publishes: the message, or raw CDR bytes (``cdr_hex``, or the message's own
    serialization cut to ``truncate_to`` bytes): what a broken or foreign publisher can put on
    the wire of a raw subscription."""
    if 'cdr_hex' in m:
        return bytes.fromhex(m['cdr_hex'])
    msg = set_message_fields(typ(), m['message'])
    if 'truncate_to' in m:
        from rclpy.serialization import serialize_message
        return serialize_message(msg)[:m['truncate_to']]
    return msg


def _run_message_case(h, case, topics):
    name = case['expect']['counter']
    before = _counter(h.node.stats.snapshot(), name)
    for m in case['input']['messages']:
        typ = topics[m['topic']]
        h.pub(typ, '/' + m['topic']).publish(_wire(typ, m))
    return wait_for(lambda: _counter(h.node.stats.snapshot(), name) > before, 10)


def _run_service_case(h, case, services):
    inp = case['input']
    typ = services[inp['service']]
    req = set_message_fields(typ.Request(), inp['request'])
    pad = inp.get('padding')
    if pad:
        setattr(req, pad['field'], getattr(req, pad['field']) + pad['char'] * pad['count'])
    res = h.call(typ, '/pkm_dynamics/' + inp['service'], req)
    assert len(res.message) <= 500 and '\n' not in res.message
    return res.status == getattr(res, case['expect']['status']), res.message


def test_corpus_is_large_enough():
    assert len(CASES) >= 30
    for name, c in CASES.items():
        assert c['kind'] in ('ros_message', 'ros_service') and c['description'], name
        assert ('counter' in c['expect']) == (c['kind'] == 'ros_message'), name


@pytest.mark.parametrize('group', GROUPS, ids=lambda g: g[0] + ''.join(f'-{k}' for k, _ in g[1]))
def test_corpus_against_a_running_node(harness_factory, group):
    robot, params = group
    topics, services = _types()
    h = harness_factory(robot=robot, **dict(params))
    model = load_model(robot)
    failures = []
    for k, (name, case) in enumerate(CASES.items()):
        if _group(case) != group:
            continue
        if case['kind'] == 'ros_message':
            ok, detail = _run_message_case(h, case, topics), h.node.stats.snapshot()['rejected']
        else:
            ok, detail = _run_service_case(h, case, services)
        if not ok:
            failures.append(f'{name}: {detail}')
        if not _alive(h, model, k):
            failures.append(f'{name}: node no longer answers')
            break
    assert not failures, failures
