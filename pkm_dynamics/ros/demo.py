"""End-to-end ROS demo (``make demo``): start pkm_dynamics_node with 3RRR, feed it a built-in
platform trajectory over platform/state, print a live table of the efforts it publishes and the
measured input-to-output latency, shut down cleanly.

    python -m pkm_dynamics.ros.demo [--robot 3RRR] [--rate 100] [--seconds 3]
"""
import argparse
import gc
import math
import threading
import time

import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from pkm_dynamics import load_model
from pkm_dynamics.ros.interfaces import PlatformState
from pkm_dynamics.ros.messages import platform_state_msg
from pkm_dynamics.ros.node import PkmDynamicsNode


def circle_state(t, home, free, radius=0.05, freq=0.5, rz_amp=0.15):
    """Pose/twist/accel of a circle in the free translational axes plus an rz oscillation."""
    w = 2 * math.pi * freq
    lin = [('x' in free), ('y' in free), False]
    pos = [home[0] + lin[0] * radius * math.cos(w * t) - lin[0] * radius,
           home[1] + lin[1] * radius * math.sin(w * t), home[2]]
    vel = [-lin[0] * radius * w * math.sin(w * t), lin[1] * radius * w * math.cos(w * t), 0.0]
    acc = [-lin[0] * radius * w * w * math.cos(w * t), -lin[1] * radius * w * w * math.sin(w * t), 0.0]
    rz = ('rz' in free)
    th, thd, thdd = (rz * rz_amp * math.sin(w * t), rz * rz_amp * w * math.cos(w * t),
                     -rz * rz_amp * w * w * math.sin(w * t))
    quat = [0.0, 0.0, math.sin(th / 2), math.cos(th / 2)]
    return pos, quat, vel, [0.0, 0.0, thd], acc, [0.0, 0.0, thdd]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--robot', default='3RRR')
    ap.add_argument('--rate', type=float, default=100.0, help='Hz')
    ap.add_argument('--seconds', type=float, default=3.0)
    args = ap.parse_args(argv)

    rclpy.init()
    load_model(args.robot)          # generated here (the node itself never runs SymPy)
    node = PkmDynamicsNode(parameter_overrides=[Parameter('robot', value=args.robot)])
    model = node.stream.model
    frame = node.get_parameter('base_frame').value
    driver = rclpy.create_node('pkm_dynamics_demo')
    received = []   # (receive ns, JointState)
    qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    driver.create_subscription(JointState, '/pkm_dynamics/joint_efforts',
                               lambda m: received.append((time.time_ns(), m)), qos)
    pub = driver.create_publisher(PlatformState, 'platform/state', qos)
    gc.collect()
    gc.freeze()     # as in pkm_dynamics_node: no full-GC stalls in the stream
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    executor.add_node(driver)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    try:
        end = time.monotonic() + 10
        while pub.get_subscription_count() < 1 and time.monotonic() < end:
            time.sleep(0.01)
        names = model.actuator_names
        unit = ['N' if t == 'P' else 'N*m' for t in model.actuator_types]
        print(f'pkm_dynamics demo: {model.name}, {args.rate:g} Hz over platform/state for '
              f'{args.seconds:g} s (frame {frame!r})')
        head = f'{"t [s]":>6} {"x [m]":>8} {"y [m]":>8} {"rz [rad]":>8} ' + ' '.join(
            f'{n + " [" + u + "]":>15}' for n, u in zip(names, unit)) + f' {"latency [ms]":>13}'
        print(head)
        print('-' * len(head))
        n = int(args.seconds * args.rate)
        period = 1.0 / args.rate
        t_start = time.monotonic()
        shown = 0
        free = set(model.platform_dof)
        for k in range(n):
            t = k * period
            state = circle_state(t, model.home_position, free)
            pub.publish(platform_state_msg(state, time.time_ns(), frame))
            time.sleep(max(0.0, t_start + (k + 1) * period - time.monotonic()))
            if received and (k + 1) % max(1, int(args.rate / 4)) == 0:
                rx, js = received[-1]
                lat = (rx - (js.header.stamp.sec * 10**9 + js.header.stamp.nanosec)) / 1e6
                pos, quat = state[0], state[1]
                rz = 2 * math.atan2(quat[2], quat[3])
                print(f'{t:6.2f} {pos[0]:8.4f} {pos[1]:8.4f} {rz:8.4f} ' +
                      ' '.join(f'{e:15.4f}' for e in js.effort) + f' {lat:13.3f}', flush=True)
                shown += 1
        end = time.monotonic() + 2
        while len(received) < n and time.monotonic() < end:
            time.sleep(0.01)
        lats = sorted((rx - (js.header.stamp.sec * 10**9 + js.header.stamp.nanosec)) / 1e6
                      for rx, js in received)
        st = node.stats.snapshot()
        print('-' * len(head))
        if lats:
            p99 = lats[min(len(lats) - 1, int(0.99 * len(lats)))]
            print(f'sent {n}, received {len(received)}, rejected {st["rejected_total"]}; latency '
                  f'median {lats[len(lats) // 2]:.3f} ms, p99 {p99:.3f} ms, max {lats[-1]:.3f} ms; '
                  f'compute worst {st["worst_latency"] * 1e3:.3f} ms')
        ok = len(received) == n and st['rejected_total'] == 0
    finally:
        executor.shutdown()
        spin.join(timeout=10)
        node.close()
        driver.destroy_node()
        rclpy.try_shutdown()
    print('shut down cleanly' if ok else 'FAILED: samples missing or rejected')
    return 0 if ok else 1


if __name__ == '__main__':
    raise SystemExit(main())
