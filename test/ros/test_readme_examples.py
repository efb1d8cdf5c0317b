"""Every example of the README's ROS section, executed per robot: the `ros2 service call` YAML
and the `ros2 topic pub` YAML through the CLI's YAML-to-message path (ros_yaml.py), and
`ros2 param set` (its value parsed as YAML, as the CLI does)."""
import re
import shlex
from pathlib import Path

import numpy as np
import pytest
import yaml

from pkm_dynamics import load_model
from ros_helpers import wait_for
from ros_yaml import message_from_yaml, set_message_fields

README = Path(__file__).resolve().parents[2] / 'README.md'
ROBOTS = ('3RRR', '3RPR', 'delta', '4PRRR', '6UPS')


def ros_section():
    text = README.read_text()
    start = text.index('## ROS 2 node')
    return text[start:text.index('<!-- ros:end -->', start)]


def commands(section):
    """The shell commands of the section's bash blocks (continuation lines joined, split with
    shell rules as the CLI receives them)."""
    out = []
    for block in re.findall(r'```bash\n(.*?)```', section, re.S):
        for line in block.replace('\\\n', ' ').splitlines():
            line = line.split(' #')[0].strip()
            if line.startswith('ros2 '):
                out.append(shlex.split(line))
    return out


def states_by_robot(section):
    rows = re.findall(r'^\| (\S+) \| `(\{.*\})` \|$', section, re.M)
    return {robot: yaml_text for robot, yaml_text in rows}


def test_the_section_has_every_example():
    sec = ros_section()
    kinds = {tuple(c[:3]) for c in commands(sec)}
    assert ('ros2', 'service', 'call') in kinds and ('ros2', 'topic', 'pub') in kinds
    assert ('ros2', 'param', 'set') in kinds
    assert set(states_by_robot(sec)) == set(ROBOTS)


@pytest.mark.parametrize('robot', ROBOTS)
def test_readme_examples_per_robot(harness_factory, robot):
    from pkm_dynamics.ros.interfaces import (INTERFACE_PACKAGE, EvaluateInverseDynamics,
                                             PlatformState)
    from rclpy.parameter import Parameter
    sec = ros_section()
    state_yaml = states_by_robot(sec)[robot]
    h = harness_factory(robot=robot)
    model = load_model(robot)
    for cmd in commands(sec):
        if cmd[:3] == ['ros2', 'service', 'call'] and cmd[3].endswith('/evaluate'):
            assert cmd[4] == f'{INTERFACE_PACKAGE}/srv/EvaluateInverseDynamics'
            text = cmd[5]
            if robot != '6UPS':    # the block shows the 6UPS state; the table the others
                text = '{state: ' + state_yaml + '}'
            else:
                assert yaml.safe_load(text) == {'state': yaml.safe_load(state_yaml)}
            req = message_from_yaml(EvaluateInverseDynamics.Request, text)
            res = h.call(EvaluateInverseDynamics, cmd[3], req)
            assert res.status == res.OK, (robot, res.message)
            st = req.state
            ref = model.inverse_dynamics(
                [st.pose.position.x, st.pose.position.y, st.pose.position.z],
                [st.pose.orientation.x, st.pose.orientation.y, st.pose.orientation.z,
                 st.pose.orientation.w],
                [st.twist.linear.x, st.twist.linear.y, st.twist.linear.z],
                [st.twist.angular.x, st.twist.angular.y, st.twist.angular.z],
                [st.accel.linear.x, st.accel.linear.y, st.accel.linear.z],
                [st.accel.angular.x, st.accel.angular.y, st.accel.angular.z],
                data=model.create_data())
            np.testing.assert_allclose(res.actuators.effort, ref.actuator_efforts, rtol=1e-9, atol=1e-9)
        elif cmd[:3] == ['ros2', 'topic', 'pub']:
            assert cmd[-2] == f'{INTERFACE_PACKAGE}/msg/PlatformState'
            msg = set_message_fields(PlatformState(), yaml.safe_load(state_yaml))
            n = len(h.efforts)
            h.pub(PlatformState, cmd[-3]).publish(msg)
            assert wait_for(lambda: len(h.efforts) == n + 1), (robot, h.node.stats.snapshot())
        elif cmd[:3] == ['ros2', 'param', 'set']:
            assert cmd[3] == '/pkm_dynamics'
            res = h.node.set_parameters([Parameter(cmd[4], value=yaml.safe_load(cmd[5]))])[0]
            assert res.successful, (robot, cmd, res.reason)
    assert h.node.stats.snapshot()['rejected_total'] == 0
