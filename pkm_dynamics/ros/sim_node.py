"""pkm_dynamics_sim: the robot as a simulated plant (forward dynamics, pkm_dynamics.runtime.simulate).

A managed (lifecycle) node: configure loads the model and puts the platform at home at rest,
activate starts integrating, deactivate pauses, cleanup forgets the model; ``autostart``
(default true) configures and activates at startup.

- subscribes ``effort_commands`` (std_msgs/Float64MultiArray, one effort per actuator in the
  model's order, as a JointGroupEffortController gets them). A command older than
  ``command_timeout`` (wall-clock seconds since it arrived) counts as zero; a command with the
  wrong length or NaN/inf is dropped (warning, counted), never applied;
- integrates one RK4 step of 1/``rate`` s per tick (wall time; a slow machine slows the
  simulation down, never coarsens it), the efforts held over the step (a digital controller).
  The ticks run on a thread of their own (``<name>_integrator``, ticker.Ticker: paused from
  deactivate to the next activate), never on the executor: a step that takes longer than 1/rate
  (6UPS: about 4 ms of CPU, so 1 kHz is not held) then delays only the next tick, and the services and the commands are
  still served. Why not an rclpy timer: an overdue timer is always ready and comes first in
  the executor's wait set, so the lifecycle and parameter requests in its callback group would
  wait for seconds (bench/soak.py's sim phase on a loaded machine). A late tick starts at once
  and is never made up by a burst; a rate that is not held is logged (a warning with the steps
  per second, at most every 10 s);
- publishes ``platform/state`` (PlatformState: pose, twist, acceleration in ``base_frame``),
  ``~/leg_joint_states`` (JointState, names leg<i>_q<j>, positions and velocities of every leg
  joint up to the coupling), and, with ``publish_clock``, ``/clock`` with the simulation time
  (run the other nodes with use_sim_time). Stamps are the simulation time when publishing
  /clock, the node's clock otherwise;
- with ``lockstep``, a tick steps only when a command arrived after the last published state, or
  when command_timeout has passed since (then with zero efforts): the loop's round trip no longer
  depends on the machine's load (a co-simulation, as with a simulator's lockstep mode);
- stops integrating, holding the last state and publishing it, when the motion reaches an IK
  failure, a singularity or a limit, or when the platform leaves the robot's reach
  (``max_distance``, default the reach of runtime.simulate.workspace_radius: an open loop on a
  wrong model would otherwise integrate on, kilometres away, as long as the IK still has a
  solution; a prismatic leg without ``limits`` has no stroke bound of its own) (error logged once,
  with the reason); ``~/reset`` (std_srvs/Trigger) puts the platform back at home at rest.
"""
from concurrent.futures import ThreadPoolExecutor
import threading
import time

import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from pkm_dynamics import load_model
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.ros.convert import bounded
from pkm_dynamics.ros.descriptors import declare_parameters
from pkm_dynamics.ros.interfaces import PlatformState
from pkm_dynamics.ros.lifecycle_guard import guard_change_state
from pkm_dynamics.ros.messages import platform_state_msg
from pkm_dynamics.ros.params import _base_frame, _bool, _model_dir, _ranged, _robot, Spec
from pkm_dynamics.ros.stream import run_node_process
from pkm_dynamics.ros.ticker import Ticker
from pkm_dynamics.runtime.simulate import check_workspace, Integrator, workspace_radius

RATE_RANGE = (1.0, 1.0e5)                 # Hz
SLOW_REPORT_S = 10.0                      # s between two warnings that the rate is not held
JOIN_TIMEOUT_S = 10.0                     # s a deactivate waits for the step under way
COMMAND_TIMEOUT_RANGE = (0.0, 3600.0)     # s
MAX_DISTANCE_RANGE = (0.0, 1.0e4)         # m; 0: the robot's reach

# Every parameter is checked when set (at start-up and at run time) and refused with a reason;
# a value that is accepted is applied at once (rate: the ticker's period, from the next tick), except
# the read-only ones, which take effect at configure and cannot change while the node runs.
PARAMETERS = {
    'robot': Spec('3RRR', 'robot name in config/robots or a definition YAML path (read-only)',
                  _robot, True),
    'model_dir': Spec('', 'folder of precompiled models (empty: the default cache; read-only)',
                      _model_dir, True),
    'rate': Spec(1000.0, 'integration rate [Hz]: one RK4 step of 1/rate s per tick',
                 _ranged('rate', *RATE_RANGE), False, RATE_RANGE),
    'command_timeout': Spec(0.1, 'a command older than this [s] counts as zero efforts',
                            _ranged('command_timeout', *COMMAND_TIMEOUT_RANGE), False,
                            COMMAND_TIMEOUT_RANGE),
    'publish_clock': Spec(False, 'publish /clock with the simulation time (for use_sim_time)',
                          _bool('publish_clock'), False),
    'base_frame': Spec('base', 'frame_id of platform/state (frame 0)', _base_frame, False),
    'autostart': Spec(True, 'configure and activate at startup (read-only)', _bool('autostart'),
                      True),
    'max_distance': Spec(0.0, 'm from the origin of frame 0 beyond which the simulation stops '
                         '(outside_workspace); 0: the robot reach (simulate.workspace_radius)',
                         _ranged('max_distance', *MAX_DISTANCE_RANGE), False, MAX_DISTANCE_RANGE),
    'lockstep': Spec(False, 'step only once a command newer than the last published state arrived '
                     '(or command_timeout passed): deterministic loops on a loaded machine',
                     _bool('lockstep'), False),
}


def check_parameters(values):
    """The checked values of ``values`` (name -> value) or ValueError with the reason."""
    return {name: PARAMETERS[name].check(value) for name, value in values.items()}


class SimNode(LifecycleNode):
    def __init__(self, node_name='pkm_dynamics_sim', **kwargs):
        super().__init__(node_name, **kwargs)
        guard_change_state(self)      # a transition in the wrong state: success false, never fatal
        try:
            declare_parameters(self, PARAMETERS)
            self._settings = check_parameters({name: self.get_parameter(name).value for name in PARAMETERS})
        except Exception as exc:
            self.destroy_node()
            raise ValueError(f'node {node_name!r}: {bounded(exc)}') from None
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._lock = threading.Lock()
        self._model = self._stepper = self._ticker = None
        # every configure loads on this one thread (pkm_dynamics_node does the same, node.py
        # says why: the peak of a load stays in the malloc arena of the thread that loaded)
        self._model_loader = ThreadPoolExecutor(max_workers=1,
                                                thread_name_prefix=f'{self.get_name()}_model_loader')
        self._sim_lock = threading.Lock()     # a tick against ~/reset (they run on two threads)
        self._dt = 1.0 / self._settings['rate']
        self._command, self._command_time = None, -np.inf
        self._published_at = -np.inf
        self._configure_error = ''
        self.dropped_commands = 0
        self.create_subscription(Float64MultiArray, 'effort_commands', self._on_command, 10)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.pub_state = self.create_publisher(PlatformState, 'platform/state', 10)
        self.pub_legs = self.create_publisher(JointState, '~/leg_joint_states', 10)
        self.pub_clock = self.create_publisher(Clock, '/clock', 10)
        if self._settings['autostart']:
            if self.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                self._model_loader.shutdown(wait=True)
                self.destroy_node()
                raise RuntimeError(f'node {node_name!r}: autostart failed: {self._configure_error}')
            if self.trigger_activate() != TransitionCallbackReturn.SUCCESS:
                self.close()
                raise RuntimeError(f'node {node_name!r}: autostart failed to activate')

    def _on_set_parameters(self, params):
        """Check every changed parameter (rclpy has already refused read-only ones and values out
        of a descriptor's range) and apply them together, or refuse them all with the reason."""
        try:
            changed = check_parameters({prm.name: prm.value for prm in params if prm.name in PARAMETERS})
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=bounded(exc))
        self._settings = {**self._settings, **changed}
        if 'rate' in changed:
            self._dt = 1.0 / self._settings['rate']    # the ticker's period from its next tick
        return SetParametersResult(successful=True)

    @property
    def tick_period(self):
        """s between two ticks (1/rate) while active, else None."""
        return self._dt if self._ticker is not None and self._ticker.active else None

    # ---- lifecycle -------------------------------------------------------------------------
    def on_configure(self, state):
        try:
            model = self._model_loader.submit(load_model, self._settings['robot'],
                                              model_dir=self._settings['model_dir'] or None).result()
        except Exception as exc:  # noqa: BLE001 - refuse the transition with the reason
            self._configure_error = bounded(exc, 400)
            self.get_logger().error(f'configure failed: {self._configure_error}')
            return TransitionCallbackReturn.FAILURE
        self._model = model
        self._reach = workspace_radius(model)
        self._stepper = Integrator(model, self._efforts, np.zeros(model.dof), model.create_data(), True)
        self._reset_state()
        return TransitionCallbackReturn.SUCCESS

    def on_activate(self, state):
        self._publish()                                # the initial state: a controller answers it first
        if self._ticker is None:
            self._ticker = Ticker(self._tick, lambda: self._dt, f'{self.get_name()}_integrator',
                                  self._on_tick_error, self._on_slow, SLOW_REPORT_S)
        self._ticker.resume()
        return TransitionCallbackReturn.SUCCESS

    def on_deactivate(self, state):
        self._stop_ticker()
        return TransitionCallbackReturn.SUCCESS

    def on_cleanup(self, state):
        self._stop_ticker()
        self._model = self._stepper = None
        return TransitionCallbackReturn.SUCCESS

    def on_shutdown(self, state):
        self._stop_ticker()
        return TransitionCallbackReturn.SUCCESS

    def _stop_ticker(self):
        if self._ticker is not None and not self._ticker.pause(JOIN_TIMEOUT_S):
            self.get_logger().error(f'the integration step has not returned for {JOIN_TIMEOUT_S:g} s')

    def _on_tick_error(self, exc):
        if not self.context.ok():
            return False                            # shutting down: the loop ends
        self.get_logger().error(f'integration tick: {bounded(exc, 300)}',
                                throttle_duration_sec=SLOW_REPORT_S)
        return True

    def _on_slow(self, ticks_per_second, period):
        rate = 1.0 / period
        self.get_logger().warning(
            f'rate {rate:g} Hz not held: {ticks_per_second:.0f} steps per second (the simulation '
            f'runs {ticks_per_second / rate:.2g}x real time); lower the rate')

    # ---- simulation ------------------------------------------------------------------------
    def _reset_state(self):
        m = self._model
        self.t = 0.0
        self.state = (np.array(m.home_position, float), np.array(m.home_quaternion, float), np.zeros(3), np.zeros(3))
        self.acceleration = (np.zeros(3), np.zeros(3))
        self.legs = (np.array(m.create_data().q, float), np.zeros((len(m.definition.legs), m.definition.n_leg_joints)))
        self.stopped = ''

    def _on_command(self, msg):
        data = np.array(msg.data, dtype=float)
        n = self._model.n_actuators if self._model is not None else None
        if n is None or data.shape != (n,) or not np.all(np.isfinite(data)):
            self.dropped_commands += 1
            expected = 'the node is not configured' if n is None else f'expected {n} finite efforts'
            self.get_logger().warn(f'effort_commands: dropped a command with {len(msg.data)} values '
                                   f'({expected})', throttle_duration_sec=1.0)
            return
        with self._lock:
            self._command, self._command_time = data, time.monotonic()

    def _efforts(self, t, state):
        with self._lock:
            fresh = (self._command is not None
                     and time.monotonic() - self._command_time <= self._settings['command_timeout'])
            return self._command.copy() if fresh else np.zeros(self._model.n_actuators)

    def _tick(self):
        """One step from the state published last (its command has had a tick to arrive), then
        publish the new state with its acceleration under the efforts held over the step."""
        with self._sim_lock:
            if self._stepper is not None:
                self._step_and_publish()

    def _step_and_publish(self):
        if self._settings['lockstep'] and not self.stopped:
            with self._lock:
                answered = self._command_time > self._published_at
            if not answered and time.monotonic() - self._published_at <= self._settings['command_timeout']:
                return
        if not self.stopped:
            dt = self._dt                       # one value over the step (rate may change meanwhile)
            try:
                new, _ = self._stepper.step(self.t, dt, *self.state)
                check_workspace(new[0], self._settings['max_distance'] or self._reach)
                a, dw, prep, _ = self._stepper.derivative(self.t + dt, *new)
            except PkmDynamicsError as exc:
                self.stopped = f'{exc.reason}: {" ".join(str(exc).split())}'[:400]
                self.get_logger().error(f'simulation stopped at t = {self.t:.4f} s ({self.stopped}); '
                                        'call ~/reset to start again from home')
                self.acceleration = (np.zeros(3), np.zeros(3))
                self.state = self.state[:2] + (np.zeros(3), np.zeros(3))
            else:
                self.state, self.t = new, self.t + dt
                self.legs = (prep.leg_joint_positions, prep.leg_joint_velocities)
                self.acceleration = (a, dw)
        self._publish()

    def _publish(self):
        clock = self._settings['publish_clock']
        stamp_ns = int(round(self.t * 1e9)) if clock else self.get_clock().now().nanoseconds
        msg = platform_state_msg(tuple(self.state) + tuple(self.acceleration), stamp_ns, self._settings['base_frame'])
        if clock:
            self.pub_clock.publish(Clock(clock=msg.header.stamp))
        self.pub_state.publish(msg)
        js = JointState()
        js.header = msg.header
        q_legs, qd_legs = self.legs
        js.name = [f'leg{i + 1}_q{j + 1}' for i in range(len(q_legs)) for j in range(len(q_legs[i]))]
        js.position = [float(x) for x in np.ravel(q_legs)]
        js.velocity = [float(x) for x in np.ravel(qd_legs)]
        self.pub_legs.publish(js)
        self._published_at = time.monotonic()

    def _on_reset(self, request, response):
        if self._model is None:
            response.success, response.message = False, 'not configured'
            return response
        with self._lock:
            self._command, self._command_time = None, -np.inf
        with self._sim_lock:
            self._reset_state()
            self._stepper.data.reset()
        response.success, response.message = True, 'platform at home, at rest, t = 0'
        return response

    def close(self):
        self.get_logger().info(f'shutting down at simulation time t = {self.t:.3f} s' if self._model
                               is not None else 'shutting down (not configured)')
        self._stop_ticker()
        if self._ticker is not None:
            self._ticker.close(JOIN_TIMEOUT_S)
        self._model_loader.shutdown(wait=True)
        self.destroy_node()


def main(args=None):
    # The integration runs on the Ticker's thread; every callback of this node (commands, reset,
    # lifecycle and parameter services) is in its default MutuallyExclusiveCallbackGroup, so one
    # runs at a time. (The executor is rclpy's MultiThreadedExecutor; with one thread it warns to
    # use a SingleThreadedExecutor, with two the group still serialises them.)
    return run_node_process('pkm_dynamics_sim', SimNode, args, num_threads=2)


if __name__ == '__main__':
    raise SystemExit(main())
