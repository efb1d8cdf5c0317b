"""Model/Data split (issue 10 §2, issue 8 item 6): the Model is immutable and shared, every
scratch buffer and the warm start live in a Data, and the lean stream call
``inverse_dynamics_into`` gives exactly what ``inverse_dynamics`` gives.

The thread test is the one of the reliability issue: two threads share one Model, each with its
own Data, each walks its own trajectory (so the warm starts differ), and every result must be
bit-identical to the same trajectory evaluated serially with a fresh Data.
"""

import threading
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import ArtifactError, IKError, StateError, load_model
from pkm_dynamics.runtime.model import Model
from pkm_dynamics.kinematics.trajectory import smooth_trajectory

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "config" / "robots"
ROBOTS = sorted(p.stem for p in ROBOTS_DIR.glob("*.yaml"))
FIELDS = ("actuator_efforts", "actuator_positions", "actuator_velocities", "platform_wrench",
          "leg_joint_velocities", "leg_joint_accelerations", "inverse_jacobian", "leg_joint_positions")


def model_for(robot, backend):
    try:
        return load_model(ROBOTS_DIR / f"{robot}.yaml", backend=backend)
    except ArtifactError as exc:
        pytest.skip(f"no {backend} backend: {exc}")


def stream(model, n, phase, rate=500.0):
    """``n`` states of a trajectory (rows of 19 floats: pos, quat, v, w, a, dw); ``phase`` shifts it."""
    tr = smooth_trajectory(model.definition, model.values, duration=(n + phase) / rate, rate=rate)
    arrays = (tr.position, tr.quaternion, tr.linear_velocity, tr.angular_velocity, tr.linear_acceleration,
              tr.angular_acceleration)
    rows = np.concatenate(arrays, axis=1)[phase:phase + n]
    assert len(rows) == n
    return [tuple(r[a:b].tolist() for a, b in ((0, 3), (3, 7), (7, 10), (10, 13), (13, 16), (16, 19))) for r in rows]


def run(model, data, states, repeat):
    out = np.empty(model.out_size)
    results = np.empty((len(states) * repeat, model.out_size))
    k = 0
    for _ in range(repeat):
        for s in states:
            model.inverse_dynamics_into(data, out, *s)
            results[k] = out
            k += 1
    return results


def threads_agree_with_serial(model, calls):
    """2 threads x ``calls`` calls sharing ``model`` (own Data each) == serial, bit for bit."""
    n = min(calls, 400)
    inputs = [stream(model, n, 0), stream(model, n, 137)]
    repeat = calls // n
    serial = [run(model, model.create_data(), s, repeat) for s in inputs]
    got = [None, None]
    barrier = threading.Barrier(2)

    def worker(i):
        data = model.create_data()
        barrier.wait()
        got[i] = run(model, data, inputs[i], repeat)

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(2):
        bad = np.flatnonzero(np.any(got[i] != serial[i], axis=1))
        assert bad.size == 0, f"thread {i}: {bad.size} of {len(got[i])} results differ from the serial run"
    assert not np.array_equal(serial[0], serial[1])     # the two streams are really different


@pytest.mark.parametrize("backend,robot,calls", [("c", "6UPS", 10_000), ("python", "3RRR", 2_000)])
def test_two_threads_share_one_model(backend, robot, calls):
    threads_agree_with_serial(model_for(robot, backend), calls)


@pytest.mark.slow
@pytest.mark.parametrize("backend", ["c", "python"])
def test_two_threads_share_one_model_1e5(backend):
    threads_agree_with_serial(model_for("6UPS" if backend == "c" else "3RRR", backend), 100_000)


@pytest.mark.parametrize("backend", ["c", "python"])
@pytest.mark.parametrize("robot", ROBOTS)
def test_into_equals_inverse_dynamics(robot, backend):
    model = model_for(robot, backend)
    states = stream(model, 30, 11)
    d1, d2 = model.create_data(), model.create_data()
    out = np.full(model.out_size, np.nan)
    for s in states:
        r = model.inverse_dynamics(*s, data=d1)
        model.inverse_dynamics_into(d2, out, *s)
        for f in FIELDS:
            got = out[model.out_layout[f]]
            assert np.array_equal(got, np.ravel(getattr(r, f))), f
        assert model.out_layout["actuator_efforts"] == slice(0, model.dof)


@pytest.mark.parametrize("backend", ["c", "python"])
def test_into_errors_are_the_same_and_leave_out_alone(backend):
    model = model_for("6UPS", backend)
    data = model.create_data()
    out = np.zeros(model.out_size)
    home = (model.home_position.tolist(), model.home_quaternion.tolist(), [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0])
    model.inverse_dynamics_into(data, out, *home)
    before, q_before = out.copy(), data.q
    bad_states = [((0, 0, 5.0),) + home[1:], (home[0], (0, 0, 0, 1.1)) + home[2:],
                  home[:4] + ((1e308, 0, 0), (0, 0, 0)), (home[0], home[1], (0, 0, float("nan"))) + home[3:]]
    for state in bad_states:
        kind = IKError if state[0][2] == 5.0 else StateError
        with pytest.raises(kind):
            model.inverse_dynamics_into(data, out, *state)
        with pytest.raises(kind):
            model.inverse_dynamics(*state, data=model.create_data())
        assert np.array_equal(out, before) and data.q == q_before
    for bad_out in (np.zeros(model.out_size - 1), np.zeros(model.out_size, dtype=np.float32), [0.0] * model.out_size):
        with pytest.raises(StateError):
            model.inverse_dynamics_into(data, bad_out, *home)


def test_model_is_immutable_and_values_give_new_models():
    model = model_for("3RRR", "auto")
    with pytest.raises(AttributeError):
        model.max_condition = 1.0
    with pytest.raises(AttributeError):
        model.data = model.create_data()
    other = model.with_values(constants={"l1": 0.45})
    assert isinstance(other, Model) and other is not model and model.values.constants["l1"] == 0.4
    assert model.with_payload(1.0).values.platform.mass == pytest.approx(model.values.platform.mass + 1.0)


@pytest.mark.parametrize("backend", ["c", "python"])
def test_every_entry_point_takes_a_data(backend):
    """dynamics_terms and regressor use the Data they are given, never the model's default one."""
    model = model_for("3RRR", backend)
    state = ([0.01, -0.015, 0.0], [0.0, 0.0, np.sin(0.04), np.cos(0.04)], [0.2, -0.1, 0.0], [0.0, 0.0, 0.5])
    default_q = model.data.q
    data = model.create_data()
    m, c, g = model.dynamics_terms(*state, data=data)
    y, names = model.regressor(*state, data=data)
    r = model.inverse_dynamics(*state, data=model.create_data())
    assert data.q != default_q and model.data.q == default_q
    assert np.allclose(data.q, r.leg_joint_positions, atol=1e-12)
    assert np.allclose(y @ model.dynamics_parameters(), m @ [0, 0, 0] + c + g, atol=1e-9)
