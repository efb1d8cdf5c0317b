"""The stream's outputs: ~/joint_efforts for every sample, the optional effort command,
~/leg_joint_states with the coupling-row angles for a listener (coupling.py), and for a 3T2R
robot ~/tool_axis_torsion, the rotation ψ about the tool axis that the legs fix (R = R_in Rz(ψ)).
Lifecycle publishers: nothing goes out unless the node is active."""
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from pkm_dynamics.ros.convert import f64, leg_joint_names
from pkm_dynamics.ros.coupling import CouplingAnglePublisher
from pkm_dynamics.ros.messages import effort_command
from pkm_dynamics.ros.qos import OUTPUT_QOS

TORSION_NAME = 'tool_axis_torsion'    # the joint name of ψ on ~/tool_axis_torsion


class StreamOutputs:
    def __init__(self, node, effort_command_topic, stats, record):
        """``record(topic, msg)``: the node's recording hook (does nothing without one)."""
        pub = node.create_lifecycle_publisher
        self.efforts = pub(JointState, '~/joint_efforts', OUTPUT_QOS)
        self.legs = pub(JointState, '~/leg_joint_states', OUTPUT_QOS)
        self.torsion = pub(JointState, '~/tool_axis_torsion', OUTPUT_QOS)
        self.command = (pub(Float64MultiArray, effort_command_topic, OUTPUT_QOS)
                        if effort_command_topic else None)
        self._coupling = CouplingAnglePublisher(self.legs, stats)
        self._record = record
        self._efforts_js = (None, None)     # (message, its names) of ~/joint_efforts

    @property
    def active(self):
        return self.efforts.is_activated

    def publish(self, sample, header, values):
        """Publish a stream_core.Sample stamped with its input's ``header``."""
        js, names = self._efforts_js
        if js is None or names is not sample.names:
            # one message, filled in place per sample (publish copies it at once; the name
            # list's per-element checks cost more than the dynamics)
            js = JointState(name=sample.names)
            self._efforts_js = (js, sample.names)
        js.header, js.position, js.velocity = header, f64(sample.position), f64(sample.velocity)
        js.effort = f64(sample.effort)
        self.efforts.publish(js)
        self._record(self.efforts.topic_name, js)     # serialized at once: reuse is safe
        if self.command is not None:
            self.command.publish(effort_command(sample.effort))
        if sample.torsion is not None:             # 3T2R: ψ, and the chains close on R, not R_in
            self.torsion.publish(JointState(header=header, name=[TORSION_NAME],
                                            position=[sample.torsion.angle]))
            values = tuple(values[:3]) + tuple(sample.torsion.orientation) + tuple(values[7:])
        if self.legs.get_subscription_count():     # built only for a listener (CPU per sample)
            self.legs.publish(JointState(header=header, name=leg_joint_names(*sample.leg_shape),
                                         position=f64(sample.legs_q),
                                         velocity=f64(sample.legs_qd)))
            self._coupling.maybe_publish(sample.model, header, values, sample.legs_q,
                                         sample.leg_shape)

    def publish_zeros(self, names, stamp, frame_id):
        """One zero command, so forward controllers do not hold the last effort forever (a Delta
        or hexapod then drops under gravity: the zeros are no holding torque)."""
        js = JointState(name=names, effort=[0.0] * len(names))
        js.header.stamp, js.header.frame_id = stamp, frame_id
        self.efforts.publish(js)
        if self.command is not None:
            self.command.publish(effort_command([0.0] * len(names)))
