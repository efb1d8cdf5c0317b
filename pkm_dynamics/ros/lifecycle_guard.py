"""Lifecycle requests that never end a node, and rclpy's lifecycle state read on public APIs.

rclpy 7.1.6's ``LifecycleNode`` answers a ``~/change_state`` request by triggering the transition
on its state machine; a transition that is not registered in the current state (``configure``
on an active node, ``activate`` on an unconfigured one, ...) raises ``RCLError: Transition is not
registered`` inside the service callback. The exception leaves the executor, its thread ends and
the node stops serving (ros2/rclpy#1209). rclpy 8 catches it where the transition is triggered,
logs it and answers ``success: false`` (ros2/rclpy PR #1319). :func:`guard_change_state` does the
same with public APIs only: a node's services are public (``Node.services``; ``Service.srv_type``,
``Service.callback``), and the change_state service's callback is wrapped. The state machine
raises before any transition callback ran, so the state is unchanged, and the reply is
``success: false``. Nothing else in the node changes, and it keeps running.

:func:`lifecycle_state` reads the state label from rclpy's own ``~/get_state`` service callback
(called in place, no ROS round trip), so a node never keeps a lifecycle state of its own.
"""
from lifecycle_msgs.srv import ChangeState, GetState


def _lifecycle_service(node, srv_type, suffix):
    for service in node.services:
        if service.srv_type is srv_type and service.srv_name.endswith(suffix):
            return service
    raise RuntimeError(f'{node.get_name()}: no {suffix} service (a LifecycleNode with '
                       'enable_communication_interface=False?)')


def lifecycle_state(node):
    """The label of ``node``'s current lifecycle state ('unconfigured', 'inactive', 'active',
    'finalized'; the transition states while one runs), as rclpy's ~/get_state reports it."""
    service = _lifecycle_service(node, GetState, '/get_state')
    response = service.callback(GetState.Request(), GetState.Response())
    return response.current_state.label


def guard_change_state(node):
    """Make ``node``'s ~/change_state answer ``success: false`` to a transition that is invalid
    in the current state, with an error in the log, instead of raising into the executor."""
    service = _lifecycle_service(node, ChangeState, '/change_state')
    unguarded = service.callback
    logger = node.get_logger()

    def change_state(request, response):
        try:
            return unguarded(request, response)
        except Exception as exc:  # noqa: BLE001 - rclpy raises RCLError here (module docstring)
            transition = request.transition
            what = repr(transition.label) if transition.label else f'id {transition.id}'
            logger.error(f'lifecycle transition {what} refused in state '
                         f'{lifecycle_state(node)!r}: {" ".join(str(exc).split())[:200]}')
            response.success = False
            return response

    service.callback = change_state
    return node
