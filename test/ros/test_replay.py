"""Replay of the committed logs through the running node: the recorded platform/state messages
(raw CDR bytes, as ``ros2 bag play`` publishes them) in recorded order with their stamps; every
sample must be answered on ~/joint_efforts with the recorded expectation (≤ 1e-8 relative).

Publishing runs at most WINDOW messages ahead of the answers, so the node's KEEP_LAST input queue
never overflows and no sample is lost. Default: 3RRR and 6UPS with every sample, the other robots
with every 5th sample; ``-m slow`` replays every sample of every robot.
"""
from pathlib import Path

import numpy as np
import pytest

from ros_helpers import wait_for

BAGS = Path(__file__).resolve().parents[2] / 'bags'
ROBOTS = ('3RRR', '3RPR', 'delta', '4PRRR', '6UPS')
WINDOW = 40
TOL = 1e-8


def recorded(robot):
    """(raw PlatformState bytes in order, their stamps, expected efforts by stamp, names, info)."""
    from mcap.reader import make_reader
    from pkm_dynamics.bags.reader import STATE_TOPIC, efforts, read_bag

    path = BAGS / f'{robot}.mcap'
    bag = read_bag(path, topics={'/pkm_dynamics/joint_efforts'})
    rec = efforts(bag)
    with open(path, 'rb') as f:
        raw = [(m.log_time, bytes(m.data)) for _, _, m in make_reader(f).iter_messages(topics=[STATE_TOPIC])]
    return raw, rec, bag.info


def replay_through_node(harness_factory, robot, step):
    from pkm_dynamics.ros.interfaces import PlatformState
    from rclpy.serialization import deserialize_message
    from pkm_dynamics.bags.replay import relative_errors

    raw, rec, info = recorded(robot)
    assert info['robot'] == robot and len(raw) == len(rec.stamp_ns) == 1001
    raw = raw[::step]
    h = harness_factory(robot=info['robot'])
    assert h.node.stream.base.structure_sha256 == info['definition_sha256']
    pub = h.pub(PlatformState, '/platform/state')
    for k, (_, data) in enumerate(raw):
        assert wait_for(lambda: len(h.efforts) > k - WINDOW, 20), f'{robot}: node stalled at sample {k}'
        pub.publish(data)                          # the recorded bytes, unchanged
    assert wait_for(lambda: len(h.efforts) >= len(raw), 30), \
        f'{robot}: {len(h.efforts)} of {len(raw)} samples answered'
    st = h.node.stats.snapshot()
    assert st['samples_in'] == st['samples_out'] == len(raw) and st['rejected_total'] == 0
    # recorded order and stamps: the answers come back in publishing order with the input stamps
    sent = [deserialize_message(d, PlatformState).header.stamp for _, d in raw]
    got = [m.header.stamp for m in h.efforts]
    assert [(s.sec, s.nanosec) for s in got] == [(s.sec, s.nanosec) for s in sent]
    index = {int(s): i for i, s in enumerate(rec.stamp_ns)}
    rows = [index[s.sec * 10**9 + s.nanosec] for s in got]
    assert all(list(m.name) == rec.names for m in h.efforts)
    computed = np.array([m.effort for m in h.efforts])
    abs_err, rel = relative_errors(computed, rec.effort[rows])
    assert rel.max() <= TOL, f'{robot}: max relative error {rel.max():.2e} (sample {rel.max(1).argmax()})'
    np.testing.assert_allclose([m.position for m in h.efforts], rec.position[rows], rtol=0, atol=1e-9)
    assert np.ptp(computed, axis=0).max() > 1e-2          # a moving robot: the check is not vacuous
    return rel.max()


@pytest.mark.parametrize('robot, step', [('3RRR', 1), ('6UPS', 1), ('3RPR', 5), ('delta', 5), ('4PRRR', 5)])
def test_replay_bag_through_node(harness_factory, robot, step):
    replay_through_node(harness_factory, robot, step)


@pytest.mark.slow
@pytest.mark.parametrize('robot', ['3RPR', 'delta', '4PRRR'])
def test_replay_every_sample_through_node(harness_factory, robot):
    replay_through_node(harness_factory, robot, 1)


def test_replay_three_stamped_topics_through_node(harness_factory):
    """The same log through platform/pose + twist + accel (recorded bytes, recorded order)."""
    from mcap.reader import make_reader
    from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
    from pkm_dynamics.bags.replay import relative_errors
    _, rec, info = recorded('6UPS')
    topics = {'/platform/pose': PoseStamped, '/platform/twist': TwistStamped, '/platform/accel': AccelStamped}
    with open(BAGS / '6UPS.mcap', 'rb') as f:
        msgs = [(c.topic, bytes(m.data)) for _, c, m in make_reader(f).iter_messages(topics=list(topics))]
    assert len(msgs) == 3 * 1001
    msgs = [m for k, m in enumerate(msgs) if (k // 3) % 5 == 0]          # every 5th sample
    h = harness_factory(robot=info['robot'])
    pubs = {t: h.pub(ty, t) for t, ty in topics.items()}
    for k, (topic, data) in enumerate(msgs):
        assert wait_for(lambda: len(h.efforts) > k // 3 - WINDOW, 20)
        pubs[topic].publish(data)
    n = len(msgs) // 3
    assert wait_for(lambda: len(h.efforts) >= n, 30), f'{len(h.efforts)} of {n} answered'
    index = {int(s): i for i, s in enumerate(rec.stamp_ns)}
    rows = [index[m.header.stamp.sec * 10**9 + m.header.stamp.nanosec] for m in h.efforts]
    assert rows == list(range(0, 1001, 5))
    _, rel = relative_errors([m.effort for m in h.efforts], rec.effort[rows])
    assert rel.max() <= TOL
    assert h.node.stats.snapshot()['rejected_total'] == 0


def test_looped_playback_through_the_three_topics_keeps_working(harness_factory):
    """A bag played in a loop (`ros2 bag play --loop`) jumps back in time at every
    loop; the matcher restarts (rejected_time_jump) and goes on answering: per loop at most the
    first set is lost."""
    from mcap.reader import make_reader
    from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
    _, rec, info = recorded('3RRR')
    topics = {'/platform/pose': PoseStamped, '/platform/twist': TwistStamped,
              '/platform/accel': AccelStamped}
    with open(BAGS / '3RRR.mcap', 'rb') as f:
        msgs = [(c.topic, bytes(m.data)) for _, c, m in make_reader(f).iter_messages(topics=list(topics))]
    msgs = [m for k, m in enumerate(msgs) if (k // 3) % 10 == 0]     # every 10th sample
    n = len(msgs) // 3
    span = (rec.stamp_ns[-1] - rec.stamp_ns[0]) / 1e9
    assert span > 0.5, 'the log must be longer than the matcher max age for a real jump'
    h = harness_factory(robot=info['robot'])
    pubs = {t: h.pub(ty, t) for t, ty in topics.items()}
    for loop in range(3):
        for k, (topic, data) in enumerate(msgs):
            assert wait_for(lambda: len(h.efforts) > loop * (n - 1) + k // 3 - WINDOW, 20)
            pubs[topic].publish(data)
    # per jump the first set is lost; on a loaded machine up to two more sets per loop may be lost
    # (a triple whose parts arrive further apart than the matcher's age bound); a dead matcher
    # would lose ~2n
    allowed = 2 + 2 * 3
    assert wait_for(lambda: len(h.efforts) >= 3 * n - allowed, 30), (len(h.efforts), 3 * n)
    st = h.node.stats.snapshot()
    assert st['rejected']['time_jump'] == 2 and st['samples_out'] >= 3 * n - allowed
