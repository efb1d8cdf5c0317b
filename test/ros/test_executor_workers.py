"""spin_until_stopped (the main loop of pkm_dynamics_node and pkm_dynamics_sim) starts every
worker of its MultiThreadedExecutor before the node serves anything. The stock pool starts a
worker only when a callback comes while all the others are busy: the process then gains threads
whenever its service callbacks first overlap, minutes into a run (a soak's thread count climbs
as a leak's would), each one a new malloc arena."""
import gc
import threading

from ros_helpers import wait_for


def test_all_workers_start_first_and_overlapping_callbacks_add_no_thread(ros_context):
    import rclpy
    from rclpy.callback_groups import ReentrantCallbackGroup

    from pkm_dynamics.ros.stream import spin_until_stopped
    n = 3
    node = rclpy.create_node("worker_start", context=ros_context)
    stop, before = threading.Event(), set(threading.enumerate())
    main = threading.Thread(target=spin_until_stopped, args=(node, stop, node.destroy_node, n),
                            daemon=True)
    main.start()
    try:
        # this loop's thread, the executor's spin thread and its n workers
        assert wait_for(lambda: len(set(threading.enumerate()) - before) == n + 2, 10), \
            f"{len(set(threading.enumerate()) - before)} threads started, expected {n + 2}"
        assert wait_for(lambda: not list(node.guards), 10), "the start left guard conditions"
        started = set(threading.enumerate()) - before
        # n callbacks at once, each waiting for the others: they need all n workers
        barrier, group = threading.Barrier(n + 1), ReentrantCallbackGroup()
        conditions = [node.create_guard_condition(lambda: barrier.wait(10), callback_group=group)
                      for _ in range(n)]
        for condition in conditions:
            condition.trigger()
        barrier.wait(10)          # raises BrokenBarrierError if n callbacks did not run at once
        assert set(threading.enumerate()) - before == started
        for condition in conditions:
            node.destroy_guard_condition(condition)
    finally:
        stop.set()
        main.join(timeout=20)
        gc.unfreeze()             # spin_until_stopped froze this test process's objects
    assert not main.is_alive()
