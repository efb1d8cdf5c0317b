"""Bad input at run time: every error is a clear PkmDynamicsError.

NaN/inf in every input, wrong shapes, non-unit quaternions, reduced-DOF violations, poses outside
the workspace (IKError naming the leg), singular poses (a deterministic threshold between the leg
and the overall conditioning, a physical type-II singularity of the 3RRR found with the independent
Pinocchio reference, a fully stretched leg), batches with one bad state (the error names the state).
After every error the model still gives the same result on a good state as a fresh model (the IK
warm start is not poisoned). Values without regeneration: with_values / with_payload.
"""

import hashlib
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import (ArtifactError, DefinitionError, IKError, OutsideLimitsError,
                          PkmDynamicsError, SingularityError, StateError)

ROBOTS = sorted(p.stem for p in (Path(__file__).resolve().parent.parent / "config" / "robots").glob("*.yaml"))
INPUTS = ("position", "quaternion_xyzw", "linear_velocity", "angular_velocity", "linear_acceleration",
          "angular_acceleration")
REASONS = {StateError: "invalid_state", IKError: "ik_failure", SingularityError: "singular",
           ArtifactError: "artifact", DefinitionError: "definition", OutsideLimitsError: "outside_limits"}

# a good 3RRR state with every term active (twist, acceleration), in-plane gravity set per test
GOOD = ([0.01, -0.015, 0.0], [0.0, 0.0, np.sin(0.04), np.cos(0.04)], [0.2, -0.1, 0.0], [0.0, 0.0, 0.5],
        [1.0, 0.5, 0.0], [0.0, 0.0, -2.0])


def rel(a, b, floor=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), floor))


def quat_z(phi):
    return [0.0, 0.0, np.sin(phi / 2), np.cos(phi / 2)]


def check_error(excinfo, cls, *words):
    """The error is exactly ``cls``, a PkmDynamicsError with the documented reason, naming ``words``."""
    e = excinfo.value
    assert type(e) is cls, repr(e)
    assert isinstance(e, PkmDynamicsError)
    assert e.reason == REASONS[cls]
    msg = str(e)
    assert "\n" not in msg.strip() or cls is DefinitionError
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"
    return msg


@pytest.fixture(params=["python", "c"])
def backend(request):
    """Both evaluators of a model: the generated NumPy module and the compiled C library (if built)."""
    return request.param


@pytest.fixture()
def m3(fresh_model, backend):
    try:
        return fresh_model("3RRR", backend=backend)
    except ArtifactError as exc:
        pytest.skip(f"no {backend} backend: {exc}")


@pytest.fixture()
def still_works(fresh_model):
    """Called with ``model``: the good state gives exactly what a fresh model gives."""
    cache = {}

    def check(model):
        name = model.name
        if name not in cache:
            cache[name] = fresh_model(name).inverse_dynamics(*GOOD)
        want = cache[name]
        got = model.inverse_dynamics(*GOOD)
        assert np.all(np.isfinite(got.actuator_efforts))
        assert rel(got.actuator_efforts, want.actuator_efforts, 1e-12) <= 1e-10
        assert np.allclose(got.leg_joint_positions, want.leg_joint_positions, rtol=0, atol=1e-10)

    return check


def batch_of(state, n=6):
    return [np.tile(np.asarray(x, float), (n, 1)) for x in state]


# --------------------------------------------------------------------------------------- reasons
def test_error_classes_and_reasons():
    for cls, reason in REASONS.items():
        assert issubclass(cls, PkmDynamicsError)
        assert cls.reason == reason
    assert len(set(REASONS.values())) == len(REASONS)


# --------------------------------------------------------------------------------------- finite numbers
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("k", range(6), ids=INPUTS)
def test_nan_inf_in_every_input(m3, still_works, k, bad):
    state = [list(x) for x in GOOD]
    state[k][k % 3 if k != 1 else 3] = bad
    with pytest.raises(StateError) as ei:
        m3.inverse_dynamics(*state)
    check_error(ei, StateError, INPUTS[k])
    still_works(m3)
    # the same in a batch
    batch = batch_of(GOOD)
    batch[k][2, 0] = bad
    with pytest.raises(StateError) as ei:
        m3.inverse_dynamics(*batch)
    check_error(ei, StateError, INPUTS[k])
    still_works(m3)


def test_dynamics_terms_with_batch_shaped_input(m3, still_works):
    """Either per-state terms or a StateError, never a raw TypeError."""
    batch = batch_of(GOOD, 2)
    try:
        m, c, g = m3.dynamics_terms(*batch[:4])
    except StateError:
        pass
    else:
        m1, c1, g1 = m3.dynamics_terms(*GOOD[:4])
        assert np.shape(m) == (2, m3.dof, m3.dof)
        assert rel(m[1], m1) <= 1e-10 and rel(c[1], c1) <= 1e-10 and rel(g[1], g1, 1e-12) <= 1e-10
    still_works(m3)


def test_nan_in_dynamics_terms(m3, still_works):
    for args in (([np.nan, 0, 0], [0, 0, 0, 1]), ([0, 0, 0], [0, 0, 0, 1], [0, np.inf, 0]),
                 ([0, 0, 0], [0, 0, 0, 1], [0, 0, 0], [0, 0, np.nan]), ([0, 0, 0], [np.nan, 0, 0, 1])):
        with pytest.raises(StateError):
            m3.dynamics_terms(*args)
    still_works(m3)


# --------------------------------------------------------------------------------------- shapes
@pytest.mark.parametrize("args", [
    ([0, 0], [0, 0, 0, 1]),
    ([0, 0, 0, 0], [0, 0, 0, 1]),
    ([0, 0, 0], [0, 0, 1]),
    ([0, 0, 0], [0, 0, 0, 1, 0]),
    ([0, 0, 0], [0, 0, 0, 1], [0, 0]),
    ([0, 0, 0], [0, 0, 0, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0, 0]),
    ("abc", [0, 0, 0, 1]),
    (None, [0, 0, 0, 1]),
    (0.0, [0, 0, 0, 1]),
    ([0, 0, 0], ["a", 0, 0, 1]),
    (np.zeros((2, 2, 3)), np.tile([0, 0, 0, 1.0], (2, 2, 1))),
    ([[0, 0, 0]], [0, 0, 0, 1]),                       # batch position, single quaternion
    (np.zeros((3, 3)), np.tile([0, 0, 0, 1.0], (2, 1))),  # different N
    (np.zeros((3, 3)), np.tile([0, 0, 0, 1.0], (3, 1)), np.zeros((3, 2))),
], ids=lambda a: "x".join(str(np.shape(x)) for x in a) if not isinstance(a[0], str) else "str")
def test_wrong_shapes(m3, still_works, args):
    with pytest.raises(StateError) as ei:
        m3.inverse_dynamics(*args)
    check_error(ei, StateError)
    still_works(m3)


# --------------------------------------------------------------------------------------- quaternions
@pytest.mark.parametrize("scale", [1 + 1e-3, 1 - 1e-3, 1 + 2e-6, 0.0, 2.0])
def test_non_unit_quaternion_is_refused(m3, still_works, scale):
    q = np.array(GOOD[1]) * scale
    with pytest.raises(StateError) as ei:
        m3.inverse_dynamics(GOOD[0], q, *GOOD[2:])
    check_error(ei, StateError, "quaternion")
    batch = batch_of(GOOD)
    batch[1][4] = q
    with pytest.raises(StateError):
        m3.inverse_dynamics(*batch)
    with pytest.raises(StateError):
        m3.dynamics_terms(GOOD[0], q)
    still_works(m3)


@pytest.mark.parametrize("scale", [1 + 1e-8, 1 - 1e-8, 1 + 9e-7])
def test_nearly_unit_quaternion_is_normalised(m3, scale):
    exact = m3.inverse_dynamics(*GOOD)
    r = m3.inverse_dynamics(GOOD[0], np.array(GOOD[1]) * scale, *GOOD[2:])
    assert rel(r.actuator_efforts, exact.actuator_efforts, 1e-12) <= 1e-10
    assert np.allclose(r.leg_joint_positions, exact.leg_joint_positions, rtol=0, atol=1e-10)
    b = m3.inverse_dynamics(*batch_of((GOOD[0], np.array(GOOD[1]) * scale) + GOOD[2:], 2))
    assert rel(b.actuator_efforts[1], exact.actuator_efforts, 1e-12) <= 1e-10


def test_quaternion_sign_does_not_matter(m3):
    a = m3.inverse_dynamics(*GOOD)
    b = m3.inverse_dynamics(GOOD[0], -np.array(GOOD[1]), *GOOD[2:])
    assert rel(b.actuator_efforts, a.actuator_efforts, 1e-12) <= 1e-10


# --------------------------------------------------------------------------------------- reduced DOF
def _rot(axis, angle):
    q = np.zeros(4)
    q[axis] = np.sin(angle / 2)
    q[3] = np.cos(angle / 2)
    return q


DOF_VIOLATIONS = {
    # robot: list of (label, input index, new value) that break its platform_dof
    "3RRR": [("z", 0, [0.01, 0, 1e-6]), ("vz", 2, [0, 0, 1e-3]), ("wx", 3, [1e-3, 0, 0.5]),
             ("wy", 3, [0, 0.1, 0]), ("az", 4, [0, 0, 0.1]), ("dwx", 5, [0.1, 0, 0]),
             ("rot_x", 1, _rot(0, 1e-4)), ("rot_y", 1, _rot(1, 0.05))],
    "3RPR": [("z", 0, [0, 0, -1e-5]), ("wy", 3, [0, 1e-4, 0]), ("rot_x", 1, _rot(0, 0.02))],
    "delta": [("rot_z", 1, _rot(2, 1e-3)), ("rot_x", 1, _rot(0, 1e-3)), ("wz", 3, [0, 0, 0.1]),
              ("dwx", 5, [1e-3, 0, 0])],
    "4PRRR": [("rot_x", 1, _rot(0, 1e-3)), ("rot_y", 1, _rot(1, 1e-3)), ("wx", 3, [0.1, 0, 0]),
              ("dwy", 5, [0, 0.1, 0])],
}


@pytest.mark.parametrize("robot,label,k,value", [(r, *v) for r, vs in DOF_VIOLATIONS.items() for v in vs],
                         ids=[f"{r}-{v[0]}" for r, vs in DOF_VIOLATIONS.items() for v in vs])
def test_reduced_dof_violation_is_refused(fresh_model, robot, label, k, value):
    model = fresh_model(robot)
    home = [model.home_position.tolist(), model.home_quaternion.tolist()] + [[0.0] * 3] * 4
    good = model.inverse_dynamics(*home).actuator_efforts
    state = list(home)
    if k == 0:
        state[0] = (np.asarray(home[0]) + np.asarray(value)).tolist()
    else:
        state[k] = list(value)
    with pytest.raises(StateError) as ei:
        model.inverse_dynamics(*state)
    check_error(ei, StateError)
    with pytest.raises(StateError):
        model.inverse_dynamics(*batch_of(state, 3))
    if k < 4:
        with pytest.raises(StateError):
            model.dynamics_terms(*state[:4])
    assert rel(model.inverse_dynamics(*home).actuator_efforts, good, 1e-9) <= 1e-12


def test_reduced_dof_within_tolerance_is_accepted(m3):
    """Deviations below 1e-9 are accepted (robot-definition.md), not projected into an error."""
    r = m3.inverse_dynamics([0.01, 0.0, 1e-11], _rot(0, 1e-11), [0, 0, 1e-11], [1e-11, 0, 0.2])
    assert np.all(np.isfinite(r.actuator_efforts))


def test_free_coordinates_of_6ups_are_all_accepted(fresh_model):
    m = fresh_model("6UPS")
    p = m.home_position + [0.01, -0.01, 0.02]
    q = np.array([np.sin(0.03), np.sin(-0.02), np.sin(0.04), 0.0])
    q[3] = np.sqrt(1 - q[:3] @ q[:3])
    r = m.inverse_dynamics(p, q, [0.1, 0.2, 0.3], [0.3, -0.2, 0.1], [1, 2, 3], [-1, 2, -3])
    assert np.all(np.isfinite(r.actuator_efforts)) and r.actuator_efforts.shape == (6,)


# --------------------------------------------------------------------------------------- workspace
@pytest.mark.parametrize("pose", [[-1.0, 0.0, 0.0], [-0.31, 0.0, 0.0], [0.0, 5.0, 0.0]])
def test_out_of_workspace_names_the_leg(m3, still_works, pose):
    with pytest.raises(IKError) as ei:
        m3.inverse_dynamics(pose, [0, 0, 0, 1])
    msg = check_error(ei, IKError, "leg ")
    assert "residual" in msg
    still_works(m3)


def test_out_of_workspace_leg_1_of_3rrr(m3, still_works):
    """Leg 1 (base at (rb, 0)) is the one that cannot reach (l1 + l2 = 0.75 < 0.6 + 0.31 - 0.15)."""
    with pytest.raises(IKError) as ei:
        m3.inverse_dynamics([-0.31, 0.0, 0.0], [0, 0, 0, 1])
    check_error(ei, IKError, "leg 1")
    still_works(m3)


def test_out_of_workspace_delta(fresh_model, still_works):
    m = fresh_model("delta")
    with pytest.raises(IKError) as ei:
        m.inverse_dynamics(m.home_position + [0, 0, -3.0], [0, 0, 0, 1])
    check_error(ei, IKError, "leg ")
    ok = m.inverse_dynamics(m.home_position, [0, 0, 0, 1])
    assert np.all(np.isfinite(ok.actuator_efforts))


# --------------------------------------------------------------------------------------- singularities
def _kappa1(a):
    a = np.asarray(a, float)
    return np.linalg.norm(a, 1) * np.linalg.norm(np.linalg.inv(a), 1)


def test_condition_threshold_gives_singularity_error(fresh_model, still_works):
    """A threshold between the legs' κ₁ and J_s^qa's κ₁ at a pose (both from the Pinocchio reference)."""
    pytest.importorskip("pinocchio")
    from pkm_reference.pinocchio_reference import ReferenceModel

    base = fresh_model("3RRR")
    ref = ReferenceModel(base.definition, base.values)
    pos, rot = np.array(GOOD[0]), np.array([[np.cos(0.08), -np.sin(0.08), 0], [np.sin(0.08), np.cos(0.08), 0],
                                            [0, 0, 1.0]])
    q = ref.leg_ik(pos, rot)
    legs, jrows = [], []
    for i, leg in enumerate(ref.legs):
        jr, k = ref._leg_terms(i, q[i], rot @ leg.coupling)   # coupling-point Jacobian (free rows, frame 0)
        legs.append(_kappa1(jr))
        jrows.append(k[leg.active])
    k_leg, k_j = max(legs), _kappa1(np.array(jrows))
    assert k_j > 1.2 * k_leg, (legs, k_j)
    threshold = np.sqrt(k_leg * k_j)
    model = fresh_model("3RRR", max_condition=threshold)
    with pytest.raises(SingularityError) as ei:
        model.inverse_dynamics(*GOOD)
    check_error(ei, SingularityError, "J_s^qa")
    with pytest.raises(SingularityError) as ei:
        model.inverse_dynamics(*batch_of(GOOD, 4))
    check_error(ei, SingularityError, "state 0")
    # a slightly looser threshold passes and gives the regular result
    looser = fresh_model("3RRR", max_condition=1.01 * k_j)
    still_works(looser)


def _type2_singular_angle(model):
    """rz of the 3RRR at x = y = 0 where det J_s^qa of the Pinocchio reference changes sign."""
    pin = pytest.importorskip("pinocchio")
    from pkm_reference.pinocchio_reference import ReferenceModel

    ref = ReferenceModel(model.definition, model.values)

    def det(phi):
        rot = pin.exp3(np.array([0.0, 0.0, phi]))
        q = ref.leg_ik(np.zeros(3), rot)
        return np.linalg.det(np.array([ref._leg_terms(i, q[i], rot @ leg.coupling)[1][leg.active]
                                       for i, leg in enumerate(ref.legs)]))

    phis = np.linspace(0.0, 1.5, 16)
    dets = [det(p) for p in phis]
    k = next(i for i in range(len(phis) - 1) if dets[i] * dets[i + 1] < 0)
    a, b, da = phis[k], phis[k + 1], dets[k]
    for _ in range(60):
        c = 0.5 * (a + b)
        dc = det(c)
        if dc == 0.0:
            return c
        if da * dc < 0:
            b = c
        else:
            a, da = c, dc
    return 0.5 * (a + b)


def test_physical_parallel_singularity(m3, still_works):
    phi = _type2_singular_angle(m3)
    q0 = [list(q) for q in m3.data.q]
    with pytest.raises(SingularityError) as ei:
        m3.inverse_dynamics([0, 0, 0], quat_z(phi), [0.1, 0, 0], [0, 0, 0.2])
    check_error(ei, SingularityError, "parallel singularity")
    assert m3.data.q == q0, "a refused state must not become the warm start"
    still_works(m3)
    # in a batch: the singular state is named
    batch = batch_of(GOOD)
    batch[0][3], batch[1][3] = [0, 0, 0], quat_z(phi)
    with pytest.raises(SingularityError) as ei:
        m3.inverse_dynamics(*batch)
    check_error(ei, SingularityError, "state 3")
    # close to it (but regular) the efforts are finite and grow like 1/distance
    def efforts(d):
        return m3.inverse_dynamics([0, 0, 0], quat_z(phi + d), [0, 0, 0], [0, 0, 0], [0.5, 0.3, 0],
                                   [0, 0, 2.0]).actuator_efforts
    near = [efforts(s * 1e-4) for s in (-1, 1)]
    for sign, r in zip((-1, 1), near):
        assert np.all(np.isfinite(r))
        ratio = np.linalg.norm(r) * 1e-4 / (np.linalg.norm(efforts(sign * 1e-3)) * 1e-3)
        assert 0.8 < ratio < 1.25, ratio
    # the efforts flip sign across a parallel singularity (det J_s^qa changes sign)
    assert near[0] @ near[1] < 0
    # the wrench itself is regular at the singularity (only J_s^qa degenerates)
    w = [m3.inverse_dynamics([0, 0, 0], quat_z(phi + d), [0, 0, 0], [0, 0, 0], [0.5, 0.3, 0],
                             [0, 0, 2.0]).platform_wrench for d in (-1e-4, 1e-4)]
    assert rel(w[0], w[1]) < 1e-2
    still_works(m3)


def test_stretched_leg_is_refused(m3, still_works):
    """Platform at x = rb - (l1 + l2) - rp = -0.3: leg 1 fully stretched (q2 = 0, leg Jacobian singular)."""
    v = m3.values.constants
    x = v["rb"] - (v["l1"] + v["l2"]) - v["rp"]
    with pytest.raises((SingularityError, IKError)) as ei:
        m3.inverse_dynamics([x, 0.0, 0.0], [0, 0, 0, 1], [0.1, 0, 0])
    check_error(ei, type(ei.value), "leg 1")
    still_works(m3)


# --------------------------------------------------------------------------------------- batches
def test_batch_of_one_state_keeps_the_batch_axis(m3, request):
    n, nl, nt = m3.dof, len(m3.actuator_names), m3.definition.n_leg_joints
    r = m3.inverse_dynamics(*batch_of(GOOD, 1))
    assert r.actuator_efforts.shape == (1, n)
    assert r.platform_wrench.shape == (1, n)
    assert r.leg_joint_positions.shape == (1, nl, nt)
    assert r.actuator_velocities.shape == (1, n)
    assert rel(r.actuator_efforts[0], m3.inverse_dynamics(*GOOD).actuator_efforts, 1e-12) <= 1e-10


def _batch_with_bad_state(kind, n=6, bad=3):
    b = batch_of(GOOD, n)
    if kind == "nan":
        b[2][bad, 1] = np.nan
    elif kind == "quaternion":
        b[1][bad] *= 1.01
    elif kind == "dof_z":
        b[0][bad, 2] = 0.01
    elif kind == "dof_wx":
        b[3][bad, 0] = 0.3
    elif kind == "ik":
        b[0][bad] = [-1.0, 0.0, 0.0]
    return b


@pytest.mark.parametrize("kind,cls", [("ik", IKError)])
def test_batch_error_names_the_state(m3, still_works, kind, cls):
    with pytest.raises(cls) as ei:
        m3.inverse_dynamics(*_batch_with_bad_state(kind))
    check_error(ei, cls, "state 3", "leg 1")
    still_works(m3)
    ok = m3.inverse_dynamics(*batch_of(GOOD))
    assert np.all(np.isfinite(ok.actuator_efforts))


@pytest.mark.parametrize("kind", ["nan", "quaternion", "dof_z", "dof_wx"])
def test_batch_validation_error_names_the_state(m3, kind):
    """Batch validation names the offending state and its value (it once reported state 0's value)."""
    with pytest.raises(StateError) as ei:
        m3.inverse_dynamics(*_batch_with_bad_state(kind))
    msg = check_error(ei, StateError, "state 3")
    if kind == "dof_z":
        assert "0.01" in msg, msg


@pytest.mark.parametrize("kind", ["nan", "quaternion", "dof_z", "dof_wx"])
def test_batch_validation_error_is_a_state_error(m3, still_works, kind):
    with pytest.raises(StateError) as ei:
        m3.inverse_dynamics(*_batch_with_bad_state(kind))
    check_error(ei, StateError)
    still_works(m3)


def test_warm_start_survives_error_sequence(m3, still_works):
    """Alternate good states and every kind of error; the stream keeps giving fresh-model results."""
    bad_calls = [
        lambda: m3.inverse_dynamics([-1, 0, 0], [0, 0, 0, 1]),
        lambda: m3.inverse_dynamics([0.0, 0.0, 0], _rot(0, 0.1)),
        lambda: m3.inverse_dynamics([0, 0, 0], [0, 0, 0, 1.1]),
        lambda: m3.inverse_dynamics([np.nan, 0, 0], [0, 0, 0, 1]),
        lambda: m3.inverse_dynamics([0, 0, 0.1], [0, 0, 0, 1]),
        lambda: m3.inverse_dynamics(*_batch_with_bad_state("ik")),
        lambda: m3.dynamics_terms([-1, 0, 0], [0, 0, 0, 1]),
    ]
    for call in bad_calls:
        with pytest.raises(PkmDynamicsError):
            call()
        still_works(m3)


# --------------------------------------------------------------------------------------- with_values
@pytest.mark.parametrize("kwargs,words", [
    ({"constants": {"l9": 0.3}}, ["constants.l9", "unknown"]),
    ({"constants": {"l1": float("nan")}}, ["constants.l1"]),
    ({"constants": {"l1": "0.3"}}, ["constants.l1"]),
    ({"platform": {"mass": -1.0}}, ["platform.mass"]),
    ({"platform": {"mass": 0.0}}, ["platform.mass"]),
    ({"links": [None, {"mass": -0.5}]}, ["links[1].mass"]),
    ({"links": [{"inertia": [1, 1, -1, 0, 0, 0]}]}, ["links[0].inertia"]),
    ({"platform": {"inertia": [0.01, 0.01, 0.05, 0, 0, 0]}}, ["platform.inertia", "triangle"]),
    ({"platform": {"density": 3}}, ["platform.density"]),
    ({"gravity": [0, 0]}, ["gravity"]),
    ({"gravity": [0, 0, float("inf")]}, ["gravity"]),
])
def test_with_values_bad_values(m3, still_works, kwargs, words):
    with pytest.raises(DefinitionError) as ei:
        m3.with_values(**kwargs)
    check_error(ei, DefinitionError, *words)
    still_works(m3)


def test_with_values_reports_every_problem_at_once(m3):
    with pytest.raises(DefinitionError) as ei:
        m3.with_values(platform={"mass": -1.0}, links=[{"mass": -2.0}, {"mass": 0.0}])
    assert len(ei.value.problems) >= 3, ei.value.problems


def test_changed_constant_changes_efforts_without_regeneration(models, fresh_model):
    pin = pytest.importorskip("pinocchio")  # noqa: F841
    from pkm_reference.pinocchio_reference import ReferenceModel

    base = fresh_model("3RRR")
    files = {p.name: (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
             for p in sorted(base.model_path.iterdir())}
    longer = base.with_values(constants={"l1": 0.45}, gravity=[0.0, -9.81, 0.0])
    assert longer.model_path == base.model_path
    assert longer.values_sha256 != base.values_sha256
    assert base.values.constants["l1"] == 0.4, "with_values must not change the original model"
    r0 = base.with_values(gravity=[0.0, -9.81, 0.0]).inverse_dynamics(*GOOD)
    r1 = longer.inverse_dynamics(*GOOD)
    assert rel(r1.actuator_efforts, r0.actuator_efforts) > 1e-3
    assert np.max(np.abs(r1.leg_joint_positions - r0.leg_joint_positions)) > 1e-3
    # the new dimensioning is right: independent reference with the same values
    ref = ReferenceModel(longer.definition, longer.values).inverse_dynamics(*GOOD)
    assert rel(r1.actuator_efforts, ref["actuator_efforts"], 1e-6) <= 1e-8
    # the artifact is untouched
    assert {p.name: (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns)
            for p in sorted(base.model_path.iterdir())} == files


def test_with_values_applies_on_top_of_the_models_values(fresh_model):
    """Chained with_values: constants merge by name, gravity/platform stay unless named again."""
    base = fresh_model("3RRR")
    step = base.with_values(constants={"l1": 0.45}, gravity=[0.0, -9.81, 0.0]).with_values(constants={"l2": 0.33})
    direct = base.with_values(constants={"l1": 0.45, "l2": 0.33}, gravity=[0.0, -9.81, 0.0])
    assert step.values.sha256() == direct.values.sha256()
    assert rel(step.inverse_dynamics(*GOOD).actuator_efforts, direct.inverse_dynamics(*GOOD).actuator_efforts,
               1e-12) <= 1e-12
    heavier = direct.with_values(platform={"mass": 4.0})
    assert heavier.values.constants["l1"] == 0.45 and np.allclose(heavier.values.gravity, [0.0, -9.81, 0.0])
    assert base.values.constants["l1"] == 0.4 and np.allclose(base.values.gravity, [0.0, 0.0, -9.81])


# --------------------------------------------------------------------------------------- payload
PAYLOAD = dict(mass=1.3, com=(0.04, -0.03, 0.05), inertia=(0.004, 0.005, 0.007, 0.0005, -0.0003, 0.0002))


def _payload_by_linearity(model, state, mass, com, inertia):
    """τ(P ⊕ L) = τ(P) − τ(L) + τ(2L): the wrench is affine in the platform's DynPar 2 (mass, first
    moment, inertia about the origin), which add up for rigidly joined bodies; no Steiner needed."""
    def as_platform(k):
        return model.with_values(platform={"mass": k * mass, "com": list(com), "inertia": [k * x for x in inertia]},
                                 gravity=model.values.gravity.tolist())
    e = [m.inverse_dynamics(*state).actuator_efforts for m in (model, as_platform(1), as_platform(2))]
    return e[0] - e[1] + e[2]


@pytest.mark.parametrize("robot", ["3RRR", "6UPS"])
def test_with_payload_adds_mass(fresh_model, robot):
    model = fresh_model(robot)   # (not chained on with_values: see test_with_payload_keeps_the_models_values)
    if robot == "3RRR":
        state = GOOD
        p = dict(PAYLOAD, com=(0.04, -0.03, 0.0), inertia=(0.004, 0.005, 0.007, 0.0005, 0.0, 0.0))
    else:
        state = (model.home_position + [0.01, 0.0, -0.01], [np.sin(0.02), 0, 0, np.cos(0.02)], [0.1, 0, 0.1],
                 [0.2, 0.1, 0.0], [1.0, 0.0, -1.0], [0.0, 2.0, 1.0])
        p = PAYLOAD
    loaded = model.with_payload(**p)
    assert loaded.model_path == model.model_path
    assert abs(loaded.values.platform.mass - (model.values.platform.mass + p["mass"])) < 1e-12
    e0 = model.inverse_dynamics(*state).actuator_efforts
    e1 = loaded.inverse_dynamics(*state).actuator_efforts
    assert rel(e1, e0) > 1e-2
    want = _payload_by_linearity(model, state, **p)
    assert rel(e1, want, 1e-9) <= 1e-9


def test_with_payload_zero_mass_is_the_same(fresh_model):
    model = fresh_model("3RRR")
    same = model.with_payload(0.0)
    assert rel(same.inverse_dynamics(*GOOD).actuator_efforts, model.inverse_dynamics(*GOOD).actuator_efforts,
               1e-12) <= 1e-12


def test_with_payload_keeps_the_models_values(fresh_model):
    """with_payload applies to this model's values (it once rebuilt them from the definition)."""
    model = fresh_model("3RRR").with_values(constants={"l1": 0.45}, gravity=[0.0, -9.81, 0.0])
    same = model.with_payload(0.0)
    assert rel(same.inverse_dynamics(*GOOD).actuator_efforts, model.inverse_dynamics(*GOOD).actuator_efforts,
               1e-12) <= 1e-12
    loaded = model.with_payload(1.0)
    assert loaded.values.constants["l1"] == 0.45
    assert np.allclose(loaded.values.gravity, [0.0, -9.81, 0.0])


@pytest.mark.parametrize("mass", [-1.0, float("nan"), float("inf")])
def test_with_payload_bad_mass(m3, still_works, mass):
    with pytest.raises(PkmDynamicsError):
        m3.with_payload(mass)
    still_works(m3)


def test_outside_limits_is_its_own_ik_error(fresh_model, backend):
    """6UPS stroke [0.45, 0.80] m: 0.5 m above home is outside; the error is an OutsideLimitsError
    (an IKError, reason 'outside_limits', which the node counts as OUTSIDE_LIMITS) on both
    evaluators, single state and batch; a pose the legs cannot reach at all stays a plain IKError."""
    try:
        model = fresh_model("6UPS", backend=backend)
    except ArtifactError as exc:
        pytest.skip(f"no {backend} backend: {exc}")
    far = model.home_position + [0.0, 0.0, 0.5]
    with pytest.raises(OutsideLimitsError) as ei:
        model.inverse_dynamics(far, model.home_quaternion)
    check_error(ei, OutsideLimitsError, "stroke", "limits [0.45, 0.8]")
    assert isinstance(ei.value, IKError)
    with pytest.raises(OutsideLimitsError, match="state 1"):
        model.inverse_dynamics([model.home_position, far], [model.home_quaternion] * 2, *[np.zeros((2, 3))] * 4)
    from pkm_dynamics.ros.convert import classify
    assert classify(ei.value) == "outside_limits"
    r3 = fresh_model("3RRR", backend=backend)
    with pytest.raises(IKError) as ei:
        r3.inverse_dynamics(r3.home_position + [5.0, 0.0, 0.0], r3.home_quaternion)
    assert type(ei.value) is IKError and ei.value.reason == "ik_failure"


@pytest.mark.parametrize("bad", [float("nan"), -1.0, 0.0, 0.5, float("inf"), "1e6", True, None])
def test_max_condition_must_be_a_finite_bound_at_least_1(bad):
    """κ₁ >= 1 for every matrix: a bound below 1 refuses every state, NaN or inf lets singular ones through."""
    from pkm_dynamics import load_model

    if bad is None:                  # None is load_model's "the default"
        assert load_model("3RRR", max_condition=bad).max_condition == 1e6
        return
    with pytest.raises(StateError, match="max_condition: expected a finite number >= 1") as ei:
        load_model("3RRR", max_condition=bad)
    check_error(ei, StateError)
    assert load_model("3RRR", max_condition=1e8).max_condition == 1e8
