"""pkm_dynamics_sim: the simulated plant in a loop with pkm_dynamics_node and a small PD here.

Loop: sim node (namespace /plant) publishes /plant/platform/state -> this test forms the
task-space command a = a_ref + K_d (v_ref − v) + K_p (r_ref − r) (and the same for rotation) at
the measured pose and twist and publishes it on /platform/state -> pkm_dynamics_node computes the
efforts and publishes them on effort_command_topic = /plant/effort_commands -> sim node.
"""
import threading
import time

import numpy as np
import pytest

from ros_helpers import wait_for, wait_matched

pytestmark = pytest.mark.ros
ROBOT = '3RRR'
DURATION = 2.0
RATE = 50.0      # Hz; lockstep: every step waits for the command answering the last state


def _make_sim(ros_context, **params):
    from rclpy.parameter import Parameter
    from pkm_dynamics.ros.sim_node import SimNode
    overrides = [Parameter(k, value=v) for k, v in {'robot': ROBOT, **params}.items()]
    return SimNode('pkm_dynamics_sim', namespace='plant', context=ros_context, parameter_overrides=overrides)


class _LoopController:
    """The test's PD: measured state in, the command state for pkm_dynamics_node out."""

    def __init__(self, client, model, dt, omega=15.0):
        from pkm_dynamics.ros.interfaces import PlatformState
        from pkm_dynamics.runtime.simulate import Reference
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        self.ref, self.dt = Reference(model, DURATION), dt
        self.kp, self.kd = omega ** 2, 2 * omega
        self.errors, self.moved, self.lock = [], [], threading.Lock()
        self.home = np.array(model.home_position)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = client.create_publisher(PlatformState, '/platform/state', qos)
        self.sub = client.create_subscription(PlatformState, '/plant/platform/state', self.on_state, qos)

    def on_state(self, msg):
        from pkm_dynamics.runtime.simulate import rotation_error
        from ros_helpers import fill_vec
        t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
        p_r, q_r, v_r, w_r = self.ref(t)[:4]
        a_r, dw_r = self.ref(t + 0.5 * self.dt)[4:]      # the command is held over the next step
        p = np.array([msg.pose.position.x, msg.pose.position.y, msg.pose.position.z])
        o = msg.pose.orientation
        q = np.array([o.x, o.y, o.z, o.w])
        v = np.array([msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z])
        w = np.array([msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z])
        e_r = rotation_error(q_r, q)
        cmd = msg                                   # same pose, twist, header; the commanded acceleration
        fill_vec(cmd.accel.linear, a_r + self.kd * (v_r - v) + self.kp * (p_r - p))
        fill_vec(cmd.accel.angular, dw_r + self.kd * (w_r - w) + self.kp * e_r)
        self.pub.publish(cmd)
        with self.lock:
            self.errors.append((t, float(np.linalg.norm(p_r - p)), float(np.linalg.norm(e_r))))
            self.moved.append(float(np.linalg.norm(p - self.home)))


def test_sim_node_tracks_the_reference_with_the_dynamics_node(ros_context, spinner):
    import rclpy
    from rclpy.lifecycle import TransitionCallbackReturn
    from rclpy.parameter import Parameter
    from pkm_dynamics import load_model
    from pkm_dynamics.ros.node import PkmDynamicsNode

    model = load_model(ROBOT)
    dyn = PkmDynamicsNode('pkm_dynamics', context=ros_context, parameter_overrides=[
        Parameter('robot', value=ROBOT), Parameter('effort_command_topic', value='/plant/effort_commands')])
    client = rclpy.create_node('sim_test_client', context=ros_context)
    loop = _LoopController(client, model, 1.0 / RATE)
    sim = _make_sim(ros_context, rate=RATE, publish_clock=True, command_timeout=5.0, lockstep=True,
                    autostart=False)
    for node in (dyn, client, sim):
        spinner.add(node)
    spinner.start()
    wait_matched([loop.pub], timeout=20)
    assert sim.trigger_configure() == TransitionCallbackReturn.SUCCESS
    assert sim.trigger_activate() == TransitionCallbackReturn.SUCCESS
    assert wait_for(lambda: loop.errors and loop.errors[-1][0] >= DURATION, timeout=60), \
        f'simulation time reached only {loop.errors[-1][0] if loop.errors else None} s ({sim.stopped})'
    with loop.lock:
        err = np.array([e for e in loop.errors if e[0] <= DURATION])
        moved = max(loop.moved)
    assert not sim.stopped, sim.stopped
    _stop(sim)
    assert moved > 0.01                                    # the platform really followed the 2 cm motion
    assert err[:, 1].max() < 0.05 * moved, (err[:, 1].max(), moved)
    assert err[:, 2].max() < 0.005                         # rad, of a ±5° rotation
    print(f'\nSIM NODE loop: max tracking error {err[:, 1].max():.3g} m, {err[:, 2].max():.3g} rad '
          f'over {len(err)} samples (motion {moved:.3g} m)')


def test_sim_node_commands_timeout_and_bad_commands(ros_context, spinner):
    import rclpy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    sim = _make_sim(ros_context, rate=100.0, command_timeout=0.2)
    client = rclpy.create_node('sim_test_client2', context=ros_context)
    legs = []
    client.create_subscription(JointState, '/plant/pkm_dynamics_sim/leg_joint_states', legs.append, 10)
    pub = client.create_publisher(Float64MultiArray, '/plant/effort_commands', 10)
    spinner.add(sim)
    spinner.add(client)
    spinner.start()
    wait_matched([pub], timeout=20)
    pub.publish(Float64MultiArray(data=[1.0, 2.0]))                    # wrong length: dropped
    pub.publish(Float64MultiArray(data=[1.0, float('nan'), 0.0]))      # NaN: dropped
    assert wait_for(lambda: sim.dropped_commands == 2, timeout=10)
    assert np.all(sim._efforts(0.0, None) == 0)
    pub.publish(Float64MultiArray(data=[0.5, -0.25, 0.125]))
    assert wait_for(lambda: np.any(sim._efforts(0.0, None) != 0), timeout=10)
    assert list(sim._efforts(0.0, None)) == [0.5, -0.25, 0.125]
    time.sleep(0.3)                                                     # older than command_timeout
    assert np.all(sim._efforts(0.0, None) == 0)
    assert wait_for(lambda: legs, timeout=10)
    assert list(legs[-1].name) == [f'leg{i}_q{j}' for i in (1, 2, 3) for j in (1, 2)]
    assert all(np.isfinite(legs[-1].position))
    _stop(sim)


def _stop(sim):
    """Deactivate (the integration thread ends) before the spinner shuts its executor down."""
    from rclpy.lifecycle import TransitionCallbackReturn
    assert sim.trigger_deactivate() == TransitionCallbackReturn.SUCCESS
    time.sleep(0.05)


def test_sim_node_refuses_bad_parameters_at_startup_with_the_reason(ros_context):
    cases = (({'rate': 1e-10}, ValueError, 'rate out of range'),
             ({'rate': 0.0}, ValueError, 'rate out of range'),
             ({'command_timeout': -5.0}, ValueError, 'command_timeout out of range'),
             ({'base_frame': ''}, ValueError, 'base_frame'),
             ({'robot': 'no_such_robot'}, RuntimeError, 'autostart failed: no_such_robot: unknown robot'))
    for params, error, reason in cases:
        with pytest.raises(error, match=reason):
            _make_sim(ros_context, **params)


def _set(node, **values):
    from rclpy.parameter import Parameter
    return [(r.successful, r.reason) for r in node.set_parameters(
        [Parameter(k, value=v) for k, v in values.items()])]


def test_sim_node_run_time_parameters_are_refused_with_a_reason_or_applied(ros_context, spinner):
    """What `ros2 param set` does (the parameter service calls Node.set_parameters): a bad value is
    refused with a reason and changes nothing, a good one is applied from the next tick, a
    read-only one is refused; the next configure still succeeds."""
    import rclpy
    from rclpy.lifecycle import TransitionCallbackReturn
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from pkm_dynamics.ros.interfaces import PlatformState

    sim = _make_sim(ros_context, rate=100.0, publish_clock=True)
    client = rclpy.create_node('sim_param_client', context=ros_context)
    states = []
    sub = client.create_subscription(PlatformState, '/plant/platform/state', states.append,
                                     QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    spinner.add(sim)
    spinner.add(client)
    spinner.start()
    wait_matched([sub], timeout=20)
    for values, reason in (({'rate': -1.0}, 'rate out of range'),
                           ({'rate': 1e-10}, 'rate out of range'),
                           ({'command_timeout': -5.0}, 'command_timeout out of range'),
                           ({'base_frame': ''}, 'base_frame'),
                           ({'base_frame': '/world'}, 'base_frame'),
                           ({'lockstep': 1}, 'Wrong parameter type'),
                           ({'robot': '6UPS'}, 'read-only'),
                           ({'autostart': False}, 'read-only')):
        [(ok, why)] = _set(sim, **values)
        assert not ok and reason in why, (values, why)
    assert sim.get_parameter('rate').value == 100.0 and sim.get_parameter('base_frame').value == 'base'
    assert sim.get_parameter('command_timeout').value == 0.1 and sim.get_parameter('robot').value == ROBOT
    assert _set(sim, rate=10.0, base_frame='plant_base', command_timeout=0.5) == [(True, '')] * 3
    assert sim.tick_period == pytest.approx(0.1)
    n = len(states)
    assert wait_for(lambda: len(states) >= n + 3, timeout=10)
    last = states[-2:]
    dt = [(m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec) for m in last]
    assert dt[1] - dt[0] == pytest.approx(0.1, abs=1e-9)        # one step of 1/rate s per tick
    assert last[-1].header.frame_id == 'plant_base'
    assert sim._settings['command_timeout'] == 0.5
    _stop(sim)
    assert sim.trigger_cleanup() == TransitionCallbackReturn.SUCCESS
    assert sim.trigger_configure() == TransitionCallbackReturn.SUCCESS
    assert sim.trigger_activate() == TransitionCallbackReturn.SUCCESS
    assert sim.tick_period == pytest.approx(0.1)              # the applied rate, kept
    _stop(sim)


def test_sim_executable_warns_nothing_and_logs_its_shutdown(ros_domain):
    """The installed executable's main(): no rclpy warning at start, a log line at shutdown
    (SIGINT), exit 0."""
    import os
    import signal
    import subprocess
    import sys
    env = dict(os.environ, ROS_DOMAIN_ID=str(ros_domain))          # the default warning filters
    proc = subprocess.Popen([sys.executable, '-m', 'pkm_dynamics.ros.sim_node', '--ros-args', '-p',
                             f'robot:={ROBOT}', '-p', 'rate:=100.0'], env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        time.sleep(4.0)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == 0, out
    assert 'Warning' not in out and 'warn' not in out.lower(), out
    assert 'shutting down at simulation time t = ' in out, out


def test_sim_node_stops_at_max_distance_and_defaults_to_the_robot_reach(ros_context, spinner):
    """An open loop that drives the platform away is stopped, with the reason, once the platform is
    farther than max_distance from the base origin; every published state lies within it (the
    state held is the last one inside). The default (0) is the robot's reach; a negative bound is
    refused."""
    import rclpy
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray
    from pkm_dynamics.ros.interfaces import PlatformState
    from pkm_dynamics.runtime.simulate import workspace_radius

    bound = 0.005
    sim = _make_sim(ros_context, rate=200.0, command_timeout=1.0, max_distance=bound)
    assert sim._reach == pytest.approx(workspace_radius(sim._model))
    assert _set(sim, max_distance=-1.0)[0][0] is False
    client = rclpy.create_node('sim_reach_client', context=ros_context)
    states = []
    sub = client.create_subscription(PlatformState, '/plant/platform/state', states.append,
                                     QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    pub = client.create_publisher(Float64MultiArray, '/plant/effort_commands', 10)
    spinner.add(sim)
    spinner.add(client)
    spinner.start()
    wait_matched([pub, sub], timeout=20)

    def push():
        pub.publish(Float64MultiArray(data=[20.0, -10.0, -10.0]))
        return sim.stopped
    assert wait_for(push, timeout=20), 'the simulation did not stop'
    assert sim.stopped.startswith('outside_workspace'), sim.stopped
    time.sleep(0.1)
    distances = [np.linalg.norm([m.pose.position.x, m.pose.position.y, m.pose.position.z])
                 for m in list(states)]
    assert max(distances) <= bound and max(distances) > 0.5 * bound
    _stop(sim)


def test_sim_node_keeps_serving_across_lifecycle_cycles_at_a_rate_it_cannot_hold(ros_context,
                                                                                 spinner):
    """Deactivate/activate cycles through ~/change_state (as `ros2 lifecycle set` sends them)
    while the integration runs flat out (rate 100 kHz: a step
    takes far longer than 10 µs): afterwards every callback of the node still runs (a bad
    command is counted, ~/reset answers) and states keep coming. An rclpy timer destroyed
    while the executor was taking it raised InvalidHandle between the callback group's
    beginning_execution and ending_execution (rclpy 7.1.6 executors._make_handler), which left
    the node's default group busy for good: no service, no command was served again (the soak's
    unanswered lifecycle requests, bench/soak_sim.py)."""
    import rclpy
    from std_msgs.msg import Float64MultiArray
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    from std_srvs.srv import Trigger
    from pkm_dynamics.ros.interfaces import PlatformState

    from conftest import Spinner
    sim = _make_sim(ros_context, rate=1.0e5)
    own = Spinner(ros_context, num_threads=2)      # the executable's executor (sim_node.main)
    own.add(sim)
    client = rclpy.create_node('sim_cycles_client', context=ros_context)
    states = []
    sub = client.create_subscription(PlatformState, '/plant/platform/state', states.append, 10)
    pub = client.create_publisher(Float64MultiArray, '/plant/effort_commands', 10)
    reset = client.create_client(Trigger, '/plant/pkm_dynamics_sim/reset')
    change = client.create_client(ChangeState, '/plant/pkm_dynamics_sim/change_state')
    spinner.add(client)
    spinner.start()
    own.start()
    try:
        _cycle_through_the_service(sim, change, reset, pub, states)
    finally:
        _stop(sim)
        own.stop()


def _cycle_through_the_service(sim, change, reset, pub, states):
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    from std_msgs.msg import Float64MultiArray
    from std_srvs.srv import Trigger
    wait_matched([pub], timeout=20)
    assert change.wait_for_service(timeout_sec=10)
    answered = []
    for k in range(40):
        for transition in (Transition.TRANSITION_DEACTIVATE, Transition.TRANSITION_ACTIVATE):
            sent = time.monotonic()
            future = change.call_async(ChangeState.Request(transition=Transition(id=transition)))
            assert wait_for(future.done, timeout=2), f'cycle {k}: ~/change_state unanswered'
            assert future.result().success, k
            answered.append(time.monotonic() - sent)
        time.sleep(0.002 * (k % 4))
    print(f'\nSIM NODE at a rate it cannot hold: {len(answered)} lifecycle requests answered, '
          f'median {1e3 * sorted(answered)[len(answered) // 2]:.1f} ms, max {1e3 * max(answered):.0f} ms')
    assert wait_for(lambda: (pub.publish(Float64MultiArray(data=[1.0])), sim.dropped_commands)[1],
                    timeout=10), 'effort_commands is no longer served'
    assert reset.wait_for_service(timeout_sec=10)
    future = reset.call_async(Trigger.Request())
    assert wait_for(future.done, timeout=10), '~/reset is no longer served'
    assert future.result().success
    n = len(states)
    assert wait_for(lambda: len(states) >= n + 20, timeout=10), 'no more states'
