"""Message <-> library conversions (no dynamics here): flatten ROS messages into the six input
vectors of ``Model.inverse_dynamics`` and fill the output messages from its result."""
import array
import math
import struct

from pkm_dynamics.core import checks
from pkm_dynamics.core.checks import QUATERNION_TOLERANCE  # noqa: F401  (the rule: core.checks)
from pkm_dynamics.core.errors import MAX_MESSAGE, one_line, PkmDynamicsError
from pkm_dynamics.ros.interfaces import PlatformState
from pkm_dynamics.ros.stats import REASONS  # noqa: F401  (re-exported for callers that classify errors)

# status constant of EvaluateInverseDynamics per rejection reason (the rest is INTERNAL)
STATUS_OF_REASON = {'non_finite': 'NON_FINITE', 'non_finite_output': 'NON_FINITE',
                    'bad_quaternion': 'BAD_QUATERNION', 'frame_id': 'FRAME',
                    'invalid_state': 'INVALID_STATE', 'ik_failure': 'IK_FAILURE',
                    'singular': 'SINGULAR', 'outside_limits': 'OUTSIDE_LIMITS'}
WRENCH_ROWS = {'x': 'force.x', 'y': 'force.y', 'z': 'force.z',
               'rx': 'torque.x', 'ry': 'torque.y', 'rz': 'torque.z'}


class SampleError(PkmDynamicsError):
    """A sample the node drops; ``reason`` is one of stats.REASONS."""

    def __init__(self, reason, message):
        super().__init__(message)
        self.reason = reason


_STATE_GROUPS = (('position', 0, 3), ('orientation', 3, 7), ('twist.linear', 7, 10),
                 ('twist.angular', 10, 13), ('accel.linear', 13, 16), ('accel.angular', 16, 19))


def flat_state(pose, twist, accel):
    """The 19 floats of geometry_msgs Pose/Twist/Accel in PlatformState's order: position,
    quaternion xyzw, twist linear/angular, accel linear/angular (``accel``: any message with
    ``linear``/``angular`` Vector3)."""
    p, o = pose.position, pose.orientation
    tl, ta, al, aa = twist.linear, twist.angular, accel.linear, accel.angular
    return (p.x, p.y, p.z, o.x, o.y, o.z, o.w, tl.x, tl.y, tl.z, ta.x, ta.y, ta.z,
            al.x, al.y, al.z, aa.x, aa.y, aa.z)


def state_vectors(pose, twist, accel):
    """(position, quaternion_xyzw, v, w, a, dw) as float lists from geometry_msgs Pose/Twist/Accel
    (see state_vectors_of)."""
    return state_vectors_of(flat_state(pose, twist, accel))


def state_vectors_of(values):
    """(position, quaternion_xyzw, v, w, a, dw) as float lists from the 19 floats of flat_state.

    Checks finiteness and applies the library's quaternion rule (pkm_dynamics.core.checks
    QUATERNION_TOLERANCE): |norm - 1| <= tolerance is normalised, anything further off is a
    SampleError 'bad_quaternion'.
    """
    # fast path: the sum of finite numbers is finite (NaN/inf propagate); overflow falls through
    if not checks.all_finite(values):
        bad = [n for n, i, j in _STATE_GROUPS if not all(math.isfinite(x) for x in values[i:j])]
        raise SampleError('non_finite', f'NaN/inf in {", ".join(bad)}')
    pos, quat = list(values[0:3]), list(values[3:7])
    unit, problem = checks.unit_quaternion(quat)
    if problem:
        raise SampleError('bad_quaternion', f'orientation is {problem}')
    quat = list(unit)
    return (pos, quat, list(values[7:10]), list(values[10:13]), list(values[13:16]),
            list(values[16:19]))


_CDR_LE = b'\x00\x01'                   # encapsulation of plain little-endian CDR
_HEADER_START = struct.Struct('<iII')     # stamp.sec, stamp.nanosec, frame_id length (with NUL)
_STATE_VALUES = struct.Struct('<19d')


def platform_state_from_cdr(data):
    """(std_msgs/Header, the 19 floats of flat_state) of a serialized PlatformState (a raw
    subscription's bytes): plain little-endian CDR, which the ROS 2 middlewares write, is read
    with struct (no message objects but the header); anything else goes through
    rclpy.serialization. A buffer that decodes to no PlatformState raises ValueError."""
    from std_msgs.msg import Header   # ROS messages: only where a message is built
    if data[:2] == _CDR_LE and len(data) >= 16:
        sec, nanosec, n = _HEADER_START.unpack_from(data, 4)
        end = 16 + n
        start = 4 + ((end - 4 + 7) & ~7)      # CDR aligns the doubles to 8 after the encapsulation
        if n < 1 or len(data) < start + _STATE_VALUES.size or data[end - 1] != 0:
            raise ValueError('truncated or malformed CDR')
        header = Header(frame_id=data[16:end - 1].decode('utf-8'))
        header.stamp.sec, header.stamp.nanosec = sec, nanosec
        return header, _STATE_VALUES.unpack_from(data, start)
    from rclpy.serialization import deserialize_message   # rclpy: the ROS process setup, not needed to import

    try:
        msg = deserialize_message(bytes(data), PlatformState)
    except Exception as exc:  # noqa: BLE001 - rclpy raises several types here
        raise ValueError(f'undecodable ({type(exc).__name__})') from None
    return msg.header, flat_state(msg.pose, msg.twist, msg.accel)


def classify(exc):
    """Stats reason of a library exception."""
    if isinstance(exc, SampleError):
        return exc.reason
    if isinstance(exc, PkmDynamicsError):
        r = getattr(exc, 'reason', 'invalid_state')
        return r if r in ('invalid_state', 'ik_failure', 'singular', 'outside_limits') \
            else 'invalid_state'
    return 'internal_error'


def bounded(text, limit=MAX_MESSAGE):
    """One line of at most ``limit`` characters, control characters escaped (node boundary)."""
    return one_line(text, limit)


def leg_joint_names(n_legs, n_joints):
    return [f'leg{i + 1}_q{j + 1}' for i in range(n_legs) for j in range(n_joints)]


def fill_wrench(wrench, platform_dof, tau_s):
    """geometry_msgs/Wrench from the reduced tau_s (free rows only, order of platform_dof);
    returns the names of the rows that carry a value ('force.x', ...; the others are 0)."""
    rows = []
    for dof, value in zip(platform_dof, tau_s):
        part, axis = WRENCH_ROWS[dof].split('.')
        setattr(getattr(wrench, part), axis, float(value))
        rows.append(WRENCH_ROWS[dof])
    return rows


def all_finite(*arrays):
    return all(checks.all_finite(a.ravel().tolist()) for a in arrays)


def finite_lists(*lists):
    """True if every float in the lists is finite (fast path: one sum per list)."""
    return all(checks.all_finite(lst) for lst in lists)


def f64(values):
    """array('d') for a float64[] message field (skips rosidl's per-element setter checks)."""
    return array.array('d', values)


def stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec
