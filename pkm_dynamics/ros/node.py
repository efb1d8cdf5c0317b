"""pkm_dynamics_node: feedforward actuator efforts from platform states (a thin shell around
:func:`pkm_dynamics.load_model`; no dynamics are computed here). A managed (lifecycle) node:
configure loads the precompiled model (never SymPy here), activate starts publishing, deactivate
stops it; ``autostart`` (default true) does both at startup.

Inputs (relative names): platform/pose + platform/twist + platform/accel (matched by stamp),
platform/state (PlatformState), platform/trajectory (MultiDOFJointTrajectory).
Outputs: ~/joint_efforts, ~/leg_joint_states (JointState), ~/joint_trajectory (JointTrajectory),
optional effort_command_topic (Float64MultiArray), /diagnostics (1 Hz, and at once on a watchdog
error). Services: ~/evaluate (EvaluateInverseDynamics), ~/regenerate_model (RegenerateModel).
The stream inputs live on their own nodes and executors (stream.py): ``<name>_stream`` has
platform/state (a raw subscription), ``<name>_stream_parts`` the pose/twist/accel triple.
"""
import tempfile
import threading
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, PoseStamped, TwistStamped
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rclpy.parameter import Parameter
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSCompatibility, QoSProfile,
                       ReliabilityPolicy, qos_check_compatible, qos_profile_sensor_data)
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, MultiDOFJointTrajectory

from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.ros.interfaces import (INTERFACE_PACKAGE, EvaluateInverseDynamics, PlatformState,
                                         RegenerateModel)

from pkm_dynamics.ros import regen
from pkm_dynamics.ros.convert import (STATUS_OF_REASON, SampleError, all_finite, bounded, classify,
                                      f64, fill_wrench, finite_lists, flat_state, leg_joint_names,
                                      platform_state_from_cdr, stamp_ns, state_vectors,
                                      state_vectors_of)
from pkm_dynamics.ros.matcher import StampMatcher
from pkm_dynamics.ros.params import MIB, PARAMETERS, PAYLOAD_PARAMS, validate
from pkm_dynamics.ros.stats import Stats, Throttle, diagnostic_values
from pkm_dynamics.ros.realtime import CpuLatencyRequest
from pkm_dynamics.ros.stream import StreamRunner, run_node_process
from pkm_dynamics.ros.trajectory import trajectory_efforts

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
WATCHDOG_S = 0.1
STREAM_INPUT_TYPES = {'pose': 'geometry_msgs/msg/PoseStamped',
                      'twist': 'geometry_msgs/msg/TwistStamped',
                      'accel': 'geometry_msgs/msg/AccelStamped',
                      'state': f'{INTERFACE_PACKAGE}/msg/PlatformState'}


class StartupError(PkmDynamicsError):
    """autostart could not configure/activate the node; the message says what to do."""

    reason = 'startup'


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


class PkmDynamicsNode(LifecycleNode):
    def __init__(self, node_name='pkm_dynamics', **kwargs):
        super().__init__(node_name, **kwargs)
        try:
            self._declare_parameters()
            self._p = {name: validate(name, self._param_value(name)) for name in PARAMETERS}
        except Exception:
            self.destroy_node()
            raise
        self.stats = Stats()
        self._warn = Throttle(1.0)
        self._state = 'unconfigured'
        self._closed = False
        self._publishing = False
        self._base = self._active_model = self._stream = self._aux = None
        self._stream_work = None
        self._sample_lock = threading.Lock()     # both stream lanes share _stream_work
        self._efforts_js = self._efforts_names = None
        self._qos_reported = set()
        self._runner = self._recorder = None
        self._cpu_latency = CpuLatencyRequest(self._p['cpu_dma_latency_us'])
        self._cpu_latency_refused = ''
        self._configure_error = ''
        self._watchdog_problem = ''
        self._reported_stream_errors = 0
        self._internal_set = False
        self._payload = tuple(self._p[k] for k in PAYLOAD_PARAMS)
        self._names = []
        self._request_dir = tempfile.mkdtemp(prefix='pkm_dynamics_requests_')
        self._regen_lock = threading.Lock()
        self._cancel = threading.Event()
        self._matcher = StampMatcher(int(round(self._p['sync_tolerance'] * 1e9)), capacity=200)
        self._create_interfaces()
        self._diag_lock = threading.Lock()
        # The watchdog is a plain thread, not a timer: every wake-up of the main executor
        # rebuilds its wait set over about thirty entities in Python, holding the GIL that the
        # stream thread needs (at 20 Hz, README "Threads and performance").
        self._watchdog_stop = threading.Event()
        self._watchdog_thread = threading.Thread(target=self._watchdog_loop, daemon=True,
                                                 name=f'{self.get_name()}_watchdog')
        self._watchdog_thread.start()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        if self._p['autostart']:
            self._autostart()

    def _create_interfaces(self):
        """Publishers, services and timers exist in every lifecycle state; nothing is
        published unless the node is active."""
        p = self._p
        self.pub_efforts = self.create_publisher(JointState, '~/joint_efforts', OUTPUT_QOS)
        self.pub_legs = self.create_publisher(JointState, '~/leg_joint_states', OUTPUT_QOS)
        self.pub_traj = self.create_publisher(JointTrajectory, '~/joint_trajectory', OUTPUT_QOS)
        self.pub_cmd = (self.create_publisher(Float64MultiArray, p['effort_command_topic'], OUTPUT_QOS)
                        if p['effort_command_topic'] else None)
        self.pub_diag = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        aux, diag = MutuallyExclusiveCallbackGroup(), MutuallyExclusiveCallbackGroup()
        self._topics = {k: self.resolve_topic_name(f'platform/{k}')
                        for k in ('pose', 'twist', 'accel', 'state', 'trajectory')}
        self.create_subscription(MultiDOFJointTrajectory, 'platform/trajectory', self._on_trajectory,
                                 RELIABLE_INPUT_QOS, callback_group=aux,
                                 event_callbacks=SubscriptionEventCallbacks(
                                     **self._event_callbacks('platform/trajectory')))
        self.create_service(EvaluateInverseDynamics, '~/evaluate', self._on_evaluate,
                            callback_group=aux)
        # reentrant: a second request runs at once and gets BUSY instead of queueing
        self.create_service(RegenerateModel, '~/regenerate_model', self._on_regenerate,
                            callback_group=ReentrantCallbackGroup())
        self.create_timer(1.0, self._once_a_second, callback_group=diag)

    def _autostart(self):
        problem = None
        if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
            problem = self._configure_error or 'configure failed'
        elif self.trigger_activate() != TransitionCallbackReturn.SUCCESS:
            problem = 'activate failed'
        if problem:
            self.close()
            raise StartupError(problem)

    # ---- lifecycle -------------------------------------------------------------------------
    def on_configure(self, state):
        try:
            self._configure()
        except Exception as exc:  # noqa: BLE001 - refuse the transition with the reason
            self._configure_error = bounded(f'configure failed: {exc}')
            self.get_logger().error(self._configure_error)
            self._teardown()
            return TransitionCallbackReturn.FAILURE
        self._state = 'inactive'
        return TransitionCallbackReturn.SUCCESS

    def _configure(self):
        p = self._p
        base = self._load_initial(p['robot'], p['model_dir'])
        self._check_joint_names(p['joint_names'], base)
        self._base = base
        self._stream = _Slot(self._instance(base, self._payload))
        self._aux = _Slot(self._instance(base, self._payload))
        self._active_model = self._stream.model
        self._names = self._joint_names_for(self._active_model)
        if p['record_path']:      # an existing or unwritable file refuses configure (BagError)
            from pkm_dynamics.ros.recorder import Recorder
            self._recorder = Recorder(p['record_path'], Recorder.robot_info(
                base, node_name=self.get_name(), base_frame=p['base_frame']),
                clock=lambda: self.get_clock().now().nanoseconds, overwrite=False)
        self._runner = StreamRunner(self, log_error=self._log_stream_error,
                                    on_gap=self._on_sequence_gap,
                                    priority=p['realtime_priority'])
        # platform/state alone on the default stream lane, the matched triple on a lane of its
        # own: each executor then waits on its own topics only. No QoS event handlers there
        # (a waitable each, polled per message): _check_input_qos looks once a second instead.
        qos = INPUT_QOS[p['input_qos']]
        for typ, topic, cb, lane in (
                (PoseStamped, 'platform/pose', lambda m: self._on_part('pose', m), 'parts'),
                (TwistStamped, 'platform/twist', lambda m: self._on_part('twist', m), 'parts'),
                (AccelStamped, 'platform/accel', lambda m: self._on_part('accel', m), 'parts'),
                (PlatformState, 'platform/state', self._on_state, '')):
            self._runner.subscribe(typ, topic, cb, qos, lane=lane, raw=topic == 'platform/state')
        self._runner.start()
        self.get_logger().info(
            f'model {base.name} ({base.structure_sha256[:12]}) from {base.definition.source}; '
            f'actuators {self._names}; frame {p["base_frame"]!r}; input QoS {p["input_qos"]}')

    def on_activate(self, state):
        refused = self._cpu_latency.hold()      # released on deactivate, cleanup, shutdown
        if refused:
            self._cpu_latency_refused = refused
            self.get_logger().warning(f'cpu_dma_latency_us: {refused}')
        self._publishing = True
        self._state = 'active'
        return super().on_activate(state)

    def on_deactivate(self, state):
        self._stop_publishing()
        self._state = 'inactive'
        return super().on_deactivate(state)

    def _stop_publishing(self):
        if self._publishing and self._p['zero_on_shutdown'] and self.context.ok():
            try:
                self.publish_zero_efforts()
            except Exception as exc:  # noqa: BLE001
                self.get_logger().error(f'zero_on_shutdown: {exc}')
        self._publishing = False
        self._cpu_latency.release()

    def on_cleanup(self, state):
        self._teardown()
        self._state = 'unconfigured'
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        self._stop_publishing()
        self._teardown()
        self._state = 'finalized'
        return TransitionCallbackReturn.SUCCESS

    def on_error(self, state):
        self._publishing = False
        self._teardown()
        self._state = 'unconfigured'
        return TransitionCallbackReturn.SUCCESS

    def _teardown(self):
        self._cpu_latency.release()
        runner, self._runner = self._runner, None
        if runner is not None:
            runner.stop()
        rec, self._recorder = self._recorder, None
        if rec is not None:
            try:
                rec.close()
            except Exception as exc:  # noqa: BLE001
                self.get_logger().error(f'record_path: {exc}')
        self._base = self._active_model = self._stream = self._aux = None
        self._stream_work = None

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
            default = Parameter.Type.STRING_ARRAY if spec.type == 'string_array' else spec.default
            self.declare_parameter(name, default, d)

    def _param_value(self, name):
        try:
            return self.get_parameter(name).value
        except Exception:  # noqa: BLE001 - a typed parameter without a value
            return None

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
                if prm.name not in PARAMETERS:       # use_sim_time and the other rclpy ones
                    continue
                if prm.name == 'robot' and not self._internal_set:
                    return SetParametersResult(successful=False, reason='robot is read-only at run '
                                               'time; switch with ~/regenerate_model')
                new[prm.name] = validate(prm.name, prm.value)
            if self._base is not None:
                self._check_joint_names(new['joint_names'], self._base)
            payload = tuple(new[k] for k in PAYLOAD_PARAMS)
            models = None
            if payload != self._payload and self._base is not None:
                models = (self._instance(self._base, payload), self._instance(self._base, payload))
        except Exception as exc:  # refuse with the reason, never raise into rclpy
            return SetParametersResult(successful=False, reason=bounded(exc))
        self._p = new
        self._payload = payload
        self._matcher.tolerance_ns = int(round(new['sync_tolerance'] * 1e9))
        if self._base is not None:
            self._names = self._joint_names_for(self._base)
        if models is not None:
            self._stream.put(models[0])
            self._aux.put(models[1])
        return SetParametersResult(successful=True)

    # ---- models ----------------------------------------------------------------------------
    def _load_initial(self, robot, model_dir):
        from pkm_dynamics import load_model
        return load_model(robot, model_dir=model_dir or None, generate=False)

    @staticmethod
    def _instance(base, payload):
        mass, com, inertia = payload
        return base.with_payload(mass, com, inertia)

    def _install(self, base, robot):
        """Swap to a new base model: each callback group picks it up before its next sample;
        the robot parameter then names it."""
        a, b = self._instance(base, self._payload), self._instance(base, self._payload)
        self._base = base
        self._stream.put(a)
        self._aux.put(b)
        self._internal_set = True
        try:
            self.set_parameters([Parameter('robot', value=str(robot))])
        finally:
            self._internal_set = False

    # ---- events, errors, watchdog ----------------------------------------------------------
    def _event_callbacks(self, topic):
        return dict(incompatible_qos=lambda ev: self._on_incompatible_qos(topic, ev))

    def _on_incompatible_qos(self, topic, event):
        self._warn_incompatible(topic, f'policy id {event.last_policy_kind}; total '
                                f'{event.total_count}')

    def _check_input_qos(self):
        """Log every publisher on a stream input that the subscription cannot hear, once per
        publisher: an incompatible offered QoS (rclpy.qos.qos_check_compatible; also counted in
        incompatible_qos) or another message type. The stream nodes carry no event handlers
        (each would be polled for every message), so this graph check, once a second, replaces
        rclpy's incompatible-QoS/type events there."""
        if self._runner is None:
            return
        sub_qos = INPUT_QOS[self._p['input_qos']]
        present = set()
        for kind, msg_type in STREAM_INPUT_TYPES.items():
            topic = self._topics[kind]
            for info in self.get_publishers_info_by_topic(topic):
                key = (topic, bytes(info.endpoint_gid))
                present.add(key)
                if key in self._qos_reported:
                    continue
                self._qos_reported.add(key)
                who = bounded(f'{info.node_namespace.rstrip("/")}/{info.node_name}', 100)
                verdict, reason = qos_check_compatible(info.qos_profile, sub_qos)
                if info.topic_type != msg_type:
                    self.get_logger().warn(f'{topic}: a publisher of another type is ignored '
                                           f'({who}: {bounded(info.topic_type, 100)}, expected '
                                           f'{msg_type})')
                elif verdict == QoSCompatibility.ERROR:
                    self._warn_incompatible(topic, f'{who}: {bounded(reason, 200)}')
        self._qos_reported &= present

    def _warn_incompatible(self, topic, detail):
        self.stats.inc('incompatible_qos')
        self.get_logger().warn(
            f'{topic}: a publisher with an incompatible QoS is ignored ({detail}); this '
            f'subscription uses input_qos {self._p["input_qos"]!r}: publish RELIABLE or set '
            'input_qos: sensor_data')

    def _on_sequence_gap(self, topic, n):
        self.stats.inc('input_lost', n)
        if self._warn('input_lost') is not None:
            self.get_logger().warn(f'{topic}: {n} message(s) lost before the node took them '
                                   f'(publication sequence gap; input_qos {self._p["input_qos"]!r})')

    def _log_stream_error(self, text):
        if self._warn('stream_error') is not None:
            self.get_logger().error(text)

    def _once_a_second(self):
        try:
            self._check_input_qos()
        except Exception as exc:  # noqa: BLE001 - never raise into the executor
            if self._warn('qos_check_error') is not None:
                self.get_logger().error(f'input QoS check: {type(exc).__name__}: {exc}')
        self.publish_diagnostics()

    def _watchdog_loop(self):
        while not self._watchdog_stop.wait(WATCHDOG_S / 2) and self.context.ok():
            try:
                self._watchdog()
            except Exception as exc:  # noqa: BLE001 - the watchdog itself keeps running
                if self._warn('watchdog_error') is not None:
                    self.get_logger().error(f'watchdog: {type(exc).__name__}: {exc}')

    def _watchdog(self):
        """ERROR at once when the stream is not served: its thread died, or a callback has not
        returned for WATCHDOG_S while the node is active."""
        runner = self._runner
        problem = ''
        if runner is not None and self._publishing:
            busy = runner.busy_since
            if not runner.alive:
                problem = runner.dead_reason or 'the stream executor is not running'
            elif busy is not None and time.monotonic() - busy > WATCHDOG_S:
                problem = (f'a stream callback has not returned for '
                           f'{(time.monotonic() - busy) * 1e3:.0f} ms: samples are not served')
        changed = problem != self._watchdog_problem
        self._watchdog_problem = problem
        if changed and problem:
            self.get_logger().error(f'watchdog: {problem}')
        if changed:
            self.publish_diagnostics()

    # ---- streaming -------------------------------------------------------------------------
    def _reject(self, reason, detail, n=1):
        self.stats.reject(reason, n)
        n = self._warn(reason)
        if n is not None:
            extra = f' ({n} more since the last warning)' if n else ''
            self.get_logger().warn(f'sample dropped [{reason}]: {bounded(detail, 300)}{extra}')

    def _check_frame(self, header):
        if header.frame_id != self._p['base_frame']:
            raise SampleError('frame_id', f'frame_id {header.frame_id[:64]!r} != base_frame '
                              f'{self._p["base_frame"]!r}')

    def _record(self, topic, msg, type_name=None):
        """Log a message to record_path (if set); recording never disturbs the stream. ``msg``:
        a message, or its CDR bytes with ``type_name``."""
        rec = self._recorder
        if rec is None:
            return
        try:
            if not rec.write(topic, msg, type_name=type_name) and not rec.closed:
                self.stats.inc('record_errors')     # the recorder's queue is full: not recorded
        except Exception as exc:  # noqa: BLE001 - the sample is still processed, only not logged
            self.stats.inc('record_errors')
            if self._warn('record_error') is not None:
                self.get_logger().warn(f'record_path: message on {topic} not recorded: {exc}')

    def _on_part(self, kind, msg):
        self._record(self._topics[kind], msg)
        if not self._publishing:
            self.stats.inc('samples_inactive')
            return
        m = self._matcher
        before, jumps = m.dropped_total, m.time_jumps
        out = m.add(kind, stamp_ns(msg.header.stamp), msg)
        if m.time_jumps != jumps:
            self._reject('time_jump', f'{kind} stamp {msg.header.stamp.sec} s jumped; the '
                         'matcher restarted from the new time', m.time_jumps - jumps)
        lost = m.dropped_total - before
        if lost:
            self._reject('unmatched', f'{lost} pose/twist/accel message(s) without partners '
                         f'within sync_tolerance', lost)
        if out is None:
            return
        pose, twist, accel = out['pose'][1], out['twist'][1], out['accel'][1]
        values = flat_state(pose.pose, twist.twist, accel.accel)
        with self._sample_lock:
            self._process(pose.header, values, (twist.header, accel.header))

    def _on_state(self, data):
        """platform/state arrives serialized (a raw subscription): platform_state_from_cdr reads
        the header and the 19 floats without building the eleven nested message objects rclpy
        would (after the publish, the largest cost of a sample: README "Threads and performance").
        The recording keeps those bytes as they came (no second serialization) when they decode."""
        try:
            header, values = platform_state_from_cdr(data)
        except ValueError as exc:
            header, values = None, exc       # undecodable: never recorded, rejected if active
        if header is not None and self._recorder is not None:
            self._record(self._topics['state'], data, type_name=STREAM_INPUT_TYPES['state'])
        if not self._publishing:
            self.stats.inc('samples_inactive')
            return
        if header is None:
            self._reject('invalid_state', f'platform/state: message {values}')
            return
        with self._sample_lock:
            self._process(header, values, ())

    def _process(self, header, values, other_headers):
        """One sample: ``values`` are the 19 floats of convert.flat_state."""
        t0 = time.perf_counter()
        self.stats.inc('samples_in')
        model, swapped = self._stream.take()
        if swapped or self._stream_work is None or self._stream_work[0] is not model:
            if swapped:
                self._active_model = model
                self.stats.inc('model_swaps')
            # the stream's own Data (warm start) and result buffer: the lean call allocates nothing
            self._stream_work = (model, model.create_data(), np.empty(model.out_size))
        _, data, out = self._stream_work
        try:
            self._check_frame(header)
            for h in other_headers:
                self._check_frame(h)
            model.inverse_dynamics_into(data, out, *state_vectors_of(values))
            lay = model.out_layout
            effort = out[lay['actuator_efforts']].tolist()
            position = out[lay['actuator_positions']].tolist()
            velocity = out[lay['actuator_velocities']].tolist()
            legs_q = out[lay['leg_joint_positions']].tolist()
            legs_qd = out[lay['leg_joint_velocities']].tolist()
            if not finite_lists(effort, position, velocity, legs_q, legs_qd):
                raise SampleError('non_finite_output', 'result contains NaN/inf')
        except Exception as exc:  # noqa: BLE001 - the node never crashes on a message
            self._reject(classify(exc), str(exc))
            return
        names = self._names if len(self._names) == model.dof else model.actuator_names
        leg_shape = (len(model.definition.legs), model.definition.n_leg_joints)
        self._publish_sample(header, names, effort, position, velocity, leg_shape, legs_q, legs_qd)
        self._publish_coupling_angles(model, header, values, legs_q, leg_shape)
        self.stats.inc('samples_out')
        self.stats.latency(time.perf_counter() - t0)

    def _publish_sample(self, header, names, effort, position, velocity, leg_shape, legs_q, legs_qd):
        js = self._efforts_msg(names)
        js.header, js.position, js.velocity = header, f64(position), f64(velocity)
        js.effort = f64(effort)
        self.pub_efforts.publish(js)
        self._record(self.pub_efforts.topic_name, js)     # serialized at once: reuse is safe
        if self.pub_cmd is not None:
            self.pub_cmd.publish(self._command(effort))
        if self.pub_legs.get_subscription_count():     # built only for a listener (CPU per sample)
            legs = JointState(header=header, name=self._leg_names(*leg_shape),
                              position=f64(legs_q), velocity=f64(legs_qd))
            self.pub_legs.publish(legs)

    def _efforts_msg(self, names):
        """The stream's one ~/joint_efforts message, filled in place for every sample (publish
        copies it at once; the constructor and the name list's per-element checks cost more than
        the dynamics). Only the stream lanes (under _sample_lock) use it."""
        js = self._efforts_js
        if js is None or self._efforts_names is not names:
            js = self._efforts_js = JointState(name=names)
            self._efforts_names = names
        return js

    COUPLING_ANGLE_PERIOD = 0.02    # s: at most 50 Hz (a viewer's rate; the solve costs ms)

    def _publish_coupling_angles(self, model, header, values, legs_q, leg_shape):
        """The coupling-row angles that close every leg chain on the platform (URDF joint names
        of `pkm-dynamics urdf`), positions only, on ~/leg_joint_states at most every
        COUPLING_ANGLE_PERIOD: robot_state_publisher merges them with the leg joints published
        for every sample. Only for a listener; a pose that does not close is counted, never fatal."""
        now = time.monotonic()
        if (not self.pub_legs.get_subscription_count()
                or now - getattr(self, '_coupling_last', -1.0) < self.COUPLING_ANGLE_PERIOD):
            return
        self._coupling_last = now
        from pkm_dynamics.kinematics.leg_frames import LegChains
        from pkm_dynamics.core.rotations import quaternion_to_matrix
        from pkm_dynamics.export.urdf import joint_names

        cache = getattr(self, '_coupling_cache', None)
        if cache is None or cache[0] is not model.definition or cache[1] is not model.values:
            names = [n for leg in joint_names(model.definition) for n in leg[leg_shape[1]:]]
            cache = self._coupling_cache = [model.definition, model.values, LegChains(model.definition, model.values),
                                            names, None]
        try:
            qc = cache[2].coupling_positions(np.reshape(legs_q, leg_shape), list(values[0:3]),
                                             quaternion_to_matrix(list(values[3:7])), start=cache[4])
        except PkmDynamicsError:
            cache[4] = None
            self.stats.inc('coupling_angle_failures')
            return
        cache[4] = qc
        self.pub_legs.publish(JointState(header=header, name=cache[3], position=f64(qc.ravel().tolist())))

    def _leg_names(self, n_legs, n_joints):
        cached = getattr(self, '_leg_names_cache', None)
        if cached is None or cached[0] != (n_legs, n_joints):
            cached = self._leg_names_cache = ((n_legs, n_joints), leg_joint_names(n_legs, n_joints))
        return cached[1]

    @staticmethod
    def _command(efforts):
        cmd = Float64MultiArray()
        cmd.layout.dim = [MultiArrayDimension(label='actuators', size=len(efforts), stride=len(efforts))]
        cmd.data = f64(efforts)
        return cmd

    # ---- trajectory ------------------------------------------------------------------------
    def _on_trajectory(self, msg):
        self._record(self._topics['trajectory'], msg)
        self.stats.inc('trajectories_in')
        if not self._publishing:
            self.stats.inc('samples_inactive')
            return
        model, _ = self._aux.take()
        try:
            self._check_frame(msg.header)
            names = self._names if len(self._names) == model.dof else model.actuator_names
            out = trajectory_efforts(model, msg, names)
        except Exception as exc:  # noqa: BLE001
            self._reject(classify(exc), f'trajectory: {exc}')
            return
        self.pub_traj.publish(out)
        self._record(self.pub_traj.topic_name, out)
        self.stats.inc('trajectories_out')

    # ---- services --------------------------------------------------------------------------
    def _on_evaluate(self, request, response):
        cls = EvaluateInverseDynamics.Response
        try:
            if self._aux is None:
                raise SampleError('internal_error', f'the node is {self._state}: configure it first')
            model, _ = self._aux.take()
            st = request.state
            self._check_frame(st.header)
            r = model.inverse_dynamics(*state_vectors(st.pose, st.twist, st.accel),
                                       data=model.create_data())
            if not all_finite(r.actuator_efforts, r.actuator_positions, r.actuator_velocities,
                              r.platform_wrench, r.leg_joint_positions, r.leg_joint_velocities):
                raise SampleError('non_finite_output', 'result contains NaN/inf')
            names = self._names if len(self._names) == model.dof else list(model.actuator_names)
            a = response.actuators
            a.header = st.header
            a.name, a.effort = names, r.actuator_efforts.tolist()
            a.position, a.velocity = r.actuator_positions.tolist(), r.actuator_velocities.tolist()
            legs = response.leg_joints
            legs.header = st.header
            legs.name = leg_joint_names(*r.leg_joint_positions.shape)
            legs.position = r.leg_joint_positions.ravel().tolist()
            legs.velocity = r.leg_joint_velocities.ravel().tolist()
            response.platform_wrench_rows = fill_wrench(response.platform_wrench,
                                                        model.platform_dof, r.platform_wrench)
            response.status = cls.OK
            response.message = f'ok ({model.name})'
            self.stats.inc('evaluations')
        except Exception as exc:  # noqa: BLE001 - never raises
            reason = classify(exc)
            response = cls(status=getattr(cls, STATUS_OF_REASON.get(reason, 'INTERNAL')),
                           message=bounded(f'{reason}: {exc}'))
            self.stats.inc('evaluations_failed')
        return response

    def _on_regenerate(self, request, response):
        cls = RegenerateModel.Response
        if not self._p['allow_regeneration']:
            return cls(status=cls.DISABLED, message='regeneration is off (parameter '
                       'allow_regeneration is false); the current model stays active')
        if not self._regen_lock.acquire(blocking=False):
            return cls(status=cls.BUSY, message='busy: another regeneration is running; the '
                       'current model stays active')
        try:
            return self._regenerate(request, cls)
        finally:
            self._regen_lock.release()

    def _regenerate(self, request, cls):
        response = cls()
        what = 'definition_yaml' if request.definition_yaml else bounded(repr(request.robot), 80)
        self.stats.regeneration = f'running ({what})'
        try:
            if request.activate and self._base is None:
                raise regen.RegenError(f'the node is {self._state}: configure it first', 'REFUSED')
            path = regen.prepare(request.robot, request.definition_yaml, self._request_dir,
                                 self._p['definition_dirs'])
            summary = regen.generate(path, self._p['model_dir'], self._p['regeneration_timeout'],
                                     self._p['regeneration_memory_mib'] * MIB, self._cancel)
            response.model_path = str(summary.get('model_path', ''))[:400]
            response.definition_sha256 = str(summary.get('definition_sha256', ''))[:64]
            response.generation_seconds = float(summary.get('generation_seconds', 0.0))
            response.weighted_operations = int(summary.get('weighted_operations', 0))
            msg = f'generated {path.name} in {response.generation_seconds:.2f} s'
            if request.activate:
                base = regen.load(path, self._p['model_dir'])
                self._check_joint_names(self._p['joint_names'], base)
                self._install(base, request.robot if not request.definition_yaml else path)
                response.active = True
                msg += f'; activated {base.name} ({base.structure_sha256[:12]})'
            response.success, response.status = True, cls.OK
            response.message = bounded(msg)
            self.stats.inc('regenerations_ok')
            self.stats.regeneration = bounded(f'idle (last ok: {msg})')
            self.get_logger().info(f'regeneration: {response.message}')
        except Exception as exc:  # noqa: BLE001 - the old model stays
            status = getattr(exc, 'status', 'FAILED')
            text = str(exc) if isinstance(exc, regen.RegenError) else f'{type(exc).__name__}: {exc}'
            response = cls(status=getattr(cls, status, cls.FAILED), success=False,
                           message=bounded(f'{text}; the current model stays active'))
            self.stats.inc('regenerations_failed')
            self.stats.regeneration = bounded(f'idle (last failed: {text})')
            self.get_logger().warn(f'regeneration failed: {bounded(text, 300)}')
        return response

    # ---- diagnostics and shutdown ----------------------------------------------------------
    def _diagnostic_level(self):
        """(level, message) of the node's DiagnosticStatus."""
        errors = self._runner.errors if self._runner is not None else 0
        new_errors, self._reported_stream_errors = (errors - self._reported_stream_errors, errors)
        if self._watchdog_problem:
            return DiagnosticStatus.ERROR, bounded(self._watchdog_problem, 200)
        if new_errors > 0:
            return DiagnosticStatus.ERROR, bounded(f'{new_errors} stream callback failure(s): '
                                                   f'{self._runner.last_error}', 200)
        if self._state != 'active':
            return DiagnosticStatus.WARN, f'lifecycle state {self._state}: not publishing'
        new_rejects = self.stats.rejected_since_last_report()
        if new_rejects:
            return DiagnosticStatus.WARN, f'{new_rejects} sample(s) rejected in the last period'
        if 'last failed' in self.stats.regeneration:
            return DiagnosticStatus.WARN, 'last regeneration failed'
        return DiagnosticStatus.OK, 'ok'

    def publish_diagnostics(self):
        with self._diag_lock:     # the 1 Hz timer and the watchdog thread both publish
            self._publish_diagnostics()

    def _realtime_status(self, runner):
        """What realtime_priority and cpu_dma_latency_us got (a refusal is shown, not hidden)."""
        prio = self._p['realtime_priority']
        if not prio:
            scheduling = 'normal'
        elif runner is not None and runner.priority_refused:
            scheduling = f'normal ({runner.priority_refused})'
        else:
            scheduling = f'SCHED_FIFO {prio}'
        latency = self._p['cpu_dma_latency_us']
        if latency < 0:
            request = 'none'
        elif self._cpu_latency.held:
            request = f'{latency} us held'
        else:
            request = f'not held ({self._cpu_latency_refused})' if self._cpu_latency_refused else (
                f'{latency} us while active')
        return {'stream_scheduling': scheduling, 'cpu_dma_latency': request}

    def _publish_diagnostics(self):
        rec = self._recorder
        if rec is not None:     # bounds what a crash can lose to about a second
            try:
                rec.flush()
            except Exception as exc:  # noqa: BLE001
                self.get_logger().error(f'record_path: {exc}')
        try:
            st = DiagnosticStatus(name=f'{self.get_name()}: inverse dynamics')
            st.level, st.message = self._diagnostic_level()
            runner, model = self._runner, self._active_model
            extra = {'lifecycle_state': self._state, 'payload_mass': self._payload[0],
                     'base_frame': self._p['base_frame'],
                     'stream_errors': runner.errors if runner else 0,
                     'last_stream_error': runner.last_error if runner else '',
                     'watchdog': self._watchdog_problem or 'ok', **self._realtime_status(runner)}
            if model is not None:
                st.hardware_id = model.name
                pairs = diagnostic_values(self.stats, model, extra)
            else:
                pairs = list(extra.items())
            st.values = [KeyValue(key=k, value=bounded(v, 400)) for k, v in pairs]
            arr = DiagnosticArray(status=[st])
            arr.header.stamp = self.get_clock().now().to_msg()
            self.pub_diag.publish(arr)
        except Exception as exc:  # noqa: BLE001
            self.get_logger().error(f'diagnostics: {exc}')

    def publish_zero_efforts(self):
        """One zero command, so forward controllers do not hold the last effort forever (a Delta
        or hexapod then drops under gravity: the zeros are no holding torque)."""
        model = self._active_model
        n = model.dof
        names = self._names if len(self._names) == n else model.actuator_names
        js = JointState(name=names, effort=[0.0] * n)
        js.header.stamp = self.get_clock().now().to_msg()
        js.header.frame_id = self._p['base_frame']
        self.pub_efforts.publish(js)
        if self.pub_cmd is not None:
            self.pub_cmd.publish(self._command([0.0] * n))

    def request_stop(self):
        """SIGTERM/SIGINT: cancel a running regeneration (its child is killed) so that the
        executor's shutdown never waits for it."""
        self._cancel.set()

    @property
    def lifecycle_state(self):
        return self._state

    def close(self):
        """Stop: deactivate (zeros if asked), shut down, destroy. Call before rclpy.shutdown()."""
        if self._closed:
            return
        self._closed = True
        self.request_stop()
        self._watchdog_stop.set()
        if self._watchdog_thread is not threading.current_thread():
            self._watchdog_thread.join(timeout=2)
        if self._state in ('unconfigured', 'inactive', 'active'):
            try:
                self.trigger_shutdown()
            except Exception as exc:  # noqa: BLE001 - context gone: tear down by hand
                self.get_logger().error(f'shutdown transition: {exc}')
                self.on_shutdown(None)
        self.destroy_node()


def main(args=None):
    return run_node_process('pkm_dynamics_node', PkmDynamicsNode, args)


if __name__ == '__main__':
    raise SystemExit(main())
