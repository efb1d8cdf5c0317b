"""Run pkm_dynamics_node through lifecycle cycles and print its RSS and thread count per cycle
(JSON lines), in a process of its own: test_node_graph.py runs it and bounds the growth.

    python test/ros/lifecycle_cycles.py CYCLES [ROBOT] [--rate HZ] [--hold S] [--threads N]
Each cycle is deactivate -> cleanup -> configure -> activate, with the node spun by the stock
MultiThreadedExecutor as in pkm_dynamics_node. With ``--rate``, a publisher in this process
streams platform/state at HZ during all cycles (the soak's traffic, bench/soak.py), and each row
also says how many efforts came back since the previous row, the stream's dead_reason and its
callback errors, and a last row the efforts that came back in the second after the last
cycle; ``--hold``: seconds active with that traffic before the next cycle (0.1). ``--threads``:
cycle k runs its transitions on the (k mod N)-th of N threads that live to the end, as the
lifecycle services of pkm_dynamics_node run on the workers of its executor (default: all on the
main thread).
"""
import argparse
import gc
import json
import threading
import time
from concurrent.futures import ThreadPoolExecutor

T0 = 1_700_000_000_000_000_000


def rss_kib():
    with open('/proc/self/status') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    return -1


class Traffic:
    """platform/state at ``rate`` Hz from a thread of its own, and a count of ~/joint_efforts."""

    def __init__(self, model, rate):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import JointState

        from pkm_dynamics.ros.interfaces import PlatformState
        from pkm_dynamics.ros.messages import platform_state_msg
        from pkm_dynamics.ros.qos import INPUT_QOS, OUTPUT_QOS
        home = [float(c) for c in model.home_position]
        self._state = (home, [0.0, 0.0, 0.0, 1.0], [0.0] * 3, [0.0] * 3, [0.0] * 3, [0.0] * 3)
        self._msg = platform_state_msg
        self.node = rclpy.create_node('cycles_traffic')
        self._pub = self.node.create_publisher(PlatformState, '/platform/state',
                                               INPUT_QOS['reliable'])
        self.answered = 0
        self.node.create_subscription(JointState, '/pkm_dynamics/joint_efforts', self._count,
                                      OUTPUT_QOS)
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self.node)
        self._period, self._stop = 1.0 / rate, threading.Event()
        self._threads = [threading.Thread(target=self._executor.spin, daemon=True),
                         threading.Thread(target=self._publish, daemon=True)]
        for t in self._threads:
            t.start()

    def _count(self, _msg):
        self.answered += 1

    def _publish(self):
        k, next_t = 0, time.monotonic()
        while not self._stop.is_set():
            self._pub.publish(self._msg(self._state, T0 + k * 1_000_000))
            k += 1
            next_t += self._period
            delay = next_t - time.monotonic()
            if delay > 0:
                time.sleep(delay)

    def close(self):
        self._stop.set()
        self._threads[1].join(timeout=5)
        self._executor.shutdown()
        self._threads[0].join(timeout=5)
        self.node.destroy_node()


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument('cycles', type=int)
    ap.add_argument('robot', nargs='?', default='3RRR')
    ap.add_argument('--rate', type=float, default=0.0)
    ap.add_argument('--hold', type=float, default=0.1)
    ap.add_argument('--threads', type=int, default=0)
    args = ap.parse_args(argv)
    import rclpy
    from rclpy.executors import MultiThreadedExecutor
    from rclpy.lifecycle import TransitionCallbackReturn as R
    from rclpy.parameter import Parameter

    from pkm_dynamics import load_model
    from pkm_dynamics.ros.node import PkmDynamicsNode
    rclpy.init()
    node = PkmDynamicsNode(parameter_overrides=[Parameter('robot', value=args.robot),
                                                Parameter('input_qos', value='reliable')])
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    traffic = Traffic(load_model(args.robot), args.rate) if args.rate > 0 else None
    workers = [ThreadPoolExecutor(max_workers=1) for _ in range(args.threads)]

    def transition(k, step):
        return workers[k % len(workers)].submit(step).result() if workers else step()
    try:
        for k in range(args.cycles):
            for step in (node.trigger_deactivate, node.trigger_cleanup, node.trigger_configure,
                         node.trigger_activate):
                if transition(k, step) != R.SUCCESS:
                    raise SystemExit(f'cycle {k}: {step.__name__} failed')
            row = {'cycle': k + 1}
            if traffic is not None:
                before = traffic.answered
                time.sleep(args.hold)     # the stream serves samples again after activate
                runner = node._running_stream()
                row.update(answered=traffic.answered - before,
                           dead_reason=runner.dead_reason if runner else 'not running',
                           errors=runner.errors if runner else -1,
                           alive=bool(runner and runner.alive))
            gc.collect()
            row.update(rss_kib=rss_kib(), threads=sorted(t.name for t in threading.enumerate()))
            print(json.dumps(row), flush=True)
        if traffic is not None:
            before = traffic.answered
            time.sleep(1.0)
            print(json.dumps({'answered_after_last_activate': traffic.answered - before}),
                  flush=True)
    finally:
        for worker in workers:
            worker.shutdown()
        if traffic is not None:
            traffic.close()
        executor.shutdown()
        spin.join(timeout=10)
        node.close()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
