"""The node with a 3T2R robot (test/robots/t2r/5RRRPR.yaml, the rotation about the tool axis fixed
by the legs): platform/state in, the library's efforts on ~/joint_efforts, the dependent torsion ψ
(R = R_in Rz(ψ)) on ~/tool_axis_torsion with the same stamp, and the coupling-row angles for a
viewer closed on the closed orientation (none fails)."""
from pathlib import Path

import numpy as np

from pkm_dynamics import load_model
from ros_helpers import state_msg, wait_for
from test_tool_axis_stream import samples, split     # the 3T2R samples of the stream-core test

T0 = 1_700_000_000_000_000_000
ROBOT = str(Path(__file__).resolve().parents[1] / 'robots' / 't2r' / '5RRRPR.yaml')


def _stamp(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def test_3t2r_robot_streams_efforts_and_the_dependent_torsion(harness_factory):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    from pkm_dynamics.ros.interfaces import PlatformState
    from ros_helpers import wait_matched
    h = harness_factory(robot=ROBOT)
    model = load_model(ROBOT)
    torsions, legs = [], []
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    subs = [h.client.create_subscription(JointState, '/pkm_dynamics/tool_axis_torsion', torsions.append, qos),
            h.client.create_subscription(JointState, '/pkm_dynamics/leg_joint_states', legs.append, qos)]
    wait_matched(subs)
    states = [split(v) for v in samples(model, 10, dt=0.03)]      # 30 ms apart: each gets coupling angles
    pub = h.pub(PlatformState, '/platform/state')
    for k, s in enumerate(states):
        pub.publish(state_msg(s, T0 + k * 5_000_000))
        assert wait_for(lambda: len(h.efforts) > k, 20)
    assert wait_for(lambda: len(torsions) >= len(states), 20)
    data = model.create_data()
    efforts = sorted(h.efforts, key=_stamp)
    torsions = sorted(torsions, key=_stamp)
    for k, (js, tj, s) in enumerate(zip(efforts, torsions, states)):
        r = model.inverse_dynamics(*s, data=data)
        assert _stamp(js) == _stamp(tj) == T0 + k * 5_000_000
        np.testing.assert_allclose(js.effort, r.actuator_efforts, rtol=1e-9, atol=1e-9)
        assert list(tj.name) == ['tool_axis_torsion'] and len(tj.position) == 1
        assert abs(tj.position[0] - float(r.dependent_rotation.torsion)) <= 1e-13
    assert max(abs(tj.position[0]) for tj in torsions) > 1e-4          # ψ is not zero on this path
    assert wait_for(lambda: any(m.position and not m.velocity for m in legs), 10)   # the coupling angles
    st = h.node.stats.snapshot()
    assert st['samples_out'] == len(states) and st['rejected_total'] == 0
    assert st.get('coupling_angle_failures', 0) == 0
