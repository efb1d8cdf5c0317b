"""Closing the node (what pkm_dynamics_node does on SIGINT/SIGTERM, after the lifecycle shutdown)
destroys the stream nodes it made, at once: the graph then shows neither them nor a subscription
on the inputs, and the destruction raises nothing (an error of destroy_node reaches the caller).
The main node leaves the graph once nothing holds it any more: rclpy 7.1.6's LifecycleNode keeps
its rcl node until its state machine is collected (a plain rclpy Node leaves at destroy_node),
so the test drops its reference and checks that no thread, timer or callback kept one. The node
has a name of its own: another process on the machine may use the same domain id."""
import gc
import os
import weakref

from pkm_dynamics import load_model
from ros_helpers import wait_for

INPUTS = ('platform/state', 'platform/pose', 'platform/twist', 'platform/accel')
NAME = f'pkm_dynamics_close_{os.getpid()}'


def _names(observer):
    return sorted(n for n, _ in observer.get_node_names_and_namespaces() if n.startswith(NAME))


def _subscribed(observer):
    return [t for t in INPUTS if any(s.node_name.startswith(NAME)
                                     for s in observer.get_subscriptions_info_by_topic('/' + t))]


def test_close_leaves_no_node_and_no_subscription_of_the_node_in_the_graph(ros_context):
    import rclpy
    from rclpy.parameter import Parameter
    from pkm_dynamics.ros.node import PkmDynamicsNode
    load_model('3RRR')               # generated here if needed: the node itself never generates
    observer = rclpy.create_node('graph_observer', context=ros_context)
    node = PkmDynamicsNode(NAME, context=ros_context, parameter_overrides=[Parameter('robot', value='3RRR')])
    try:
        expected = [NAME, f'{NAME}_stream', f'{NAME}_stream_parts']
        assert wait_for(lambda: _names(observer) == expected, 10), _names(observer)
        assert node.lifecycle_state == 'active'                       # autostart
        assert wait_for(lambda: _subscribed(observer) == list(INPUTS), 10), _subscribed(observer)
        node.close()
        assert wait_for(lambda: _names(observer) == [NAME], 10), _names(observer)
        assert wait_for(lambda: _subscribed(observer) == [], 10), _subscribed(observer)
        closed, node = weakref.ref(node), None
        gc.collect()
        assert closed() is None, [type(r).__name__ for r in gc.get_referrers(closed())]
        assert wait_for(lambda: _names(observer) == [], 10), _names(observer)
    finally:
        if node is not None:
            node.close()             # idempotent
        observer.destroy_node()
