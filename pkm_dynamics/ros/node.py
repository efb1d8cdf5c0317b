"""pkm_dynamics_node: feedforward actuator efforts from platform states (a thin shell around
:func:`pkm_dynamics.load_model`; no dynamics are computed here). A managed (lifecycle) node:
configure loads the precompiled model (never SymPy here), activate starts publishing, deactivate
stops it; ``autostart`` (default true) does both at startup.

Inputs (relative names): platform/pose + platform/twist + platform/accel (matched by stamp),
platform/state (PlatformState), platform/trajectory (MultiDOFJointTrajectory).
Outputs: ~/joint_efforts, ~/leg_joint_states (JointState), ~/joint_trajectory (JointTrajectory),
optional effort_command_topic (Float64MultiArray), /diagnostics (1 Hz, and at once on a watchdog
error). Services: ~/evaluate (EvaluateInverseDynamics), ~/regenerate_model (RegenerateModel).

This module only wires ROS to the parts that do the work: stream_core (model, checks, matcher,
counters), stream (the lanes ``<name>_stream``: platform/state, ``<name>_stream_parts``: the
triple), outputs and coupling (what a sample publishes), recording, regen, realtime, input_qos,
watchdog, diagnostics. The lifecycle state is rclpy's; a transition requested in the wrong state
is refused, never fatal (lifecycle_guard).
"""
from concurrent.futures import ThreadPoolExecutor
import threading

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.parameter import Parameter
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from pkm_dynamics import load_model
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.ros.convert import bounded, classify, flat_state, platform_state_from_cdr, stamp_ns
from pkm_dynamics.ros.diagnostics import NodeDiagnostics
from pkm_dynamics.ros.input_qos import InputQosCheck
from pkm_dynamics.ros.interfaces import (EvaluateInverseDynamics, INTERFACE_PACKAGE, PlatformState, RegenerateModel)
from pkm_dynamics.ros.lifecycle_guard import guard_change_state, lifecycle_state
from pkm_dynamics.ros.messages import evaluate_response
from pkm_dynamics.ros.node_parameters import declare_parameters
from pkm_dynamics.ros.outputs import StreamOutputs
from pkm_dynamics.ros.params import PARAMETERS, PAYLOAD_PARAMS, validate
from pkm_dynamics.ros.qos import INPUT_QOS, OUTPUT_QOS, RELIABLE_INPUT_QOS
from pkm_dynamics.ros.realtime import RealtimeKnobs
from pkm_dynamics.ros.regen import Regenerator, RegenError
from pkm_dynamics.ros.stats import Stats, Throttle
from pkm_dynamics.ros.stream import run_node_process, StreamRunner
from pkm_dynamics.ros.stream_core import check_joint_names, InverseDynamicsStream, Rejected
from pkm_dynamics.ros.trajectory import trajectory_efforts
from pkm_dynamics.ros.watchdog import StreamWatchdog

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
            self._p = declare_parameters(self)
        except Exception:
            self.destroy_node()
            raise
        self.stats = Stats()
        self._warn = Throttle(1.0)
        self._closed = False
        self.stream = None           # the InverseDynamicsStream between configure and cleanup
        self._runner = self._recording = self._qos_check = None
        self._config_lock = threading.Lock()     # configure/cleanup against a model install
        # every configure loads the model on this one thread: loading compiles the generated
        # module, and glibc keeps that peak (about 5 MB for 6UPS, measured) in the malloc arena
        # of the thread that loaded it, so configures served by the main executor's different
        # worker threads each added one such step to RSS
        self._model_loader = ThreadPoolExecutor(max_workers=1,
                                                thread_name_prefix=f'{self.get_name()}_model_loader')
        self._realtime = RealtimeKnobs(self._p['realtime_priority'], self._p['cpu_dma_latency_us'])
        self._configure_error = ''
        self._diagnostics = NodeDiagnostics(self.get_name(), self.stats)
        self._internal_set = False
        self._regen = Regenerator(lambda: self._p, self._install, self._not_ready, self.stats,
                                  self.get_logger())
        self._create_interfaces()
        self._diag_lock = threading.Lock()     # the 1 Hz timer and the watchdog both publish
        self._watchdog = StreamWatchdog(self.get_name(), self._running_stream,
                                        lambda: self.context.ok() and self.outputs.active,
                                        self._on_watchdog, self._log_throttled)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        if self._p['autostart']:
            self._autostart()

    def _create_interfaces(self):
        """Publishers, services and timers exist in every lifecycle state; the lifecycle
        publishers publish only while the node is active."""
        self.outputs = StreamOutputs(self, self._p['effort_command_topic'], self.stats,
                                     self._record)
        self.pub_traj = self.create_lifecycle_publisher(JointTrajectory, '~/joint_trajectory',
                                                        OUTPUT_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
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
        p = self._p
        base = self._model_loader.submit(load_model, p['robot'], model_dir=p['model_dir'] or None,
                                         generate=False).result()
        stream = InverseDynamicsStream(base, p['base_frame'], p['joint_names'],
                                       tuple(p[k] for k in PAYLOAD_PARAMS), p['sync_tolerance'],
                                       stats=self.stats, values_file=p['values_file'],
                                       load_base=self._load_base, actuator_preload=p['actuator_preload'])
        if p['record_path']:
            from pkm_dynamics.ros.recording import NodeRecording   # mcap: optional (recording)
            self._recording = NodeRecording(p['record_path'], base, self, p['base_frame'],
                                            self.stats, self._warn)
        if self._runner is None:      # its stream nodes stay until close (StreamRunner.stop)
            self._runner = StreamRunner(self, log_error=self._log_throttled,
                                        on_gap=self._on_sequence_gap,
                                        priority=p['realtime_priority'])
        runner = self._runner
        self._diagnostics.restart()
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
        if self.outputs.active and self._p['zero_on_shutdown'] and self.context.ok():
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
                stream.set_values_file(new['values_file'])
                stream.set_preload(new['actuator_preload'])
                stream.set_payload(tuple(new[k] for k in PAYLOAD_PARAMS))
                stream.set_settings(new['base_frame'], new['joint_names'], new['sync_tolerance'])
        except Exception as exc:  # refuse with the reason, never raise into rclpy
            return SetParametersResult(successful=False, reason=bounded(exc))
        self._p = new
        return SetParametersResult(successful=True)

    # ---- models ----------------------------------------------------------------------------
    def _load_base(self, form):
        """The robot's model in DynPar ``form`` (a values file of that form), never generated here,
        loaded on the model-loading thread."""
        p = self._p
        return self._model_loader.submit(load_model, p['robot'], model_dir=p['model_dir'] or None,
                                         generate=False, parameters=form).result()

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

    def _publish(self, result, header, values):
        if isinstance(result, Rejected):
            self._log_rejection(result)
        else:
            self.outputs.publish(result, header, values)

    def _record(self, topic, msg, type_name=None):
        recording = self._recording
        if recording is not None:
            recording.record(topic, msg, type_name)

    def _on_part(self, kind, msg):
        self._record(self._topics[kind], msg)
        stream = self.stream
        if stream is None or not self.outputs.active:
            self.stats.inc('samples_inactive')
            return
        matched, rejections = stream.add_part(kind, stamp_ns(msg.header.stamp), msg)
        for rejected in rejections:
            self._log_rejection(rejected)
        if matched is not None:
            pose, twist, accel = matched['pose'], matched['twist'], matched['accel']
            values = flat_state(pose.pose, twist.twist, accel.accel)
            self._publish(stream.process(pose.header.frame_id, values,
                                         (twist.header.frame_id, accel.header.frame_id)),
                          pose.header, values)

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
        if stream is None or not self.outputs.active:
            self.stats.inc('samples_inactive')
            return
        if header is None:
            self.stats.reject('invalid_state')
            self._log_rejection(Rejected('invalid_state', f'platform/state: message {values}'))
            return
        self._publish(stream.process(header.frame_id, values), header, values)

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
        return evaluate_response(self.stream, request.state, self.stats,
                                 f'the node is {self.lifecycle_state}: configure it first')

    # ---- diagnostics and shutdown ----------------------------------------------------------
    def publish_diagnostics(self):
        with self._diag_lock:
            recording = self._recording
            if recording is not None:
                recording.flush()
            try:
                self.pub_diag.publish(self._diagnostic_array())
            except Exception as exc:  # noqa: BLE001
                self.get_logger().error(f'diagnostics: {exc}')

    def _diagnostic_array(self):
        stream, runner, recording = self.stream, self._running_stream(), self._recording
        extra = {'payload_mass': self._p['payload_mass'], 'base_frame': self._p['base_frame'],
                 **self._realtime.status(runner.priority_refused if runner else ''),
                 **(recording.status() if recording is not None else {})}
        return self._diagnostics.array(self.get_clock().now().to_msg(), self.lifecycle_state,
                                       runner, stream.model if stream is not None else None,
                                       self._watchdog.problem, extra)

    def publish_zero_efforts(self):
        """One zero command (zero_on_shutdown; see StreamOutputs.publish_zeros)."""
        self.outputs.publish_zeros(self.stream.names_for(self.stream.model),
                                   self.get_clock().now().to_msg(), self._p['base_frame'])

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
        self._model_loader.shutdown(wait=True)
        if self._runner is not None:
            self._runner.close()
        self.get_logger().info('stopped')
        self.destroy_node()


def main(args=None):
    return run_node_process('pkm_dynamics_node', PkmDynamicsNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
