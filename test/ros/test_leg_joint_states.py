"""~/leg_joint_states draws the closed chains: leg joints for every sample, and (at most 50 Hz)
the coupling-row angles under the URDF's joint names, so robot_state_publisher with the URDF of
`pkm-dynamics urdf` shows every leg meeting the platform.

Independent check: yourdfpy's forward kinematics of the URDF, fed only with what the node
published, must put the platform at the commanded pose and every leg's coupling point on it.
"""
import io
import time

import numpy as np
import pytest

from pkm_dynamics import load_model
from ros_helpers import state_msg, trajectory, wait_for

pytestmark = pytest.mark.ros
yourdfpy = pytest.importorskip("yourdfpy")

T0 = 1_700_000_000 * 10**9


@pytest.mark.parametrize("robot", ["6UPS"])
def test_published_joint_states_close_every_chain(harness_factory, robot):
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from pkm_dynamics.ros.interfaces import PlatformState
    from pkm_dynamics.export.urdf import urdf_text

    h = harness_factory(robot=robot)
    model = load_model(robot)
    got = []
    h.client.create_subscription(JointState, '/pkm_dynamics/leg_joint_states', got.append,
                                 QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    assert wait_for(lambda: h.node.outputs.legs.get_subscription_count() > 0)
    states = trajectory(model, 6, dt=0.05)
    pub = h.pub(PlatformState, '/platform/state')
    for k, s in enumerate(states):
        pub.publish(state_msg(s, T0 + k * 50_000_000))
        time.sleep(0.06)           # longer than the 50 Hz limit: every sample gets its angles
    stamp = lambda m: m.header.stamp.sec * 10**9 + m.header.stamp.nanosec  # noqa: E731
    assert wait_for(lambda: len({stamp(m) for m in got if not m.velocity}) >= 3, 20), len(got)

    urdf = yourdfpy.URDF.load(io.StringIO(urdf_text(model.definition, model.values)), load_meshes=False)
    c = model.definition.coupling_joint
    checked = 0
    for k, (pos, quat, *_rest) in enumerate(states):
        msgs = [m for m in got if stamp(m) == T0 + k * 50_000_000]
        legs = [m for m in msgs if m.velocity]
        coupling = [m for m in msgs if not m.velocity]
        if not (legs and coupling):
            continue
        cfg = dict(zip(legs[0].name, legs[0].position))
        cfg.update(zip(coupling[0].name, coupling[0].position))
        urdf.update_cfg(cfg)
        plat = urdf.get_transform("platform", "base")
        rot = _matrix(quat)
        assert np.abs(plat[:3, 3] - pos).max() < 1e-9 and np.abs(plat[:3, :3] - rot).max() < 1e-9
        for i, leg in enumerate(model.values.legs):
            b_urdf = urdf.get_transform(f"leg{i + 1}_link{c}", "base")[:3, 3]
            assert np.linalg.norm(b_urdf - (plat[:3, :3] @ leg.coupling + plat[:3, 3])) < 1e-9
        checked += 1
    assert checked >= 3
    assert h.node.stats.snapshot().get('coupling_angle_failures', 0) == 0


def _matrix(quat):
    from pkm_dynamics.core.rotations import quaternion_to_matrix
    return quaternion_to_matrix(quat)
