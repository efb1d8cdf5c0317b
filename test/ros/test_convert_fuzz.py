"""Property-based fuzzing of the message conversion (convert.py): any float in any field gives
either six finite vectors with a unit quaternion, or a SampleError with a known reason; never
another exception. Also the node-boundary text bound."""
import math

from hypothesis import given, settings, strategies as st

from pkm_dynamics.runtime.model import QUATERNION_TOLERANCE
from pkm_dynamics.ros.convert import SampleError, bounded, fill_wrench, state_vectors
from pkm_dynamics.ros.stats import REASONS

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
near_unit = st.floats(min_value=-1.0, max_value=1.0)


class _V:
    def __init__(self, x, y, z, w=None):
        self.x, self.y, self.z, self.w = x, y, z, w


class _Pose:
    def __init__(self, p, q):
        self.position, self.orientation = _V(*p), _V(*q)


class _Twist:
    def __init__(self, lin, ang):
        self.linear, self.angular = _V(*lin), _V(*ang)


def _check(pose, twist, accel):
    try:
        out = state_vectors(pose, twist, accel)
    except SampleError as exc:
        assert exc.reason in REASONS and str(exc)
        return None
    assert len(out) == 6 and all(len(v) == (4 if i == 1 else 3) for i, v in enumerate(out))
    assert all(math.isfinite(x) for v in out for x in v)
    assert abs(math.sqrt(sum(c * c for c in out[1])) - 1.0) <= 1e-12
    return out


@settings(max_examples=400, deadline=None)
@given(st.lists(floats, min_size=19, max_size=19))
def test_any_floats(values):
    p, q, v, w, a, dw = (values[0:3], values[3:7], values[7:10], values[10:13], values[13:16],
                         values[16:19])
    _check(_Pose(p, q), _Twist(v, w), _Twist(a, dw))


@settings(max_examples=300, deadline=None)
@given(st.lists(near_unit, min_size=4, max_size=4), st.floats(min_value=-3e-6, max_value=3e-6))
def test_quaternion_rule_is_the_librarys(direction, offset):
    n = math.sqrt(sum(c * c for c in direction))
    if n < 1e-3:
        return
    q = [c / n * (1.0 + offset) for c in direction]
    norm = math.sqrt(sum(c * c for c in q))
    out = _check(_Pose([0.0] * 3, q), _Twist([0.0] * 3, [0.0] * 3), _Twist([0.0] * 3, [0.0] * 3))
    if abs(norm - 1.0) <= QUATERNION_TOLERANCE * 0.999:
        assert out is not None
    elif abs(norm - 1.0) > QUATERNION_TOLERANCE * 1.001:
        assert out is None


@settings(max_examples=200, deadline=None)
@given(st.text(max_size=3000))
def test_bounded_text(text):
    out = bounded(text)
    assert len(out) <= 500 and '\n' not in out and '\r' not in out


@settings(max_examples=100, deadline=None)
@given(st.permutations(['x', 'y', 'z', 'rx', 'ry', 'rz']), st.integers(1, 6),
       st.lists(st.floats(-1e6, 1e6), min_size=6, max_size=6))
def test_wrench_rows(dofs, n, values):
    from geometry_msgs.msg import Wrench
    w = Wrench()
    rows = fill_wrench(w, dofs[:n], values[:n])
    got = {f'{p}.{a}': getattr(getattr(w, p), a) for p in ('force', 'torque') for a in 'xyz'}
    assert [got[r] for r in rows] == [float(v) for v in values[:n]]
    assert all(got[k] == 0.0 for k in got if k not in rows)
