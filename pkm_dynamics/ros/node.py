"""pkm_dynamics_node: feedforward actuator efforts from platform states (a thin shell around
:func:`pkm_dynamics.load_model`; no dynamics are computed here). A managed (lifecycle) node:
configure loads the precompiled model (never SymPy here), activate starts publishing, deactivate
stops it; ``autostart`` (default true) does both at startup.

Inputs (relative names): platform/pose + platform/twist + platform/accel (matched by stamp),
platform/state (PlatformState), platform/trajectory (MultiDOFJointTrajectory).
Outputs: ~/joint_efforts, ~/leg_joint_states (JointState), ~/joint_trajectory (JointTrajectory),
optional effort_command_topic (Float64MultiArray), /diagnostics (1 Hz, and at once on a watchdog
error). Services: ~/evaluate (EvaluateInverseDynamics), ~/regenerate_model (RegenerateModel).

This module only wires ROS to the parts that do the work: the stream core (stream_core.py: the
model, the checks, the matcher, the counters), the stream's lanes (stream.py: ``<name>_stream``
with platform/state, ``<name>_stream_parts`` with the pose/twist/accel triple), the recording
(recording.py), the regeneration (regen.py), the RViz coupling angles (coupling.py), the
real-time knobs (realtime.py), the input QoS check (input_qos.py) and the watchdog
(watchdog.py). The lifecycle state is rclpy's (lifecycle_guard.lifecycle_state); a transition
requested in the wrong state is refused, never fatal (lifecycle_guard.guard_change_state).
"""
import threading

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from pkm_dynamics.errors import PkmDynamicsError
from pkm_dynamics.ros.interfaces import (INTERFACE_PACKAGE, EvaluateInverseDynamics, PlatformState,
                                         RegenerateModel)

from .convert import (STATUS_OF_REASON, bounded, classify, f64, fill_wrench, flat_state,
                      leg_joint_names, platform_state_from_cdr, stamp_ns)
from .coupling import CouplingAnglePublisher
from .input_qos import InputQosCheck
from .lifecycle_guard import guard_change_state, lifecycle_state
from .params import PARAMETERS, PAYLOAD_PARAMS, validate
from .realtime import RealtimeKnobs
from .regen import Regenerator, RegenError
from .stats import Stats, Throttle, diagnostic_values
from .stream import StreamRunner, run_node_process
from .stream_core import InverseDynamicsStream, Rejected, check_joint_names
from .trajectory import trajectory_efforts
from .watchdog import StreamWatchdog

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
STREAM_INPUT_TYPES = {'pose': 'geometry_msgs/msg/PoseStamped',
                      'twist': 'geometry_msgs/msg/TwistStamped',
                      'accel': 'geometry_msgs/msg/AccelStamped',
                      'state': f'{INTERFACE_PACKAGE}/msg/PlatformState'}


class StartupError(PkmDynamicsError):
    """autostart could not configure/activate the node; the message says what to do."""

    reason = 'startup'


class PkmDynamicsNode(LifecycleNode):
    def __init__(self, node_name='pkm_dynamics', **kwargs):
        super().__init__(node_name, **kwargs)
        guard_change_state(self)
        try:
            self._declare_parameters()
            self._p = {name: validate(name, self.get_parameter(name).value) for name in PARAMETERS}
        except Exception:
            self.destroy_node()
            raise
        self.stats = Stats()
        self._warn = Throttle(1.0)
        self._closed = False
        self.stream = None           # the InverseDynamicsStream between configure and cleanup
        self._runner = self._recording = self._qos_check = None
        self._config_lock = threading.Lock()     # configure/cleanup against a model install
        self._realtime = RealtimeKnobs(self._p['realtime_priority'], self._p['cpu_dma_latency_us'])
        self._configure_error = ''
        self._reported_stream_errors = 0
        self._internal_set = False
        self._efforts_js = (None, None)     # (message, its names) of ~/joint_efforts
        self._regen = Regenerator(lambda: self._p, self._install, self._not_ready, self.stats,
                                  self.get_logger())
        self._create_interfaces()
        self._diag_lock = threading.Lock()     # the 1 Hz timer and the watchdog both publish
        self._watchdog = StreamWatchdog(self.get_name(), self._running_stream,
                                        lambda: self.context.ok() and self.pub_efforts.is_activated,
                                        self._on_watchdog, self._log_throttled)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        if self._p['autostart']:
            self._autostart()

    def _create_interfaces(self):
        """Publishers, services and timers exist in every lifecycle state; the lifecycle
        publishers publish only while the node is active."""
        lifecycle_pub = self.create_lifecycle_publisher
        self.pub_efforts = lifecycle_pub(JointState, '~/joint_efforts', OUTPUT_QOS)
        self.pub_legs = lifecycle_pub(JointState, '~/leg_joint_states', OUTPUT_QOS)
        self.pub_traj = lifecycle_pub(JointTrajectory, '~/joint_trajectory', OUTPUT_QOS)
        topic = self._p['effort_command_topic']
        self.pub_cmd = lifecycle_pub(Float64MultiArray, topic, OUTPUT_QOS) if topic else None
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._coupling = CouplingAnglePublisher(self.pub_legs, self.stats)
        self._topics = {k: self.resolve_topic_name(f'platform/{k}')
                        for k in ('pose', 'twist', 'accel', 'state', 'trajectory')}
        aux = MutuallyExclusiveCallbackGroup()
        self.create_subscription(MultiDOFJointTrajectory, 'platform/trajectory', self._on_trajectory,
                                 RELIABLE_INPUT_QOS, callback_group=aux)
        self.create_service(EvaluateInverseDynamics, '~/evaluate', self._on_evaluate,
                            callback_group=aux)
        # reentrant: a second request runs at once and gets BUSY instead of queueing
        self.create_service(RegenerateModel, '~/regenerate_model',
                            lambda req, _: self._regen.handle(req, RegenerateModel.Response),
                            callback_group=ReentrantCallbackGroup())
        self.create_timer(1.0, self._once_a_second, callback_group=MutuallyExclusiveCallbackGroup())

    def _autostart(self):
        problem = None
        if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
            problem = self._configure_error or 'configure failed'
        elif self.trigger_activate() != TransitionCallbackReturn.SUCCESS:
            problem = 'activate failed'
        if problem:
            self.close()
            raise StartupError(problem)

    def _running_stream(self):
        runner = self._runner
        return runner if runner is not None and runner.running else None

    @property
    def lifecycle_state(self):
        """rclpy's lifecycle state label ('unconfigured', 'inactive', 'active', 'finalized')."""
        return lifecycle_state(self)

    # ---- lifecycle -------------------------------------------------------------------------
    def on_configure(self, state):
        try:
            with self._config_lock:
                self._configure()
        except Exception as exc:  # noqa: BLE001 - refuse the transition with the reason
            self._configure_error = bounded(f'configure failed: {exc}')
            self.get_logger().error(self._configure_error)
            self._teardown()
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def _configure(self):
        from pkm_dynamics import load_model
        p = self._p
        base = load_model(p['robot'], model_dir=p['model_dir'] or None, generate=False)
        stream = InverseDynamicsStream(base, p['base_frame'], p['joint_names'],
                                       tuple(p[k] for k in PAYLOAD_PARAMS), p['sync_tolerance'],
                                       stats=self.stats)
        if p['record_path']:
            from .recording import NodeRecording
            self._recording = NodeRecording(p['record_path'], base, self, p['base_frame'],
                                            self.stats, self._warn)
        if self._runner is None:      # its stream nodes stay until close (StreamRunner.stop)
            self._runner = StreamRunner(self, log_error=self._log_throttled,
                                        on_gap=self._on_sequence_gap,
                                        priority=p['realtime_priority'])
        runner = self._runner
        self._reported_stream_errors = 0
        # platform/state alone on the default lane (a raw subscription), the matched triple on
        # a lane of its own: each executor then waits on its own topics only
        qos = INPUT_QOS[p['input_qos']]
        for typ, kind in ((PoseStamped, 'pose'), (TwistStamped, 'twist'), (AccelStamped, 'accel')):
            runner.subscribe(typ, f'platform/{kind}', lambda m, k=kind: self._on_part(k, m), qos,
                             lane='parts')
        runner.subscribe(PlatformState, 'platform/state', self._on_state, qos, raw=True)
        self._qos_check = InputQosCheck(
            self, {self._topics[k]: t for k, t in STREAM_INPUT_TYPES.items()}, qos,
            p['input_qos'], self.stats)
        self.stream = stream
        runner.start()
        self.get_logger().info(
            f'model {base.name} ({base.structure_sha256[:12]}) from {base.definition.source}; '
            f'actuators {stream.names_for(base)}; frame {p["base_frame"]!r}; input QoS '
            f'{p["input_qos"]}')

    def on_activate(self, state):
        refused = self._realtime.hold()      # released on deactivate, cleanup, shutdown
        if refused:
            self.get_logger().warning(f'cpu_dma_latency_us: {refused}')
        return super().on_activate(state)

    def on_deactivate(self, state):
        self._publish_zeros_if_asked()
        self._realtime.release()
        return super().on_deactivate(state)

    def on_cleanup(self, state):
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        self._publish_zeros_if_asked()
        super().on_deactivate(state)           # the lifecycle publishers stop here too
        s = self.stats.snapshot()
        self.get_logger().info(f'shutting down: {s["samples_in"]} samples in, '
                               f'{s["samples_out"]} out, {s["rejected_total"]} rejected')
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        super().on_deactivate(state)
        self._teardown()
        return TransitionCallbackReturn.SUCCESS

    def _publish_zeros_if_asked(self):
        if self.pub_efforts.is_activated and self._p['zero_on_shutdown'] and self.context.ok():
            try:
                self.publish_zero_efforts()
            except Exception as exc:  # noqa: BLE001
                self.get_logger().error(f'zero_on_shutdown: {exc}')

    def _teardown(self):
        with self._config_lock:
            self._realtime.release()
            if self._runner is not None:
                self._runner.stop()
            recording, self._recording = self._recording, None
            if recording is not None:
                recording.close()
            self.stream = self._qos_check = None

    # ---- parameters ------------------------------------------------------------------------
    def _declare_parameters(self):
        for name, spec in PARAMETERS.items():
            d = ParameterDescriptor(name=name, description=spec.description,
                                    read_only=spec.read_only and name != 'robot')
            if spec.range is not None:
                lo, hi = spec.range
                if isinstance(lo, int):
                    d.integer_range = [IntegerRange(from_value=lo, to_value=hi, step=0)]
                else:
                    d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
            if spec.type == 'string_array':
                # typed STRING_ARRAY with the empty list as its value: a parameter without a
                # value would empty `ros2 param dump` (get_parameters refuses the whole request)
                declared = self.declare_parameter(name, Parameter.Type.STRING_ARRAY, d)
                if declared.type_ == Parameter.Type.NOT_SET:
                    self.set_parameters([Parameter(name, Parameter.Type.STRING_ARRAY, [])])
            else:
                self.declare_parameter(name, spec.default, d)

    def _on_set_parameters(self, params):
        try:
            new = dict(self._p)
            for prm in params:
                if prm.name not in PARAMETERS:       # use_sim_time and the other rclpy ones
                    continue
                if prm.name == 'robot' and not self._internal_set:
                    return SetParametersResult(successful=False, reason='robot is read-only at run '
                                               'time; switch with ~/regenerate_model')
                new[prm.name] = validate(prm.name, prm.value)
            stream = self.stream
            if stream is not None:
                check_joint_names(new['joint_names'], stream.base)
                stream.set_payload(tuple(new[k] for k in PAYLOAD_PARAMS))
                stream.set_settings(new['base_frame'], new['joint_names'], new['sync_tolerance'])
        except Exception as exc:  # refuse with the reason, never raise into rclpy
            return SetParametersResult(successful=False, reason=bounded(exc))
        self._p = new
        return SetParametersResult(successful=True)

    # ---- models ----------------------------------------------------------------------------
    def _not_ready(self):
        return '' if self.stream is not None else (
            f'the node is {self.lifecycle_state}: configure it first')

    def _install(self, base, robot):
        """Switch the stream to a regenerated base model; the robot parameter then names it."""
        with self._config_lock:
            stream = self.stream
            if stream is None:
                raise RegenError('the node was cleaned up during the regeneration: the model is '
                                 'generated but not activated; configure the node and ask again',
                                 'REFUSED')
            stream.install(base)
        self._internal_set = True
        try:
            self.set_parameters([Parameter('robot', value=str(robot))])
        finally:
            self._internal_set = False

    # ---- events, errors, watchdog ----------------------------------------------------------
    def _log_throttled(self, text):
        if self._warn(text.split(':', 1)[0]) is not None:
            self.get_logger().error(text)

    def _on_sequence_gap(self, topic, n):
        self.stats.inc('input_lost', n)
        if self._warn('input_lost') is not None:
            self.get_logger().warn(f'{topic}: {n} message(s) lost before the node took them '
                                   f'(publication sequence gap; input_qos {self._p["input_qos"]!r})')

    def _on_watchdog(self, problem):
        if problem:
            self.get_logger().error(f'watchdog: {problem}')
        self.publish_diagnostics()

    def _once_a_second(self):
        check = self._qos_check
        try:
            if check is not None:
                check.check()
        except Exception as exc:  # noqa: BLE001 - never raise into the executor
            self._log_throttled(f'input QoS check: {type(exc).__name__}: {exc}')
        self.publish_diagnostics()

    # ---- streaming -------------------------------------------------------------------------
    def _log_rejection(self, rejected):
        n = self._warn(rejected.reason)
        if n is not None:
            extra = f' ({n} more since the last warning)' if n else ''
            self.get_logger().warn(f'sample dropped [{rejected.reason}]: '
                                   f'{bounded(rejected.detail, 300)}{extra}')

    def _record(self, topic, msg, type_name=None):
        recording = self._recording
        if recording is not None:
            recording.record(topic, msg, type_name)

    def _on_part(self, kind, msg):
        self._record(self._topics[kind], msg)
        stream = self.stream
        if stream is None or not self.pub_efforts.is_activated:
            self.stats.inc('samples_inactive')
            return
        matched, rejections = stream.add_part(kind, stamp_ns(msg.header.stamp), msg)
        for rejected in rejections:
            self._log_rejection(rejected)
        if matched is not None:
            pose, twist, accel = matched['pose'], matched['twist'], matched['accel']
            values = flat_state(pose.pose, twist.twist, accel.accel)
            result = stream.process(pose.header.frame_id, values,
                                    (twist.header.frame_id, accel.header.frame_id))
            self._publish_sample(result, pose.header, values)

    def _on_state(self, data):
        """platform/state arrives serialized (a raw subscription): platform_state_from_cdr reads
        the header and the 19 floats without building the eleven nested message objects rclpy
        would (README "Threads and performance"). The recording keeps the bytes as they came."""
        try:
            header, values = platform_state_from_cdr(data)
        except ValueError as exc:
            header, values = None, exc       # undecodable: never recorded, rejected if active
        if header is not None:
            self._record(self._topics['state'], data, STREAM_INPUT_TYPES['state'])
        stream = self.stream
        if stream is None or not self.pub_efforts.is_activated:
            self.stats.inc('samples_inactive')
            return
        if header is None:
            self.stats.reject('invalid_state')
            self._log_rejection(Rejected('invalid_state', f'platform/state: message {values}'))
            return
        self._publish_sample(stream.process(header.frame_id, values), header, values)

    def _publish_sample(self, result, header, values):
        if isinstance(result, Rejected):
            self._log_rejection(result)
            return
        js, names = self._efforts_js
        if js is None or names is not result.names:
            # one message, filled in place per sample (publish copies it at once; the name
            # list's per-element checks cost more than the dynamics)
            js = JointState(name=result.names)
            self._efforts_js = (js, result.names)
        js.header, js.position, js.velocity = header, f64(result.position), f64(result.velocity)
        js.effort = f64(result.effort)
        self.pub_efforts.publish(js)
        self._record(self.pub_efforts.topic_name, js)     # serialized at once: reuse is safe
        if self.pub_cmd is not None:
            self.pub_cmd.publish(self._command(result.effort))
        if self.pub_legs.get_subscription_count():     # built only for a listener (CPU per sample)
            self.pub_legs.publish(JointState(header=header,
                                             name=leg_joint_names(*result.leg_shape),
                                             position=f64(result.legs_q),
                                             velocity=f64(result.legs_qd)))
            self._coupling.maybe_publish(result.model, header, values, result.legs_q,
                                         result.leg_shape)

    @staticmethod
    def _command(efforts):
        cmd = Float64MultiArray()
        cmd.layout.dim = [MultiArrayDimension(label='actuators', size=len(efforts), stride=len(efforts))]
        cmd.data = f64(efforts)
        return cmd

    def _on_trajectory(self, msg):
        self._record(self._topics['trajectory'], msg)
        self.stats.inc('trajectories_in')
        stream = self.stream
        if stream is None or not self.pub_traj.is_activated:
            self.stats.inc('samples_inactive')
            return
        model = stream.model
        try:
            stream.check_frame(msg.header.frame_id)
            out = trajectory_efforts(model, msg, stream.names_for(model))
        except Exception as exc:  # noqa: BLE001
            self.stats.reject(classify(exc))
            self._log_rejection(Rejected(classify(exc), f'trajectory: {exc}'))
            return
        self.pub_traj.publish(out)
        self._record(self.pub_traj.topic_name, out)
        self.stats.inc('trajectories_out')

    def _on_evaluate(self, request, response):
        cls = EvaluateInverseDynamics.Response
        try:
            stream = self.stream
            if stream is None:
                raise RuntimeError(f'the node is {self.lifecycle_state}: configure it first')
            st = request.state
            model, r = stream.evaluate(st.header.frame_id, flat_state(st.pose, st.twist, st.accel))
            a = response.actuators
            a.header, a.name, a.effort = st.header, stream.names_for(model), r.actuator_efforts.tolist()
            a.position, a.velocity = r.actuator_positions.tolist(), r.actuator_velocities.tolist()
            legs = response.leg_joints
            legs.header, legs.name = st.header, leg_joint_names(*r.leg_joint_positions.shape)
            legs.position = r.leg_joint_positions.ravel().tolist()
            legs.velocity = r.leg_joint_velocities.ravel().tolist()
            response.platform_wrench_rows = fill_wrench(response.platform_wrench,
                                                        model.platform_dof, r.platform_wrench)
            response.status, response.message = cls.OK, f'ok ({model.name})'
            self.stats.inc('evaluations')
        except Exception as exc:  # noqa: BLE001 - never raises
            reason = classify(exc)
            response = cls(status=getattr(cls, STATUS_OF_REASON.get(reason, 'INTERNAL')),
                           message=bounded(f'{reason}: {exc}'))
            self.stats.inc('evaluations_failed')
        return response

    # ---- diagnostics and shutdown ----------------------------------------------------------
    def _diagnostic_level(self, state, runner):
        """(level, message) of the node's DiagnosticStatus."""
        errors = runner.errors if runner is not None else 0
        new_errors, self._reported_stream_errors = (errors - self._reported_stream_errors, errors)
        if self._watchdog.problem:
            return DiagnosticStatus.ERROR, bounded(self._watchdog.problem, 200)
        if new_errors > 0:
            return DiagnosticStatus.ERROR, bounded(f'{new_errors} stream callback failure(s): '
                                                   f'{runner.last_error}', 200)
        if state != 'active':
            return DiagnosticStatus.WARN, f'lifecycle state {state}: not publishing'
        new_rejects = self.stats.rejected_since_last_report()
        if new_rejects:
            return DiagnosticStatus.WARN, f'{new_rejects} sample(s) rejected in the last period'
        if 'last failed' in self.stats.regeneration:
            return DiagnosticStatus.WARN, 'last regeneration failed'
        return DiagnosticStatus.OK, 'ok'

    def publish_diagnostics(self):
        with self._diag_lock:
            recording = self._recording
            if recording is not None:
                recording.flush()
            try:
                self.pub_diag.publish(self._diagnostics())
            except Exception as exc:  # noqa: BLE001
                self.get_logger().error(f'diagnostics: {exc}')

    def _diagnostics(self):
        state, runner, stream = self.lifecycle_state, self._running_stream(), self.stream
        st = DiagnosticStatus(name=f'{self.get_name()}: inverse dynamics')
        st.level, st.message = self._diagnostic_level(state, runner)
        extra = {'lifecycle_state': state, 'payload_mass': self._p['payload_mass'],
                 'base_frame': self._p['base_frame'],
                 'stream_errors': runner.errors if runner else 0,
                 'last_stream_error': runner.last_error if runner else '',
                 'watchdog': self._watchdog.problem or 'ok',
                 **self._realtime.status(runner.priority_refused if runner else '')}
        if stream is not None:
            st.hardware_id = stream.model.name
            pairs = diagnostic_values(self.stats, stream.model, extra)
        else:
            pairs = list(extra.items())
        st.values = [KeyValue(key=k, value=bounded(v, 400)) for k, v in pairs]
        arr = DiagnosticArray(status=[st])
        arr.header.stamp = self.get_clock().now().to_msg()
        return arr

    def publish_zero_efforts(self):
        """One zero command, so forward controllers do not hold the last effort forever (a Delta
        or hexapod then drops under gravity: the zeros are no holding torque)."""
        model = self.stream.model
        js = JointState(name=self.stream.names_for(model), effort=[0.0] * model.dof)
        js.header.stamp = self.get_clock().now().to_msg()
        js.header.frame_id = self._p['base_frame']
        self.pub_efforts.publish(js)
        if self.pub_cmd is not None:
            self.pub_cmd.publish(self._command([0.0] * model.dof))

    def request_stop(self):
        """SIGTERM/SIGINT: cancel a running regeneration (its child is killed) so that the
        executor's shutdown never waits for it."""
        self._regen.cancel()

    def close(self):
        """Stop: deactivate (zeros if asked), shut down, destroy. Call before rclpy.shutdown()."""
        if self._closed:
            return
        self._closed = True
        self._regen.cancel()
        self._watchdog.stop()
        if self.lifecycle_state in ('unconfigured', 'inactive', 'active'):
            if self.trigger_shutdown() != TransitionCallbackReturn.SUCCESS:
                self._teardown()
        else:
            self._teardown()
        self._regen.close()
        if self._runner is not None:
            self._runner.close()
        self.get_logger().info('stopped')
        self.destroy_node()


def main(args=None):
    return run_node_process('pkm_dynamics_node', PkmDynamicsNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
