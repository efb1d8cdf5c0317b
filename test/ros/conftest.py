"""Shared fixtures of the ROS tests: one rclpy context per test process on its own domain id."""
import os
import threading

import pytest

rclpy = pytest.importorskip('rclpy')

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


def pytest_collection_modifyitems(items):
    here = os.path.dirname(__file__)
    for item in items:
        if str(item.fspath).startswith(here):
            item.add_marker(pytest.mark.ros)


@pytest.fixture(scope='session')
def ros_domain():
    """A free DDS domain id for this test process (held for the whole session)."""
    import domain_coordinator
    with domain_coordinator.domain_id() as d:
        yield d


@pytest.fixture()
def ros_context(ros_domain):
    from rclpy.context import Context
    ctx = Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    try:
        yield ctx
    finally:
        if ctx.ok():
            rclpy.shutdown(context=ctx)


class Spinner:
    """A MultiThreadedExecutor spinning in a background thread; always shut down and joined."""

    def __init__(self, context, num_threads=4):
        from rclpy.executors import MultiThreadedExecutor
        self.executor = MultiThreadedExecutor(num_threads=num_threads, context=context)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)

    def add(self, node):
        self.executor.add_node(node)
        return node

    def start(self):
        self.thread.start()
        return self

    def stop(self):
        self.executor.shutdown()
        self.thread.join(timeout=10)


@pytest.fixture()
def spinner(ros_context):
    s = Spinner(ros_context)
    try:
        yield s
    finally:
        s.stop()
        for node in list(s.executor.get_nodes()):
            node.destroy_node()
