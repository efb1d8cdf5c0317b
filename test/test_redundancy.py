"""Actuation redundancy (docs/robot-definition.md, "Extensions beyond the method restriction"):
active_joint lists, more actuators than DOF, the weighted minimum-norm efforts and the null-space
preload, on the test robots in test/robots/redundant/ (a planar 4-RRR, fast; a spatial 7-UPS with
two active joints in one leg, slow).

The references are independent of the code under test: the Pinocchio reference
(test/pkm_reference/) gives τ_s by RNEA on the legs; J_s^qa comes from finite differences of the
reference's own leg IK (Richardson extrapolation of central differences), and every property of τ_a
is checked against it: J_s^qaᵀ τ_a = τ_s, the power balance τ_aᵀ q̇_a = τ_sᵀ ṡ, τ_a in the range of
J_s^qa (minimum norm), W τ_a in its range (weighted optimality, the KKT condition), and a preload
that leaves τ_s unchanged.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from pkm_dynamics.core.errors import DefinitionError, ForwardKinematicsError, SingularityError, StateError
from pkm_dynamics.definition.load import load_definition, resolve_robot
from pkm_dynamics.definition.reader import load_text
from pkm_dynamics.loading import load_model
from pkm_dynamics.runtime.forward_kinematics import platform_trajectory
from pkm_reference.pinocchio_reference import AXES, ReferenceModel
from pkm_reference.states import random_state
from mujoco_rigid import rigid_limit, soft_impedances

ROBOTS = Path(__file__).parent / "robots" / "redundant"
PLANAR = ROBOTS / "4RRR.yaml"
SPATIAL = ROBOTS / "7UPS.yaml"
REL = 1e-9


@pytest.fixture(scope="module")
def planar():
    """(C model, NumPy model, reference) of the 4-RRR; one generated artifact for the module."""
    model = load_model(str(PLANAR), backend="c")
    return model, load_model(str(PLANAR), backend="python"), ReferenceModel(model.definition)


def _states(model, n, seed):
    rng = np.random.default_rng(seed)
    return [random_state(model.values, model.platform_dof, rng) for _ in range(n)]


def _args(s):
    return s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"]


def fd_actuator_jacobian(ref, actives, s, h=1e-3):
    """J_s^qa (n_a x n) by Richardson-extrapolated central differences of the reference's leg IK:
    column k is dq_a/ds_k for a translation along axis k or a rotation about it (frame 0)."""
    def q_a(position, rotation):
        q = ref.leg_ik(position, rotation)
        return np.array([q[i, j] for i, a in enumerate(actives) for j in a])

    def central(axis, step):
        plus, minus = [], []
        for sign, out in ((1.0, plus), (-1.0, minus)):
            p, r = np.array(s["position"], float), np.array(s["rotation"], float)
            if axis < 3:
                p[axis] += sign * step
            else:
                r = pin.exp3(sign * step * np.eye(3)[axis - 3]) @ r
            out.append(q_a(p, r))
        return (plus[0] - minus[0]) / (2 * step)

    cols = [AXES.index(c) for c in ref.dof]
    return np.stack([(4 * central(k, h / 2) - central(k, h)) / 3 for k in cols], axis=1)


def _actives(definition):
    return [[j - 1 for j in leg.active_joints] for leg in definition.legs]


def _rel(a, b):
    return np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300)


def _range_residual(jac, x):
    """|x - J J⁺ x| / |x|: 0 when x is in the range of J."""
    proj = jac @ np.linalg.lstsq(jac, x, rcond=None)[0]
    return np.max(np.abs(x - proj)) / np.max(np.abs(x))


def _check_against_reference(model, ref, s, weights=None, preload=None):
    r = model.inverse_dynamics(*_args(s), weights=weights, preload=preload)
    expect = ref.inverse_dynamics(*_args(s))
    jac = fd_actuator_jacobian(ref, _actives(model.definition), s)
    tau_s, tau_a = expect["platform_wrench"], r.actuator_efforts
    sdot = np.concatenate([s["v"], s["w"]])[[AXES.index(c) for c in ref.dof]]
    assert _rel(r.platform_wrench, tau_s) < REL                     # τ_s: RNEA on the legs
    assert _rel(jac.T @ tau_a, tau_s) < REL                         # J_s^qaᵀ τ_a = τ_s
    assert abs(tau_a @ (jac @ sdot) - tau_s @ sdot) <= REL * np.abs(tau_s).max() * np.abs(sdot).max() * 10
    assert _rel(r.inverse_jacobian, jac) < 1e-7                     # the model's J_s^qa is that Jacobian
    w = model.actuator_weights if weights is None else np.asarray(weights, float)
    p = np.zeros(model.n_actuators) if preload is None else np.asarray(preload, float)
    assert _range_residual(jac, w * (tau_a - p)) < 1e-8             # KKT: W (τ_a − p) ∈ range(J_s^qa)
    return r, jac, expect


def test_planar_definition_and_info(planar):
    model = planar[0]
    assert (model.n_actuators, model.dof, model.redundant) == (4, 3, True)
    assert model.actuator_names == ("leg1_q1", "leg2_q1", "leg3_q1", "leg4_q1")
    # a list of one joint is that joint: the same structure as the plain integer
    d = model.definition
    assert [leg.structure() for leg in d.legs] == [{"active_joint": 1}] * 4
    out = subprocess.run([sys.executable, "-m", "pkm_dynamics.cli.main", "info", str(PLANAR)],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "redundant (4 actuators for 3 DOF)" in out.stdout


def test_square_robots_unchanged():
    """A plain integer keeps its meaning: the product robots are not redundant, their structure
    dicts hold the integer, one actuator per leg."""
    for name in ("3RRR", "6UPS", "4PRRR"):
        d = load_definition(resolve_robot(name))
        assert not d.redundant and d.n_actuators == d.dof == len(d.legs)
        assert all(leg.structure() == {"active_joint": leg.active_joint} for leg in d.legs)


def test_planar_minimum_norm_against_reference(planar):
    model, python, ref = planar
    for s in _states(model, 3, seed=1):
        r, jac, expect = _check_against_reference(model, ref, s)
        # the minimum-norm solution itself: the reference's lstsq of its own J, and τ_a ∈ range(J)
        assert _rel(r.actuator_efforts, expect["actuator_efforts"]) < 1e-8
        assert _range_residual(jac, r.actuator_efforts) < 1e-8
        assert r.redundant and r.actuator_efforts.shape == (4,) and r.inverse_jacobian.shape == (4, 3)


def test_planar_weighted_and_preload_against_reference(planar):
    model, python, ref = planar
    weights, preload = [1.0, 3.0, 0.5, 2.0], [5.0, -5.0, 5.0, -5.0]
    s = _states(model, 1, seed=2)[0]
    plain = model.inverse_dynamics(*_args(s))
    weighted = _check_against_reference(model, ref, s, weights=weights)[0]
    loaded = _check_against_reference(model, ref, s, weights=weights, preload=preload)[0]
    assert np.allclose(loaded.platform_wrench, plain.platform_wrench, rtol=0, atol=0)   # preload: τ_s unchanged
    jt = plain.inverse_jacobian.T
    assert np.max(np.abs(jt @ (loaded.actuator_efforts - weighted.actuator_efforts))) < 1e-9 * np.max(preload)
    assert np.max(np.abs(loaded.actuator_efforts - weighted.actuator_efforts)) > 1e-3    # ... but τ_a moves
    # the weighted optimum beats every other solution of Jᵀ τ = τ_s in τᵀ W τ
    w = np.asarray(weights)
    null = np.linalg.svd(jt)[2][-1]
    cost = weighted.actuator_efforts @ (w * weighted.actuator_efforts)
    for eps in (1e-3, -1e-3):
        other = weighted.actuator_efforts + eps * null
        assert other @ (w * other) > cost


def test_planar_c_and_numpy_agree_batches_too(planar):
    model, python, _ = planar
    states = _states(model, 4, seed=3)
    batch = [np.array([x[k] for x in states]) for k in ("position", "quaternion", "v", "w", "a", "dw")]
    rc, rp = model.inverse_dynamics(*batch), python.inverse_dynamics(*batch)
    assert model.backend == "c" and python.backend == "python"
    assert rc.actuator_efforts.shape == (4, 4) and rc.redundant
    for name in ("actuator_efforts", "platform_wrench", "inverse_jacobian", "actuator_velocities",
                 "actuator_accelerations", "actuator_positions"):
        assert np.allclose(getattr(rc, name), getattr(rp, name), rtol=1e-9, atol=1e-10), name   # IK tolerance
    one = model.inverse_dynamics(*_args(states[-1]))
    assert np.allclose(one.actuator_efforts, rc.actuator_efforts[-1], rtol=1e-12, atol=1e-12)
    pre = [1.0, 2.0, 3.0, 4.0]
    b1, b2 = model.inverse_dynamics(*batch, preload=pre), python.inverse_dynamics(*batch, preload=pre)
    assert np.allclose(b1.actuator_efforts, b2.actuator_efforts, rtol=1e-9, atol=1e-10)
    out = np.zeros(model.out_size)
    model.inverse_dynamics_into(model.create_data(), out, *_args(states[0]))
    assert np.allclose(out[model.out_layout["actuator_efforts"]], rc.actuator_efforts[0], rtol=1e-12, atol=1e-12)


def test_planar_rank_deficiency_is_a_singularity(planar):
    """κ₁ = ‖J‖₁‖J⁺‖₁ of the tall J_s^qa beyond max_condition is a SingularityError in both backends,
    never a torque (κ₁ here from NumPy's SVD pseudo-inverse); a tall J of rank < n is refused by the
    efforts solve itself."""
    from pkm_dynamics.core.checks import condition_1norm
    from pkm_dynamics.runtime.inverse_dynamics import solve_efforts
    s = _args(_states(planar[0], 1, seed=4)[0])
    jac = planar[0].inverse_dynamics(*s).inverse_jacobian
    kappa = condition_1norm(jac, np.linalg.pinv(jac))
    for backend in ("c", "python"):
        strict = load_model(str(PLANAR), backend=backend, max_condition=0.99 * kappa)
        with pytest.raises(SingularityError, match=f"J_s\\^qa is singular or ill-conditioned \\(condition "
                                                   f"{kappa:.3g}"):
            strict.inverse_dynamics(*s)
        load_model(str(PLANAR), backend=backend, max_condition=1.01 * kappa).inverse_dynamics(*s)
    rank2 = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0], [2.0, -1.0, 0.0]])
    with pytest.raises(SingularityError):
        solve_efforts(rank2, np.ones(3), 1e6, True)


def test_api_argument_errors(planar):
    model = planar[0]
    s = _args(_states(model, 1, seed=5)[0])
    for kwargs, match in (({"preload": [1.0, 2.0]}, "preload: expected 4 finite numbers"),
                          ({"preload": [1.0, 2.0, np.nan, 0.0]}, "preload: expected 4 finite"),
                          ({"weights": [1.0, 0.0, 1.0, 1.0]}, "weights: expected 4 positive")):
        with pytest.raises(StateError, match=match):
            model.inverse_dynamics(*s, **kwargs)


def test_forward_kinematics_is_refused_in_one_line(planar):
    """More actuator positions than DOF over-determine the pose: the FK refuses the robot (no
    LinAlgError from a determinant of the tall J)."""
    model = planar[0]
    q = np.zeros(model.n_actuators)
    for call in (lambda: model.forward_kinematics(q),
                 lambda: model.platform_motion(q, q, q),
                 lambda: platform_trajectory(model, q[None], q[None], q[None])):
        with pytest.raises(ForwardKinematicsError, match="actuation redundancy .4 actuators for 3 DOF"):
            call()


def test_forward_dynamics_inverts_redundant_efforts(planar):
    """τ_s = J_s^qaᵀ τ_a is unique: forward dynamics of the (preloaded) efforts gives back ṡ'."""
    model = planar[0]
    s = _states(model, 1, seed=6)[0]
    r = model.inverse_dynamics(*_args(s), preload=[3.0, -1.0, 2.0, 0.5])
    acc = model.forward_dynamics(s["position"], s["quaternion"], s["v"], s["w"], r.actuator_efforts)
    got = np.concatenate([acc.linear_acceleration, acc.angular_acceleration])
    assert np.allclose(got, np.concatenate([s["a"], s["dw"]]), rtol=0, atol=1e-9)


_PLANAR_TEXT = PLANAR.read_text()


@pytest.mark.parametrize("old, new, match", [
    ("active_joint: [1]", "active_joint: [1, 3]", r"legs\[3\]\.active_joint\[1\]: the actuated joint must be a leg "
                                                  r"joint before the coupling joint 3 \(1 .. 2\), got 3"),
    ("active_joint: [1]", "active_joint: [1, 1]", "each joint is actuated at most once"),
    ("active_joint: [1]", "active_joint: []", "a passive leg\\) needs full-frame legs"),
    ("active_joint: [1]", "active_joint: [1, 2]\n    actuator_name: [a]", "expected 2 names, one per active joint"),
    ("active_joint: [1]", "active_joint: [1, 2]\n    actuator_weights: [1, -2]",
     "actuator_weights: expected a positive number or a list of 2 positive numbers"),
])
def test_definition_errors(old, new, match):
    with pytest.raises(DefinitionError, match=match):
        load_text(_PLANAR_TEXT.replace(old, new), "4RRR.yaml")


def test_too_few_actuators_is_refused():
    blocks = _PLANAR_TEXT.split("\n  - base:")
    two_legs = "\n  - base:".join(blocks[:3]) + "\nhome:" + _PLANAR_TEXT.split("\nhome:")[1]
    with pytest.raises(DefinitionError, match=r"has 3 DOF \(x, y, rz\), so it needs 3 actuated legs, got 2"):
        load_text(two_legs, "4RRR.yaml")
    one_leg_two = "\n  - base:".join(blocks[:2]).replace("active_joint: 1", "active_joint: [1, 2]") + \
        "\nhome:" + _PLANAR_TEXT.split("\nhome:")[1]
    with pytest.raises(DefinitionError, match=r"so it needs at least 3 actuators, got 2 in 1 legs"):
        load_text(one_leg_two, "4RRR.yaml")


@pytest.mark.slow
def test_spatial_against_reference():
    """7-UPS: eight actuators (leg 7 actuates q2 and q3, with weights) for six DOF."""
    model = load_model(str(SPATIAL), backend="c")
    python = load_model(str(SPATIAL), backend="python")
    ref = ReferenceModel(model.definition)
    assert (model.n_actuators, model.redundant) == (8, True)
    assert model.actuator_names[-2:] == ("leg7_tilt", "leg7_stroke")
    weights = np.ones(8)
    weights[6] = 4.0                                     # the definition's actuator_weights
    assert np.array_equal(model.actuator_weights, weights)
    for s in _states(model, 2, seed=7):
        r = _check_against_reference(model, ref, s, weights=None)[0]
        assert _range_residual(r.inverse_jacobian, weights * r.actuator_efforts) < 1e-8     # the definition's W
        rp = python.inverse_dynamics(*_args(s))
        assert np.allclose(r.actuator_efforts, rp.actuator_efforts, rtol=1e-12, atol=1e-12)
        _check_against_reference(model, ref, s, weights=np.ones(8), preload=np.linspace(-20, 20, 8))


def test_mujoco_accelerations_under_preloaded_redundant_efforts(planar, tmp_path):
    """MuJoCo through the MJCF export (a motor on every active joint): the platform accelerates as
    wanted under our τ_a, with and without a null-space preload (the softness of MuJoCo's loop
    constraints extrapolated away as in test_mujoco.py)."""
    check_mujoco(planar[0], tmp_path, [30.0, -30.0, 30.0, -30.0])


def check_mujoco(model, tmp_path, preload, n_states=2, seed=8, bound=None):
    """The MuJoCo check above for ``model`` (its MJCF export) with and without ``preload``; ``bound``
    on the relative platform-acceleration error (None: test_mujoco.py's RIGID_BOUND)."""
    pytest.importorskip("mujoco")
    import mujoco
    from pkm_dynamics.export.mjcf import SOLVER, export_mjcf
    from test_mujoco import RIGID_BOUND, _mujoco_acceleration

    mm = mujoco.MjModel.from_xml_path(str(export_mjcf(model.definition, model.values, tmp_path)))
    md = mujoco.MjData(mm)
    assert mm.nu == model.n_actuators
    assert [mm.actuator(k).name for k in range(mm.nu)] == list(model.actuator_names)
    d_stiff, d_soft = soft_impedances(SOLVER)
    for s in _states(model, n_states, seed=seed):
        x = list(_args(s))
        want = np.concatenate(x[4:])
        for load in (None, preload):
            res = model.inverse_dynamics(*x, preload=load)
            a_stiff = _mujoco_acceleration(mm, md, model, x, res, d_stiff)
            a_soft = _mujoco_acceleration(mm, md, model, x, res, d_soft)
            a_rigid = rigid_limit(a_stiff, a_soft, d_stiff, d_soft)
            assert np.linalg.norm(a_rigid - want) / np.linalg.norm(want) <= (bound or RIGID_BOUND)


def test_sweep_reports_every_actuator(planar):
    """A design sweep of the redundant robot: a column per actuator, the reference's minimum-norm
    efforts, and κ₁ = ‖J‖₁‖J⁺‖₁ of the reference's tall J_s^qa."""
    from pkm_dynamics.kinematics.trajectory import smooth_trajectory
    from pkm_dynamics.sweep.evaluate import evaluate_designs

    model = planar[0]
    tr = smooth_trajectory(model.definition, model.values, duration=0.2, rate=50.0)
    res = evaluate_designs(model, {"l1": [0.40, 0.42]}, tr, progress=False)
    assert res["feasible"].all()
    d = model.definition
    for k, l1 in enumerate((0.40, 0.42)):
        ref = ReferenceModel(d, d.values(constants={"l1": l1}))
        rows = [ref.inverse_dynamics(*(a[i] for a in tr.arrays())) for i in range(len(tr))]
        peak = np.abs([r["actuator_efforts"] for r in rows]).max(axis=0)
        got = res.loc[k, [f"peak_effort_{a}" for a in model.actuator_names]].to_numpy(dtype=float)
        np.testing.assert_allclose(got, peak, rtol=1e-8)
        kappa = max(np.linalg.norm(r["inverse_jacobian"], 1) * np.linalg.norm(np.linalg.pinv(r["inverse_jacobian"]), 1)
                    for r in rows)
        assert res.loc[k, "max_condition"] == pytest.approx(kappa, rel=1e-8)


def test_urdf_names_every_actuator():
    """The URDF names every actuator (the C and MATLAB exports of redundant robots:
    test_export_c_redundant.py, test_export_matlab.py)."""
    from pkm_dynamics.export.urdf import joint_names

    spatial = load_definition(SPATIAL)
    assert joint_names(spatial)[6][1:3] == ["leg7_tilt", "leg7_stroke"]


def test_simulate_with_feedforward_and_pd_tracks_the_reference(planar):
    """simulate() of the redundant robot: the feedforward (minimum-norm τ_a) and the actuator-space
    PD (pseudo-inverse actuator inertia) keep the platform on the built-in trajectory."""
    from pkm_dynamics.runtime.simulate import Reference, feedforward, pd, simulate

    model = planar[0]
    ref = Reference(model, 0.1, dt=0.002)
    for controller in (feedforward(model, ref), pd(model, ref)):
        res = simulate(model, ref.initial_state(), controller, 0.1, 0.002)
        assert res.reason == "completed", res.message
        assert res.actuator_efforts.shape == (len(res.t), 4)
        want = np.array([ref(t)[0] for t in res.t])
        assert np.max(np.abs(res.position - want)) < 1e-4


@pytest.mark.parametrize("method", ["constraint", "newton_euler"])
def test_the_reference_projections_refuse_redundancy_in_one_line(method):
    """Their actuator Jacobian is square and their tree efforts one per leg: a redundant robot is
    refused before generation (it raised a NumPy reshape ValueError)."""
    from pkm_dynamics.core.errors import ArtifactError
    from pkm_dynamics.generator.methods import generate_method
    with pytest.raises(ArtifactError, match=r"actuation redundancy \(4 actuators for 3 DOF\)") as err:
        generate_method(load_definition(PLANAR), method)
    assert "\n" not in str(err.value)
