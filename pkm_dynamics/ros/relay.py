"""Trivial relay node (the middleware baseline of bench/bench_node.py): subscribe platform/state,
copy the header into a JointState of the same size as the real output, publish on
~/joint_efforts with the same QoS as pkm_dynamics_node. No dynamics.

    python -m pkm_dynamics.ros.relay [N_JOINTS] [--executor] [--priority P]
By default the subscription sits on a stream node served by its own SingleThreadedExecutor,
as platform/state does in pkm_dynamics_node (stream.py), so node vs relay isolates the node's own
work; unlike the node (which reads the serialized message) the relay takes message objects, as
a plain rclpy relay would;
``--executor`` puts the subscription on the main node served by the MultiThreadedExecutor (a
plain rclpy relay).
"""
import signal
import sys
import threading

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState

from pkm_dynamics.ros.interfaces import PlatformState
from pkm_dynamics.ros.qos import OUTPUT_QOS, RELIABLE_INPUT_QOS
from pkm_dynamics.ros.stream import spin_until_stopped, StreamRunner


class RelayNode(Node):
    def __init__(self, n_joints=6, use_executor=False, priority=0, **kwargs):
        super().__init__('pkm_dynamics', **kwargs)
        self._names = [f'joint{i + 1}' for i in range(n_joints)]
        self._zeros = [0.0] * n_joints
        self.pub = self.create_publisher(JointState, '~/joint_efforts', OUTPUT_QOS)
        self.stream = None
        if use_executor:
            self.create_subscription(PlatformState, 'platform/state', self._on_state,
                                     RELIABLE_INPUT_QOS)
        else:
            self.stream = StreamRunner(self, priority=priority)
            self.stream.subscribe(PlatformState, 'platform/state', self._on_state,
                                  RELIABLE_INPUT_QOS)
            self.stream.start()

    def _on_state(self, msg):
        js = JointState()
        js.header = msg.header
        js.name = self._names
        p = msg.pose.position
        js.position = [p.x, p.y, p.z] + self._zeros[3:]
        js.velocity = self._zeros
        js.effort = self._zeros
        self.pub.publish(js)

    def destroy_node(self):
        if self.stream is not None:
            self.stream.close()
        return super().destroy_node()


def main(argv=None):
    from rclpy.signals import SignalHandlerOptions   # rclpy: the ROS process setup, not needed to import the module
    argv = sys.argv[1:] if argv is None else argv
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    n = int(argv[0]) if argv and argv[0].isdigit() else 6
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    priority = int(argv[argv.index('--priority') + 1]) if '--priority' in argv else 0
    node = RelayNode(n, use_executor='--executor' in argv, priority=priority)
    spin_until_stopped(node, stop, node.destroy_node)     # the same process setup as pkm_dynamics_node
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
