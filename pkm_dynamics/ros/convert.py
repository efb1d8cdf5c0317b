"""Message <-> library conversions (no dynamics here): flatten ROS messages into the six input
vectors of ``Model.inverse_dynamics`` and fill the output messages from its result."""
import array
import math

from .stats import REASONS  # noqa: F401  (re-exported for callers that classify errors)

QUATERNION_MIN_NORM = 1e-6


class SampleError(Exception):
    """A sample the node drops; ``reason`` is one of stats.REASONS."""

    def __init__(self, reason, message):
        super().__init__(message)
        self.reason = reason


def _vec(v):
    return [v.x, v.y, v.z]


def state_vectors(pose, twist, accel):
    """(position, quaternion_xyzw, v, w, a, dw) as float lists from geometry_msgs Pose/Twist/Accel.

    Checks finiteness and normalises the quaternion (zero length -> SampleError). ``accel`` is any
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
    if norm < QUATERNION_MIN_NORM:
        raise SampleError('bad_quaternion', f'orientation quaternion cannot be normalised '
                          f'(norm {norm:.3g})')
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
        return r if r in ('invalid_state', 'ik_failure', 'singular') else 'invalid_state'
    return 'internal_error'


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
