"""Run pkm_dynamics_node through lifecycle cycles and print its RSS and thread count per cycle
(JSON lines), in a process of its own: test_node_graph.py runs it and bounds the growth.

    python test/ros/lifecycle_cycles.py CYCLES [ROBOT]
Each cycle is deactivate -> cleanup -> configure -> activate, with the node spun by the stock
MultiThreadedExecutor as in pkm_dynamics_node.
"""
import gc
import json
import sys
import threading


def rss_kib():
    with open('/proc/self/status') as f:
        for line in f:
            if line.startswith('VmRSS:'):
                return int(line.split()[1])
    return -1


def main(cycles, robot='3RRR'):
    import rclpy
    from rclpy.executors import MultiThreadedExecutor
    from rclpy.lifecycle import TransitionCallbackReturn as R
    from rclpy.parameter import Parameter

    from pkm_dynamics.ros.node import PkmDynamicsNode
    rclpy.init()
    node = PkmDynamicsNode(parameter_overrides=[Parameter('robot', value=robot)])
    executor = MultiThreadedExecutor(num_threads=4)
    executor.add_node(node)
    spin = threading.Thread(target=executor.spin, daemon=True)
    spin.start()
    try:
        for k in range(cycles):
            for step in (node.trigger_deactivate, node.trigger_cleanup, node.trigger_configure,
                         node.trigger_activate):
                if step() != R.SUCCESS:
                    raise SystemExit(f'cycle {k}: {step.__name__} failed')
            gc.collect()
            print(json.dumps({'cycle': k + 1, 'rss_kib': rss_kib(),
                              'threads': sorted(t.name for t in threading.enumerate())}),
                  flush=True)
    finally:
        executor.shutdown()
        spin.join(timeout=10)
        node.close()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    raise SystemExit(main(int(sys.argv[1]), *sys.argv[2:]))
