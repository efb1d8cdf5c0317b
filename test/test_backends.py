"""The compiled C evaluator and the portable NumPy/Python module are two renderings of the same
generated code with two IK implementations: they must agree on every output, for one state and for
batches, and report the same errors. (Agreement with physics is test_reference.py's job.)"""

from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import IKError, OutsideLimitsError, SingularityError, load_model
from pkm_dynamics.kinematics.trajectory import random_states, smooth_trajectory

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "config" / "robots"
ROBOTS = sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml"))


def robot_path(name):
    return ROBOTS_DIR / f"{name}.yaml"

FIELDS = ("actuator_efforts", "platform_wrench", "leg_joint_positions", "leg_joint_velocities",
          "leg_joint_accelerations", "actuator_positions", "actuator_velocities", "actuator_accelerations",
          "inverse_jacobian")


@pytest.fixture(scope="module", params=ROBOTS)
def pair(request):
    c = load_model(robot_path(request.param), backend="auto")
    if c.backend != "c":
        pytest.skip("no C compiler: only the NumPy module is available")
    return c, load_model(robot_path(request.param), backend="python")


def _args(s, k=None):
    arrays = (s.position, s.quaternion, s.linear_velocity, s.angular_velocity, s.linear_acceleration,
              s.angular_acceleration)
    return [a if k is None else a[k] for a in arrays]


def _close(a, b, what):
    for f in FIELDS:
        x, y = np.asarray(getattr(a, f)), np.asarray(getattr(b, f))
        assert x.shape == y.shape, (what, f, x.shape, y.shape)
        scale = max(1.0, float(np.max(np.abs(y))))
        assert np.max(np.abs(x - y)) <= 1e-10 * scale, (what, f, np.max(np.abs(x - y)))


def test_single_states_agree(pair):
    c, py = pair
    states = random_states(c.definition, c.values, n=20, rng=np.random.default_rng(7))
    for k in range(20):
        _close(c.inverse_dynamics(*_args(states, k)), py.inverse_dynamics(*_args(states, k)), f"state {k}")


def test_batch_along_trajectory_agrees(pair):
    c, py = pair
    tr = smooth_trajectory(c.definition, c.values, duration=1.0, rate=200.0)
    c.data.reset()
    py.data.reset()
    _close(c.inverse_dynamics(*_args(tr)), py.inverse_dynamics(*_args(tr)), "batch")
    # a batch equals the same states one by one
    one = c.inverse_dynamics(*_args(tr, 57))
    assert np.allclose(c.inverse_dynamics(*_args(tr)).actuator_efforts[57], one.actuator_efforts, atol=1e-12)


def _outcome(model, *args):
    try:
        return model.inverse_dynamics(*args)
    except Exception as exc:       # noqa: BLE001 - the type is what is compared
        return type(exc)


def test_same_errors(pair):
    c, py = pair
    far = c.home_position.copy()
    far[0] += 5.0                  # beyond reach of revolute legs, beyond a prismatic leg's stroke limits
    a, b = _outcome(c, far, c.home_quaternion), _outcome(py, far, c.home_quaternion)
    if isinstance(a, type):        # the same class: OutsideLimitsError (an IKError) where limits are set
        want = OutsideLimitsError if any(lim is not None for lim in c.values.limits or ()) else IKError
        assert a is b is want, (a, b)
    else:
        _close(a, b, "far pose")
    for m in (c, py):              # still usable after an error (warm start not poisoned)
        m.inverse_dynamics(c.home_position, c.home_quaternion)
    # κ₁ >= 1 for every matrix, so a threshold of 1 makes every state singular in both backends
    for backend in ("auto", "python"):
        tight = load_model(robot_path(c.name), max_condition=1.0, backend=backend)
        with pytest.raises(SingularityError):
            tight.inverse_dynamics(c.home_position, c.home_quaternion)
