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


@pytest.fixture()
def ros_domain():
    """A free DDS domain id, new for every test: endpoints of the previous test's (destroyed)
    participants can linger in discovery for a while, and a new service client sometimes matched
    such a stale server instead of the live one (wait_for_service false for 30 s, measured)."""
    import domain_coordinator
    with domain_coordinator.domain_id(_next_domain) as d:
        yield d


class _DomainSelector:
    """Candidates 1..100 in turn across the whole session (the stock selector restarts at 1)."""

    def __init__(self):
        import os
        self._value = os.getpid() % 100

    def __call__(self):
        self._value += 1
        return self._value % 100 + 1


_next_domain = _DomainSelector()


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
    """The node's executor (the stock MultiThreadedExecutor, as in pkm_dynamics_node; the stream
    node has its own) spinning in a background thread; always shut down and joined."""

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
            getattr(node, 'close', node.destroy_node)()


class NodeHarness:
    """The node under test plus a client node with publishers/subscriptions on its topics."""

    def __init__(self, context, spinner, name='pkm_dynamics', **params):
        from rclpy.parameter import Parameter
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from diagnostic_msgs.msg import DiagnosticArray
        from sensor_msgs.msg import JointState
        from trajectory_msgs.msg import JointTrajectory
        from pkm_dynamics.ros.node import PkmDynamicsNode
        from pkm_dynamics import load_model
        load_model(params.get('robot', '3RRR'))   # generated here: the node itself never generates
        overrides = [Parameter(k, value=v) for k, v in params.items()]
        self.node = PkmDynamicsNode(name, context=context, parameter_overrides=overrides)
        self.client = rclpy.create_node('pkm_test_client', context=context)
        self.efforts, self.trajectories, self.diagnostics = [], [], []
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        ns = '/' + name
        self.sub_efforts = self.client.create_subscription(
            JointState, ns + '/joint_efforts', self.efforts.append, qos)
        self.sub_traj = self.client.create_subscription(
            JointTrajectory, ns + '/joint_trajectory', self.trajectories.append, qos)
        self.sub_diag = self.client.create_subscription(
            DiagnosticArray, '/diagnostics', self.diagnostics.append, 10)
        self._pubs = {}
        self._clients = {}
        spinner.add(self.node)
        spinner.add(self.client)
        spinner.start()

    def pub(self, msg_type, topic):
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        if topic not in self._pubs:
            p = self.client.create_publisher(msg_type, topic,
                                             QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
            from ros_helpers import wait_matched
            wait_matched([p])
            self._pubs[topic] = p
        return self._pubs[topic]

    def wait_ready(self):
        from ros_helpers import wait_matched
        wait_matched([self.sub_efforts])

    def call(self, srv_type, name, request, timeout=60.0):
        # one client per service, reused (a client re-created right after the last one was
        # destroyed was sometimes never matched by Fast DDS here)
        cli = self._clients.get(name)
        if cli is None:
            cli = self._clients[name] = self.client.create_client(srv_type, name)
        if not cli.wait_for_service(timeout_sec=30.0):
            names = [n for n, _ in self.client.get_service_names_and_types() if 'pkm' in n]
            raise AssertionError(f'service {name} not available; graph: {names}; node services: '
                                 f'{[s.srv_name for s in self.node.services]}')
        fut = cli.call_async(request)
        from ros_helpers import wait_for
        assert wait_for(fut.done, timeout), f'service {name} timed out'
        return fut.result()


@pytest.fixture()
def harness_factory(ros_context, spinner):
    made = []

    def make(**params):
        assert not made, 'one harness per test'
        h = NodeHarness(ros_context, spinner, **params)
        made.append(h)
        h.wait_ready()
        return h
    yield make
