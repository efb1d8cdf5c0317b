"""The once-a-second check of the stream inputs' publishers through the graph API.

The stream nodes carry no QoS event handlers (each one is a waitable their executor polls for
every message: stream.py), so this check replaces rclpy's incompatible-QoS and incompatible-type
events there: every publisher on an input that the subscription cannot hear, an incompatible
offered QoS (``rclpy.qos.qos_check_compatible``, counted in ``incompatible_qos``) or another
message type, is logged once while it exists."""
from rclpy.qos import qos_check_compatible, QoSCompatibility

from pkm_dynamics.ros.convert import bounded


class InputQosCheck:
    def __init__(self, node, topic_types, subscription_qos, qos_name, stats):
        """``topic_types``: {resolved topic name: expected type name}."""
        self._node = node
        self._topic_types = dict(topic_types)
        self._qos = subscription_qos
        self._qos_name = qos_name
        self._stats = stats
        self._reported = set()

    def warn_incompatible(self, topic, detail):
        self._stats.inc('incompatible_qos')
        self._node.get_logger().warn(
            f'{topic}: a publisher with an incompatible QoS is ignored ({detail}); this '
            f'subscription uses input_qos {self._qos_name!r}: publish RELIABLE or set '
            'input_qos: sensor_data')

    def check(self):
        present = set()
        for topic, msg_type in self._topic_types.items():
            for info in self._node.get_publishers_info_by_topic(topic):
                key = (topic, bytes(info.endpoint_gid))
                present.add(key)
                if key in self._reported:
                    continue
                self._reported.add(key)
                who = bounded(f'{info.node_namespace.rstrip("/")}/{info.node_name}', 100)
                verdict, reason = qos_check_compatible(info.qos_profile, self._qos)
                if info.topic_type != msg_type:
                    self._node.get_logger().warn(
                        f'{topic}: a publisher of another type is ignored ({who}: '
                        f'{bounded(info.topic_type, 100)}, expected {msg_type})')
                elif verdict == QoSCompatibility.ERROR:
                    self.warn_incompatible(topic, f'{who}: {bounded(reason, 200)}')
        self._reported &= present
