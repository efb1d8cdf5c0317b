"""Message <-> library conversions (no dynamics here): flatten ROS messages into the six input
vectors of ``Model.inverse_dynamics`` and fill the output messages from its result."""
import array
import math

from pkm_dynamics.errors import PkmDynamicsError
from pkm_dynamics.model import QUATERNION_TOLERANCE

from .stats import REASONS  # noqa: F401  (re-exported for callers that classify errors)

# status constant of EvaluateInverseDynamics per rejection reason (the rest is INTERNAL)
STATUS_OF_REASON = {'non_finite': 'NON_FINITE', 'non_finite_output': 'NON_FINITE',
                    'bad_quaternion': 'BAD_QUATERNION', 'frame_id': 'FRAME',
                    'invalid_state': 'INVALID_STATE', 'ik_failure': 'IK_FAILURE',
                    'singular': 'SINGULAR', 'outside_limits': 'OUTSIDE_LIMITS'}
WRENCH_ROWS = {'x': 'force.x', 'y': 'force.y', 'z': 'force.z',
               'rx': 'torque.x', 'ry': 'torque.y', 'rz': 'torque.z'}
MAX_MESSAGE = 500


class SampleError(PkmDynamicsError):
    """A sample the node drops; ``reason`` is one of stats.REASONS."""

    def __init__(self, reason, message):
        super().__init__(message)
        self.reason = reason


def _vec(v):
    return [v.x, v.y, v.z]


def state_vectors(pose, twist, accel):
    """(position, quaternion_xyzw, v, w, a, dw) as float lists from geometry_msgs Pose/Twist/Accel.

    Checks finiteness and applies the library's quaternion rule (pkm_dynamics.model
    QUATERNION_TOLERANCE): |norm - 1| <= tolerance is normalised, anything further off is a
    SampleError 'bad_quaternion'. ``accel`` is any
    message with ``linear``/``angular`` Vector3 (geometry_msgs/Accel or a Twist used as accel).
    """
    p, o = pose.position, pose.orientation
    pos = [p.x, p.y, p.z]
    quat = [o.x, o.y, o.z, o.w]
    vecs = (_vec(twist.linear), _vec(twist.angular), _vec(accel.linear), _vec(accel.angular))
    # fast path: the sum of finite numbers is finite (NaN/inf propagate); overflow falls through
    if not math.isfinite(sum(pos) + sum(quat) + sum(vecs[0]) + sum(vecs[1]) + sum(vecs[2]) +
                         sum(vecs[3])) and not all(
            math.isfinite(x) for g in (pos, quat) + vecs for x in g):
        names = ('position', 'orientation', 'twist.linear', 'twist.angular', 'accel.linear',
                 'accel.angular')
        groups = (pos, quat) + vecs
        bad = [n for n, g in zip(names, groups) if not all(math.isfinite(x) for x in g)]
        raise SampleError('non_finite', f'NaN/inf in {", ".join(bad)}')
    norm = math.sqrt(sum(c * c for c in quat))
    if not abs(norm - 1.0) <= QUATERNION_TOLERANCE:
        raise SampleError('bad_quaternion', f'orientation is not a unit quaternion (norm '
                          f'{norm:.9g}, tolerance {QUATERNION_TOLERANCE:g})')
    if norm != 1.0:
        quat = [c / norm for c in quat]
    return (pos, quat) + vecs


def classify(exc):
    """Stats reason of a library exception."""
    from pkm_dynamics import PkmDynamicsError
    if isinstance(exc, SampleError):
        return exc.reason
    if isinstance(exc, PkmDynamicsError):
        r = getattr(exc, 'reason', 'invalid_state')
        return r if r in ('invalid_state', 'ik_failure', 'singular', 'outside_limits') \
            else 'invalid_state'
    return 'internal_error'


def bounded(text, limit=MAX_MESSAGE):
    """One line of at most ``limit`` characters, control characters escaped (node boundary)."""
    text = ''.join(c if c.isprintable() else repr(c)[1:-1] for c in str(text))
    return text if len(text) <= limit else text[:limit - 3] + '...'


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
    for a in arrays:
        for x in a.ravel().tolist():
            if not math.isfinite(x):
                return False
    return True


def finite_lists(*lists):
    """True if every float in the lists is finite (fast path: one sum per list)."""
    for lst in lists:
        if not math.isfinite(sum(lst)) and not all(math.isfinite(x) for x in lst):
            return False
    return True


def f64(values):
    """array('d') for a float64[] message field (skips rosidl's per-element setter checks)."""
    return array.array('d', values)


def stamp_ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec
