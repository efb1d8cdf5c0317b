"""pkm_dynamics_node: feedforward actuator efforts from platform states (a thin shell around
:func:`pkm_dynamics.load_model`; no dynamics are computed here).

Inputs (relative names): platform/pose + platform/twist + platform/accel (matched by stamp),
platform/state (PlatformState), platform/trajectory (MultiDOFJointTrajectory).
Outputs: ~/joint_efforts (JointState), ~/joint_trajectory (JointTrajectory), optional
effort_command_topic (Float64MultiArray), /diagnostics (1 Hz).
Services: ~/evaluate (EvaluateInverseDynamics), ~/regenerate_model (RegenerateModel).
"""
import signal
import tempfile
import threading
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint, MultiDOFJointTrajectory

from pkm_dynamics.ros.interfaces import PlatformState
from pkm_dynamics.ros.interfaces import EvaluateInverseDynamics, RegenerateModel

from . import regen
from .executor import spin_until_stopped
from .fastsub import DetachedCallbackGroup, SubscriptionThread
from .convert import SampleError, all_finite, classify, f64, finite_lists, stamp_ns, state_vectors
from .matcher import StampMatcher
from .params import PARAMETERS, PAYLOAD_PARAMS, validate
from .stats import Stats, Throttle, diagnostic_values

OUTPUT_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE,
                        history=HistoryPolicy.KEEP_LAST, depth=10)
RELIABLE_INPUT_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE,
                                durability=DurabilityPolicy.VOLATILE,
                                history=HistoryPolicy.KEEP_LAST, depth=100)


class _Slot:
    """The model one callback group uses; a new one is swapped in between two samples."""

    def __init__(self, model):
        self.model = model
        self._pending = None
        self._lock = threading.Lock()

    def put(self, model):
        with self._lock:
            self._pending = model

    def take(self):
        if self._pending is not None:
            with self._lock:
                if self._pending is not None:
                    self.model, self._pending = self._pending, None
                    return self.model, True
        return self.model, False


class PkmDynamicsNode(Node):
    def __init__(self, node_name='pkm_dynamics', **kwargs):
        super().__init__(node_name, **kwargs)
        self._declare_parameters()
        p = {name: validate(name, self.get_parameter(name).value) for name in PARAMETERS}
        self._p = p
        self.stats = Stats()
        self._warn = Throttle(1.0)
        self._closed = False

        base = self._load_initial(p['robot'], p['model_dir'])
        self._base = base
        self._payload = (p['payload_mass'], p['payload_com'], p['payload_inertia'])
        self._check_joint_names(p['joint_names'], base)
        self._stream = _Slot(self._instance(base, self._payload))
        self._aux = _Slot(self._instance(base, self._payload))
        self._active_model = self._stream.model
        self._names = self._joint_names_for(self._active_model)
        self._request_dir = tempfile.mkdtemp(prefix='pkm_dynamics_requests_')
        self._regen_lock = threading.Lock()
        self._matcher = StampMatcher(int(round(p['sync_tolerance'] * 1e9)), capacity=200)

        # the stream has its own thread (fastsub); everything else runs on the executor
        self._g_stream = DetachedCallbackGroup()
        self._g_aux = MutuallyExclusiveCallbackGroup()
        self._g_regen = ReentrantCallbackGroup()
        self._g_diag = MutuallyExclusiveCallbackGroup()

        in_qos = RELIABLE_INPUT_QOS if p['input_qos'] == 'reliable' else qos_profile_sensor_data
        self.pub_efforts = self.create_publisher(JointState, '~/joint_efforts', OUTPUT_QOS)
        self.pub_traj = self.create_publisher(JointTrajectory, '~/joint_trajectory', OUTPUT_QOS)
        self.pub_cmd = (self.create_publisher(Float64MultiArray, p['effort_command_topic'], OUTPUT_QOS)
                        if p['effort_command_topic'] else None)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._recorder = None
        if p['record_path']:      # a file that cannot be written refuses the start (BagError)
            from .recorder import Recorder
            self._recorder = Recorder(p['record_path'], Recorder.robot_info(
                self._stream.model, node_name=self.get_name(), base_frame=p['base_frame']))
        self._topics = {k: self.resolve_topic_name(f'platform/{k}')
                        for k in ('pose', 'twist', 'accel', 'state', 'trajectory')}
        g = self._g_stream
        self._stream_thread = SubscriptionThread(self, g, name='pkm_dynamics_stream')
        for typ, topic, cb in ((PoseStamped, 'platform/pose', lambda m: self._on_part('pose', m)),
                               (TwistStamped, 'platform/twist', lambda m: self._on_part('twist', m)),
                               (AccelStamped, 'platform/accel', lambda m: self._on_part('accel', m)),
                               (PlatformState, 'platform/state', self._on_state)):
            self._stream_thread.add(self.create_subscription(typ, topic, cb, in_qos, callback_group=g))
        self.create_subscription(MultiDOFJointTrajectory, 'platform/trajectory', self._on_trajectory,
                                 RELIABLE_INPUT_QOS, callback_group=self._g_aux)
        self.create_service(EvaluateInverseDynamics, '~/evaluate', self._on_evaluate,
                            callback_group=self._g_aux)
        self.create_service(RegenerateModel, '~/regenerate_model', self._on_regenerate,
                            callback_group=self._g_regen)
        self.create_timer(1.0, self.publish_diagnostics, callback_group=self._g_diag)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._stream_thread.start()
        self.get_logger().info(
            f'model {base.name} ({base.structure_sha256[:12]}) from {base.definition.source}; '
            f'actuators {self._names}; frame {p["base_frame"]!r}; input QoS {p["input_qos"]}')

    # ---- parameters ------------------------------------------------------------------------
    def _declare_parameters(self):
        for name, (default, desc, _check, read_only) in PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(
                name=name, description=desc, read_only=read_only))

    def _check_joint_names(self, names, model):
        if names and len(names) != model.dof:
            raise ValueError(f'joint_names: {len(names)} names for {model.dof} actuators of '
                             f'{model.name}')

    def _joint_names_for(self, model):
        names = self._p['joint_names']
        if names and len(names) == model.dof:
            return list(names)
        return list(model.actuator_names)

    def _on_set_parameters(self, params):
        try:
            new = dict(self._p)
            for prm in params:
                if PARAMETERS.get(prm.name, (0, 0, 0, False))[3] and prm.name in self._p:
                    return SetParametersResult(successful=False,
                                               reason=f'{prm.name} is read-only at run time')
                new[prm.name] = validate(prm.name, prm.value)
            self._check_joint_names(new['joint_names'], self._base)
            payload = tuple(new[k] for k in PAYLOAD_PARAMS)
            models = None
            if payload != self._payload:
                models = (self._instance(self._base, payload), self._instance(self._base, payload))
        except Exception as exc:  # refuse with the reason, never raise into rclpy
            return SetParametersResult(successful=False, reason=str(exc))
        self._p = new
        self._matcher.tolerance_ns = int(round(new['sync_tolerance'] * 1e9))
        self._names = self._joint_names_for(self._base)
        if models is not None:
            self._payload = payload
            self._stream.put(models[0])
            self._aux.put(models[1])
        return SetParametersResult(successful=True)

    # ---- models ----------------------------------------------------------------------------
    def _load_initial(self, robot, model_dir):
        from pkm_dynamics import load_model
        return load_model(robot, model_dir=model_dir or None)

    @staticmethod
    def _instance(base, payload):
        mass, com, inertia = payload
        return base.with_payload(mass, com, inertia)

    def _install(self, base):
        """Swap to a new base model: each callback group picks it up before its next sample."""
        a, b = self._instance(base, self._payload), self._instance(base, self._payload)
        self._base = base
        self._stream.put(a)
        self._aux.put(b)

    # ---- streaming -------------------------------------------------------------------------
    def _reject(self, reason, detail, n=1):
        self.stats.reject(reason, n)
        n = self._warn(reason)
        if n is not None:
            extra = f' ({n} more since the last warning)' if n else ''
            self.get_logger().warn(f'sample dropped [{reason}]: {detail}{extra}')

    def _check_frame(self, header):
        if header.frame_id != self._p['base_frame']:
            raise SampleError('frame_id', f'frame_id {header.frame_id!r} != base_frame '
                              f'{self._p["base_frame"]!r}')

    def _record(self, topic, msg):
        """Log a message to record_path (if set); recording never disturbs the stream."""
        if self._recorder is None:
            return
        try:
            self._recorder.write(topic, msg)
        except Exception as exc:  # noqa: BLE001 - the sample is still processed, only not logged
            self.stats.inc('record_errors')
            if self._warn('record_error') is not None:
                self.get_logger().warn(f'record_path: message on {topic} not recorded: {exc}')

    def _on_part(self, kind, msg):
        self._record(self._topics[kind], msg)
        before = self._matcher.dropped_total
        out = self._matcher.add(kind, stamp_ns(msg.header.stamp), msg)
        lost = self._matcher.dropped_total - before
        if lost:
            self._reject('unmatched', f'{lost} pose/twist/accel message(s) without partners '
                         f'within sync_tolerance', lost)
        if out is None:
            return
        pose, twist, accel = out['pose'][1], out['twist'][1], out['accel'][1]
        self._process(pose.header, pose.pose, twist.twist, accel.accel, (twist.header, accel.header))

    def _on_state(self, msg):
        self._record(self._topics['state'], msg)
        self._process(msg.header, msg.pose, msg.twist, msg.accel, ())

    def _process(self, header, pose, twist, accel, other_headers):
        t0 = time.perf_counter()
        self.stats.inc('samples_in')
        model, swapped = self._stream.take()
        if swapped:
            self._active_model = model
            self.stats.inc('model_swaps')
        try:
            self._check_frame(header)
            for h in other_headers:
                self._check_frame(h)
            r = model.inverse_dynamics(*state_vectors(pose, twist, accel))
            effort = r.actuator_efforts.tolist()
            position = r.actuator_positions.tolist()
            velocity = r.actuator_velocities.tolist()
            if not finite_lists(effort, position, velocity):
                raise SampleError('non_finite_output', 'result contains NaN/inf')
        except Exception as exc:  # noqa: BLE001 - the node never crashes on a message
            self._reject(classify(exc), str(exc))
            return
        names = self._names if len(self._names) == model.dof else model.actuator_names
        js = JointState()
        js.header = header
        js.name = names
        js.position = f64(position)
        js.velocity = f64(velocity)
        js.effort = f64(effort)
        self.pub_efforts.publish(js)
        self._record(self.pub_efforts.topic_name, js)
        if self.pub_cmd is not None:
            self.pub_cmd.publish(self._command(effort, names))
        self.stats.inc('samples_out')
        self.stats.latency(time.perf_counter() - t0)

    @staticmethod
    def _command(efforts, names):
        cmd = Float64MultiArray()
        cmd.layout.dim = [MultiArrayDimension(label='actuators', size=len(efforts), stride=len(efforts))]
        cmd.data = f64(efforts)
        return cmd

    # ---- trajectory ------------------------------------------------------------------------
    def _on_trajectory(self, msg):
        self._record(self._topics['trajectory'], msg)
        self.stats.inc('trajectories_in')
        model, _ = self._aux.take()
        try:
            self._check_frame(msg.header)
            if len(msg.joint_names) > 1:
                raise SampleError('bad_trajectory', f'{len(msg.joint_names)} joints; expected one '
                                  '(the platform)')
            if not msg.points:
                raise SampleError('bad_trajectory', 'no points')
            cols = [[] for _ in range(6)]
            for i, pt in enumerate(msg.points):
                if len(pt.transforms) != 1 or len(pt.velocities) > 1 or len(pt.accelerations) > 1:
                    raise SampleError('bad_trajectory', f'point {i}: expected 1 transform and at most '
                                      '1 velocity/acceleration')
                tf = pt.transforms[0]
                pose = _PoseView(tf.translation, tf.rotation)
                vel = pt.velocities[0] if pt.velocities else _ZERO_TWIST
                acc = pt.accelerations[0] if pt.accelerations else _ZERO_TWIST
                for c, v in zip(cols, state_vectors(pose, vel, acc)):
                    c.append(v)
            r = model.inverse_dynamics(*cols, data=model.create_data())
            if not all_finite(r.actuator_efforts, r.actuator_positions, r.actuator_velocities,
                              r.actuator_accelerations):
                raise SampleError('non_finite_output', 'result contains NaN/inf')
        except Exception as exc:  # noqa: BLE001
            self._reject(classify(exc), f'trajectory: {exc}')
            return
        out = JointTrajectory()
        out.header = msg.header
        out.joint_names = self._names if len(self._names) == model.dof else model.actuator_names
        for i, pt in enumerate(msg.points):
            q = JointTrajectoryPoint()
            q.positions = r.actuator_positions[i].tolist()
            q.velocities = r.actuator_velocities[i].tolist()
            q.accelerations = r.actuator_accelerations[i].tolist()
            q.effort = r.actuator_efforts[i].tolist()
            q.time_from_start = pt.time_from_start
            out.points.append(q)
        self.pub_traj.publish(out)
        self._record(self.pub_traj.topic_name, out)
        self.stats.inc('trajectories_out')

    # ---- services --------------------------------------------------------------------------
    def _on_evaluate(self, request, response):
        try:
            model, _ = self._aux.take()
            st = request.state
            self._check_frame(st.header)
            r = model.inverse_dynamics(*state_vectors(st.pose, st.twist, st.accel),
                                       data=model.create_data())
            arrays = (r.actuator_efforts, r.actuator_positions, r.actuator_velocities,
                      r.platform_wrench, r.leg_joint_positions)
            if not all_finite(*arrays):
                raise SampleError('non_finite_output', 'result contains NaN/inf')
            response.joint_names = (self._names if len(self._names) == model.dof
                                    else list(model.actuator_names))
            response.effort = r.actuator_efforts.tolist()
            response.actuator_position = r.actuator_positions.tolist()
            response.actuator_velocity = r.actuator_velocities.tolist()
            response.platform_wrench = r.platform_wrench.tolist()
            response.leg_joint_positions = r.leg_joint_positions.ravel().tolist()
            response.success = True
            response.message = f'ok ({model.name})'
            self.stats.inc('evaluations')
        except Exception as exc:  # noqa: BLE001 - never raises
            response.success = False
            response.message = f'{classify(exc)}: {exc}'
            self.stats.inc('evaluations_failed')
        return response

    def _on_regenerate(self, request, response):
        response.success = False
        if not self._regen_lock.acquire(blocking=False):
            response.message = 'busy: another regeneration is running'
            return response
        try:
            what = 'definition_yaml' if request.definition_yaml else repr(request.robot)
            self.stats.regeneration = f'running ({what})'
            try:
                path = regen.prepare(request.robot, request.definition_yaml, self._request_dir)
                summary = regen.generate(path, self._p['model_dir'])
                response.model_path = str(summary.get('model_path', ''))
                response.definition_sha256 = str(summary.get('definition_sha256', ''))
                response.generation_seconds = float(summary.get('generation_seconds', 0.0))
                response.weighted_operations = int(summary.get('weighted_operations', 0))
                msg = f'generated {path.name} in {response.generation_seconds:.2f} s'
                if request.activate:
                    base = regen.load(path, self._p['model_dir'])
                    self._check_joint_names(self._p['joint_names'], base)
                    self._install(base)
                    msg += f'; activated {base.name} ({base.structure_sha256[:12]})'
                response.success = True
                response.message = msg
                self.stats.inc('regenerations_ok')
                self.stats.regeneration = f'idle (last ok: {msg})'
                self.get_logger().info(f'regeneration: {msg}')
            except Exception as exc:  # noqa: BLE001 - the old model stays
                response.success = False
                response.message = f'{exc}; the current model stays active'
                self.stats.inc('regenerations_failed')
                self.stats.regeneration = f'idle (last failed: {exc})'[:500]
                self.get_logger().warn(f'regeneration failed: {exc}')
        finally:
            self._regen_lock.release()
        return response

    # ---- diagnostics and shutdown ----------------------------------------------------------
    def publish_diagnostics(self):
        if self._recorder is not None:     # bounds what a crash can lose to about a second
            try:
                self._recorder.flush()
            except Exception as exc:  # noqa: BLE001
                self.get_logger().error(f'record_path: {exc}')
        try:
            model = self._active_model
            st = DiagnosticStatus()
            st.name = f'{self.get_name()}: inverse dynamics'
            st.hardware_id = model.name
            new_rejects = self.stats.rejected_since_last_report()
            failed = 'last failed' in self.stats.regeneration
            st.level = DiagnosticStatus.WARN if (new_rejects or failed) else DiagnosticStatus.OK
            st.message = (f'{new_rejects} sample(s) rejected in the last period' if new_rejects
                          else 'last regeneration failed' if failed else 'ok')
            extra = {'payload_mass': self._payload[0], 'base_frame': self._p['base_frame']}
            st.values = [KeyValue(key=k, value=v) for k, v in diagnostic_values(self.stats, model, extra)]
            arr = DiagnosticArray()
            arr.header.stamp = self.get_clock().now().to_msg()
            arr.status = [st]
            self.pub_diag.publish(arr)
        except Exception as exc:  # noqa: BLE001
            self.get_logger().error(f'diagnostics: {exc}')

    def publish_zero_efforts(self):
        """One zero command, so forward controllers do not hold the last effort forever."""
        n = self._active_model.dof
        names = self._names if len(self._names) == n else self._active_model.actuator_names
        js = JointState()
        js.header.stamp = self.get_clock().now().to_msg()
        js.header.frame_id = self._p['base_frame']
        js.name = names
        js.effort = [0.0] * n
        self.pub_efforts.publish(js)
        if self.pub_cmd is not None:
            self.pub_cmd.publish(self._command([0.0] * n, names))

    def destroy_node(self):
        self._stream_thread.stop()
        return super().destroy_node()

    def close(self):
        """Stop: zero efforts if asked, then destroy the node. Call before rclpy.shutdown()."""
        if self._closed:
            return
        self._closed = True
        self._stream_thread.stop()
        if self._p['zero_on_shutdown'] and self.context.ok():
            try:
                self.publish_zero_efforts()
            except Exception as exc:  # noqa: BLE001
                self.get_logger().error(f'zero_on_shutdown: {exc}')
        if self._recorder is not None:
            try:
                self._recorder.close()
            except Exception as exc:  # noqa: BLE001
                self.get_logger().error(f'record_path: {exc}')
        self.destroy_node()


class _PoseView:
    __slots__ = ('position', 'orientation')

    def __init__(self, position, orientation):
        self.position, self.orientation = position, orientation


class _Zero3:
    x = y = z = 0.0


class _ZeroTwist:
    linear = angular = _Zero3()


_ZERO_TWIST = _ZeroTwist()


def main(args=None):
    from rclpy.signals import SignalHandlerOptions
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        node = PkmDynamicsNode()
    except Exception as exc:  # noqa: BLE001 - bad parameter or definition: refuse with the reason
        print(f'pkm_dynamics_node: {exc}', flush=True)
        rclpy.try_shutdown()
        return 2
    spin_until_stopped(node, stop, node.close)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
