"""The sweep's fast path gives the plain path's results bit for bit.

evaluate_designs keeps groups of values whose constants did not change (RobotDefinition.values),
reuses the C library and the chain's universal pairs in with_values, and checks and converts the
trajectory once per chunk (Model.prepare_batch / inverse_dynamics_prepared). The plain path here
is what a user would write per design: ``with_values`` (+ ``with_payload``) on a definition whose
kept values are cleared first, and ``inverse_dynamics`` on the trajectory's arrays."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.core.errors import PkmDynamicsError, StateError
from pkm_dynamics.sweep.evaluate import (STANDARD_METRICS, _reason, evaluate_designs,
                                         metric_values, path_results)
from pkm_dynamics.kinematics.trajectory import smooth_trajectory

REPO = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def model():
    """The 3-RRR of config/robots, for the whole module."""
    return load_model(REPO / "config" / "robots" / "3RRR.yaml")


@pytest.fixture(scope="module")
def path(model):
    """1 s at 100 Hz, 1.5 times the default amplitude (101 states)."""
    return smooth_trajectory(model.definition, model.values, duration=1.0, rate=100.0, amplitude_scale=1.5)


def random_designs(model, n, seed):
    """Constants over a range wide enough for all three kinds of rows (home unreachable, a failure
    along the path, feasible); in half of the rows only l1 changes (kept groups are reused), masses,
    gravity and a payload on some rows."""
    rng = np.random.default_rng(seed)
    c = model.values.constants
    table = {k: np.where(rng.random(n) < 0.5, c[k], c[k] * rng.uniform(0.55, 1.3, n)) for k in ("l2", "rb", "rp")}
    table["l1"] = c["l1"] * rng.uniform(0.55, 1.3, n)
    table["platform.mass"] = np.where(rng.random(n) < 0.7, 2.5, rng.uniform(1.0, 4.0, n))
    table["links[0].inertia_zz"] = np.where(rng.random(n) < 0.8, 0.016, rng.uniform(0.01, 0.03, n))
    table["gravity_y"] = np.where(rng.random(n) < 0.8, 0.0, -9.81)
    table["payload_mass"] = np.where(rng.random(n) < 0.6, 0.0, rng.uniform(0.1, 1.0, n))
    table["payload_com_x"] = np.where(table["payload_mass"] > 0, 0.02, 0.0)
    table = pd.DataFrame(table)
    near_edge = [3, 11, 17]            # links that reach home (l1 + l2 > rb - rp) but not the whole path
    table.loc[near_edge, ["l1", "l2", "rb", "rp"]] = [0.25, 0.2025, c["rb"], c["rp"]]
    return table


def plain_row(model, row, tr):
    """(feasible, reason, metric values or None) of one design by the plain calls, nothing kept."""
    d = model.definition
    d.derived_cache().clear()
    try:
        m = model.with_values(constants={k: row[k] for k in ("l1", "l2", "rb", "rp")},
                              platform={"mass": row["platform.mass"]},
                              links=[{"inertia": [0.0005, 0.016, row["links[0].inertia_zz"], 0, 0, 0]}],
                              gravity=[0.0, row["gravity_y"], -9.81])
        if row["payload_mass"] > 0:
            m = m.with_payload(row["payload_mass"], com=[row["payload_com_x"], 0.0, 0.0])
        r = m.inverse_dynamics(*tr.arrays(), data=m.create_data())
    except PkmDynamicsError as exc:
        return False, _reason(exc), None
    return True, "", metric_values(STANDARD_METRICS, path_results(m, tr, r))


@pytest.mark.parametrize("seed,chunk_size", [(1, 7), (2, 64)])
def test_fast_path_gives_the_plain_path_results_bit_for_bit(model, path, seed, chunk_size):
    designs = random_designs(model, 40, seed)
    res = evaluate_designs(model, designs, path, chunk_size=chunk_size, progress=False)
    metric_cols = list(res.columns[len(designs.columns) + 2:])
    kinds = set()
    for k, row in designs.iterrows():
        ok, why, vals = plain_row(model, row, path)
        assert (res.loc[k, "feasible"], res.loc[k, "reason"]) == (ok, why), k
        got = res.loc[k, metric_cols].to_numpy(dtype=float)
        want = np.array(vals if ok else [np.nan] * len(metric_cols), dtype=float)
        assert np.array_equal(got, want, equal_nan=True), (k, got - want)
        kinds.add(why.split(":")[0] if why.startswith("definition") else ("path" if why else "feasible"))
    assert kinds == {"definition", "path", "feasible"}, kinds        # every kind of row was compared


def test_kept_values_are_those_of_a_fresh_definition():
    """values() with kept groups == values() of a newly loaded definition (no groups kept), for random
    overrides on every robot, errors included; the arrays are read-only (they are shared)."""
    rng = np.random.default_rng(3)
    files = sorted((REPO / "config" / "robots").glob("*.yaml")) + sorted((REPO / "test" / "robots").glob("*.yaml"))
    compared = 0
    for f in files:
        kept = load_definition(f)
        for _ in range(12):
            kw = {"constants": {k: v * rng.uniform(0.8, 1.2) for k, v in kept.constants.items() if rng.random() < 0.6}}
            if rng.random() < 0.3:
                kw["platform"] = {"mass": rng.uniform(-1.0, 3.0)}
            fresh = load_definition(f)
            fresh.derived_cache().clear()             # loading evaluated (and kept) the definition's values
            a, b = _values_or_error(kept, kw), _values_or_error(fresh, kw)
            assert a == b, (f.name, kw)
            compared += 1
    v = kept.values()
    for arr in (v.gravity, v.home_rotation, v.legs[0].base_rotation, v.platform.inertia, v.links[0].com):
        with pytest.raises(ValueError):
            arr[0] = 1.0
    assert compared == 12 * len(files) and len(files) >= 8


def _values_or_error(definition, kw):
    try:
        v = definition.values(**kw)
    except PkmDynamicsError as exc:
        return type(exc).__name__, str(exc)
    return v.canonical(), v.limits, v.sha256(), v.home_position.tolist(), v.home_rotation.tolist(), \
        [leg.ik_seed.tolist() for leg in v.legs]


def _error(fn):
    try:
        fn()
    except PkmDynamicsError as exc:
        return type(exc).__name__, str(exc)
    return None


def test_prepared_batch_refuses_what_inverse_dynamics_refuses(model, path):
    """Each bad trajectory: prepare_batch (structure rules) or inverse_dynamics_prepared (the fixed
    coordinate at this model's home) gives inverse_dynamics' exception and message."""
    arrays = [np.array(a) for a in path.arrays()]
    off_plane = [a.copy() for a in arrays]
    off_plane[0][37:, 2] = 1e-6                        # z is not free for the 3-RRR
    bad_q = [a.copy() for a in arrays]
    bad_q[1][12] *= 1.01
    spin_x = [a.copy() for a in arrays]
    spin_x[3][5, 0] = 0.1
    for bad in (off_plane, bad_q, spin_x):
        want = _error(lambda: model.inverse_dynamics(*bad, data=model.create_data()))
        assert want is not None and "state " in want[1]
        got = _error(lambda: model.inverse_dynamics_prepared(model.prepare_batch(*bad), model.create_data()))
        assert got == want
    design = model.with_values(constants={"l1": 0.41})
    states = model.prepare_batch(*off_plane)            # prepared by the base, evaluated by a design
    assert _error(lambda: design.inverse_dynamics_prepared(states)) == \
        _error(lambda: design.inverse_dynamics(*off_plane, data=design.create_data()))
    other = load_model(REPO / "config" / "robots" / "3RPR.yaml")
    with pytest.raises(StateError, match="PreparedBatch of structure"):
        other.inverse_dynamics_prepared(states)


def test_a_trajectory_that_cannot_be_prepared_gives_the_plain_rows(model, path):
    """A trajectory with a bad quaternion: every design is a row with inverse_dynamics' reason, and a
    design whose home is unreachable keeps its own (earlier) reason, as in the plain path."""
    arrays = [np.array(a) for a in path.arrays()]
    arrays[1][3] *= 1.5
    bad = type(path)(path.t, *arrays)
    designs = pd.DataFrame({"l1": [0.40, 0.20], "l2": [0.35, 0.20]})
    res = evaluate_designs(model, designs, bad, progress=False)
    assert res["reason"].tolist() == [plain_reason(model, {"l1": 0.40, "l2": 0.35}, bad),
                                      plain_reason(model, {"l1": 0.20, "l2": 0.20}, bad)]
    assert res.loc[0, "reason"].startswith("invalid_state: state 3: quaternion")
    assert res.loc[1, "reason"].startswith("definition: legs[")


def plain_reason(model, constants, tr):
    try:
        m = model.with_values(constants=constants)
        m.inverse_dynamics(*tr.arrays(), data=m.create_data())
    except PkmDynamicsError as exc:
        return _reason(exc)
    return ""


@pytest.mark.parametrize("robot", ["6UPS", "delta"])
def test_fast_path_on_other_structures(robot):
    """Universal joints (branch signatures), prismatic actuators with stroke limits, 6 and 3 DOF:
    constants over a wide range, so that some designs fail (home, limits, a state), row for row
    equal to the plain calls."""
    base = load_model(REPO / "config" / "robots" / f"{robot}.yaml")
    tr = smooth_trajectory(base.definition, base.values, duration=0.4, rate=50.0, amplitude_scale=2.0)
    rng = np.random.default_rng(5)
    designs = pd.DataFrame({k: v * rng.uniform(0.4, 2.0, 12) for k, v in base.values.constants.items()})
    designs.iloc[::3, 0] = base.values.constants[designs.columns[0]]       # rows that keep a constant
    res = evaluate_designs(base, designs, tr, chunk_size=5, progress=False)
    reasons = []
    for k, row in designs.iterrows():
        base.definition.derived_cache().clear()
        try:
            m = base.with_values(constants=dict(row))
            r = m.inverse_dynamics(*tr.arrays(), data=m.create_data())
            want, why = metric_values(STANDARD_METRICS, path_results(m, tr, r)), ""
        except PkmDynamicsError as exc:
            want, why = [np.nan] * (len(res.columns) - len(designs.columns) - 2), _reason(exc)
        assert res.loc[k, "reason"] == why and res.loc[k, "feasible"] == (why == "")
        assert np.array_equal(res.iloc[k, len(designs.columns) + 2:].to_numpy(dtype=float), want, equal_nan=True)
        reasons.append(why)
    assert any(reasons) and not all(reasons), reasons
