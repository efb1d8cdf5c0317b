"""QoS profiles of the node's topics (also the bench relay's, so both measure the same path)."""
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, qos_profile_sensor_data, QoSProfile, ReliabilityPolicy)

OUTPUT_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                        history=HistoryPolicy.KEEP_LAST, depth=10)
RELIABLE_INPUT_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE,
                                history=HistoryPolicy.KEEP_LAST, depth=1000)   # absorbs a stall of ~1 s at 1 kHz
LATEST_INPUT_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                              durability=DurabilityPolicy.VOLATILE,
                              history=HistoryPolicy.KEEP_LAST, depth=1)
INPUT_QOS = {'reliable': RELIABLE_INPUT_QOS, 'sensor_data': qos_profile_sensor_data,
             'latest': LATEST_INPUT_QOS}
