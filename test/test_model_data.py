"""Model/Data split: the Model is immutable all the way down and shared, every scratch buffer and
the warm start live in a Data, and the lean stream call ``inverse_dynamics_into`` gives exactly
what ``inverse_dynamics`` gives.

The thread tests: two threads share one Model, each walks its own trajectory (so the warm starts
differ), either with its own Data or on the default path (``data=None``), and every result must be
bit-identical to the same trajectory evaluated serially with a fresh Data.
"""

import dataclasses
import gc
import json
import threading
import types
import weakref
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import ArtifactError, IKError, StateError, load_model
from pkm_dynamics.core.checks import free_rows
from pkm_dynamics.core.frozen import thaw
from pkm_dynamics.runtime.data import default_data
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
    default_q = default_data(model).q
    data = model.create_data()
    m, c, g = model.dynamics_terms(*state, data=data)
    y, names = model.regressor(*state, data=data)
    r = model.inverse_dynamics(*state, data=model.create_data())
    assert data.q != default_q and default_data(model).q == default_q
    assert np.allclose(data.q, r.leg_joint_positions, atol=1e-12)
    assert np.allclose(y @ model.dynamics_parameters(), m @ [0, 0, 0] + c + g, atol=1e-9)


# ---- immutable all the way down -------------------------------------------------------------------
def _probe_key(mapping):
    return next(iter(mapping), "__probe__")


def mutation_attempts(value, where, seen):
    """Yield (where, what happened) for every way ``value`` or anything inside it could be changed:
    each attempt must fail; a mutable container anywhere is reported too."""
    if id(value) in seen or value is None or isinstance(value, (str, bytes, int, float, complex, bool, slice,
                                                                  Path, frozenset, type)):
        return
    seen.add(id(value))
    if isinstance(value, (list, dict, set, bytearray)):
        yield where, f"mutable {type(value).__name__}"
        return
    if isinstance(value, np.ndarray):
        attempts = (lambda: value.__setitem__(..., 0), lambda: value.fill(0),
                    lambda: setattr(value.flags, "writeable", True))
        children = ()
    elif isinstance(value, types.MappingProxyType):
        attempts = (lambda: value.__setitem__(_probe_key(value), 99), lambda: value.__delitem__(_probe_key(value)),
                    lambda: value.setdefault("__probe__", 1), lambda: value.update(x=1), lambda: value.pop("x"))
        children = [(f"{where}[{k!r}]", v) for k, v in value.items()]
    elif isinstance(value, tuple):
        attempts = (lambda: value.append(1), lambda: value.__setitem__(0, 1))
        children = [(f"{where}[{k}]", v) for k, v in enumerate(value)]
    else:
        yield from attribute_attempts(value, where, seen)
        return
    for attempt in attempts:
        try:
            attempt()
        except (ValueError, TypeError, AttributeError):
            continue
        yield where, f"a write to a {type(value).__name__} succeeded"
    for child_where, child in children:
        yield from mutation_attempts(child, child_where, seen)


def attribute_attempts(value, where, seen):
    """mutation_attempts of an object with fields (a dataclass) or slots: set each, then look inside."""
    names = ([f.name for f in dataclasses.fields(value)] if dataclasses.is_dataclass(value)
             else [n for n in getattr(type(value), "__slots__", ())])
    if not names and not dataclasses.is_dataclass(value):
        yield where, f"unexpected {type(value).__name__}"
        return
    for name in names:
        old = getattr(value, name)
        try:
            setattr(value, name, None)
        except (AttributeError, TypeError):
            pass
        else:
            object.__setattr__(value, name, old)      # leave the shared objects as they were
            yield f"{where}.{name}", "attribute set"
        yield from mutation_attempts(getattr(value, name), f"{where}.{name}", seen)


PUBLIC_ATTRIBUTES = {"name", "dof", "platform_dof", "actuator_names", "actuator_types", "home_position",
                     "home_quaternion", "definition", "values", "info", "structure_sha256", "values_sha256",
                     "model_path", "max_condition", "backend", "backend_reason", "out_size", "out_layout",
                     "base_parameters", "friction", "values_file", "n_actuators", "redundant", "actuator_weights"}


@pytest.mark.parametrize("backend,parameters", [("c", 2), ("python", 2), ("auto", 3)])
def test_model_is_immutable_all_the_way_down(backend, parameters):
    """Every public attribute of a Model (a DynPar 3 one has base_parameters too) resists rebinding,
    deletion and every write into what it holds, all the way down."""
    model = (model_for("6UPS", backend) if parameters == 2 else
             load_model(ROBOTS_DIR / "3RRR.yaml", backend=backend, parameters=parameters))
    model.inverse_dynamics(model.home_position, model.home_quaternion)     # the default path ran once
    public = {n for n in dir(model) if not n.startswith("_")}
    attributes = {n for n in public if not callable(getattr(model, n))} - {"data"}   # per-thread Data: below
    assert attributes == PUBLIC_ATTRIBUTES, attributes ^ PUBLIC_ATTRIBUTES   # nothing public left untested
    for name in sorted(public):
        with pytest.raises(AttributeError):
            setattr(model, name, None)
        with pytest.raises(AttributeError):
            delattr(model, name)
    with pytest.raises(AttributeError):
        model.data = model.create_data()
    assert "data" not in vars(model)                    # no workspace on the Model: model.data is per thread
    assert model.data is default_data(model) and two_threads([lambda: model.data])[0] is not model.data
    problems = [p for n in sorted(attributes) for p in mutation_attempts(getattr(model, n), n, set())]
    assert not problems, problems
    with pytest.raises(AttributeError):
        model.actuator_names.append("X")
    with pytest.raises(TypeError):
        model.info["dof"] = 99
    with pytest.raises(TypeError):
        model.info["operation_counts"]["platform_wrench"] = 0
    with pytest.raises(ValueError):
        model.home_position[0] = 1.0
    with pytest.raises(TypeError):
        model.values.constants[next(iter(model.values.constants))] = 1.0
    with pytest.raises(TypeError):
        model.definition.constants[next(iter(model.definition.constants))] = 1.0
    if parameters == 3:
        assert isinstance(model.base_parameters, types.MappingProxyType) and model.base_parameters


def test_with_values_of_a_frozen_model_still_takes_overrides():
    model = model_for("3RRR", "auto")
    heavier = model.with_values(platform={"mass": 3.0}).with_values(constants={"l1": 0.45})
    assert heavier.values.platform.mass == 3.0 and heavier.values.constants["l1"] == 0.45
    assert model.values.constants["l1"] == 0.4 and model.values.platform.mass != 3.0
    json.dumps(thaw(heavier.info))                      # the plain form for JSON


# ---- the default path (data=None) in two threads --------------------------------------------------
def two_threads(work_per_thread):
    """Run work_per_thread[i]() in thread i, both started together; their return values."""
    got = [None] * len(work_per_thread)
    errors = []
    barrier = threading.Barrier(len(work_per_thread))

    def worker(i):
        barrier.wait()
        try:
            got[i] = work_per_thread[i]()
        except Exception as exc:          # a spurious error is a failure of the test, never lost
            errors.append(exc)

    threads = [threading.Thread(target=worker, args=(i,)) for i in range(len(work_per_thread))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors
    return got


def efforts_default(model, states, repeat):
    return np.array([model.inverse_dynamics(*s).actuator_efforts for _ in range(repeat) for s in states])


def efforts_with(model, data, states, repeat):
    return np.array([model.inverse_dynamics(*s, data=data).actuator_efforts for _ in range(repeat) for s in states])


def assert_same(got, want, what):
    bad = np.flatnonzero(np.any(got != want, axis=tuple(range(1, got.ndim))))
    assert bad.size == 0, f"{what}: {bad.size} of {len(got)} results differ from the one-thread run"


@pytest.mark.parametrize("backend,robot,calls", [("c", "6UPS", 3000), ("python", "3RRR", 600)])
def test_default_data_in_two_threads_is_exactly_one_thread(backend, robot, calls):
    """Two threads on one Model with data=None: each gets exactly its one-thread results."""
    model = model_for(robot, backend)
    n = min(calls, 300)
    inputs = [stream(model, n, 0), stream(model, n, 137)]
    serial = [efforts_with(model, model.create_data(), s, calls // n) for s in inputs]
    got = two_threads([lambda s=s: efforts_default(model, s, calls // n) for s in inputs])
    for i in range(2):
        assert_same(got[i], serial[i], f"thread {i}")
    assert not np.array_equal(serial[0], serial[1])


@pytest.mark.parametrize("backend", ["c", "python"])
def test_default_data_batches_in_two_threads(backend):
    model = model_for("6UPS" if backend == "c" else "3RRR", backend)
    batches = []
    for phase in (0, 61):
        rows = stream(model, 40, phase)
        batches.append([np.array([r[k] for r in rows]) for k in range(6)])
    repeat = 60 if backend == "c" else 10

    def run_batches(batch, data=None):
        return np.array([model.inverse_dynamics(*batch, data=data).actuator_efforts for _ in range(repeat)])

    serial = [run_batches(b, model.create_data()) for b in batches]
    got = two_threads([lambda b=b: run_batches(b) for b in batches])
    for i in range(2):
        assert_same(got[i], serial[i], f"thread {i}")


@pytest.mark.parametrize("backend", ["c", "python"])
def test_default_forward_dynamics_in_two_threads(backend):
    model = model_for("3RRR", backend)
    inputs = [stream(model, 40, phase) for phase in (0, 137)]
    tau = [np.array([model.inverse_dynamics(*s, data=model.create_data()).actuator_efforts for s in states])
           for states in inputs]
    repeat = 25 if backend == "c" else 5      # C: 2 x 1000 single-state calls, 2 x 1000 states in batches

    def accelerations(states, efforts, data=None):
        return np.array([model.forward_dynamics(*s[:4], t, data=data).platform_acceleration
                         for _ in range(repeat) for s, t in zip(states, efforts)])

    def batch_accelerations(states, efforts, data=None):
        arrays = [np.array([s[k] for s in states]) for k in range(4)]
        return np.array([model.forward_dynamics(*arrays, efforts, data=data).platform_acceleration
                         for _ in range(repeat)])

    for run in (accelerations, batch_accelerations):
        serial = [run(s, t, model.create_data()) for s, t in zip(inputs, tau)]
        got = two_threads([lambda s=s, t=t: run(s, t) for s, t in zip(inputs, tau)])
        for i in range(2):
            assert_same(got[i], serial[i], f"{run.__name__}, thread {i}")
    serial = [accelerations(s, t, model.create_data()) for s, t in zip(inputs[:1], tau[:1])]
    rows = free_rows(model.platform_dof)
    np.testing.assert_allclose(serial[0][:40], [np.concatenate(s[4:6])[rows] for s in inputs[0]], atol=1e-6)


def test_default_data_is_per_thread_and_dies_with_the_model():
    model = model_for("3RRR", "auto")
    mine = default_data(model)
    assert default_data(model) is mine
    theirs = two_threads([lambda: default_data(model)])[0]
    assert theirs is not mine
    ref = weakref.ref(model)
    del model, mine, theirs
    gc.collect()
    assert ref() is None            # the per-thread table never keeps a model alive
