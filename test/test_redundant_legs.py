"""Actuation redundancy together with full-frame legs and with per-leg (asymmetric) structure, on
two test robots in test/robots/redundant/: a 5-RUU Schönflies robot (3T1R, five actuated
full-frame legs for four DOF, one weighted actuator) and an asymmetric planar robot (RRR, PRR, RPR
and a second PRR leg actuated at its revolute joint: four actuators for three DOF, one weighted).

The references are independent of the code under test (test_redundancy.py's): τ_s from the
Pinocchio reference's RNEA on every leg chain (test/pkm_reference/), J_s^qa from finite
differences of the reference's own leg IK, and the efforts checked against them: J_s^qaᵀ τ_a = τ_s,
the power balance τ_aᵀ q̇_a = τ_sᵀ ṡ, the weighted optimality (KKT) condition W (τ_a − p) ∈
range(J_s^qa), and the weighted minimum-norm efforts formed from the reference's τ_s and J alone;
MuJoCo (the MJCF export) accelerates the platform as wanted under those efforts.
The C evaluator (pkm_redundant_legs.c, what backend='auto' picks) agrees with the NumPy one to 1e-12.
"""

from pathlib import Path
import shutil

import numpy as np
import pytest

from pkm_dynamics.artifact import c_kernel
from pkm_dynamics.core.checks import condition_1norm
from pkm_dynamics.core.errors import SingularityError
from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.loading import load_model
from pkm_reference.pinocchio_reference import AXES, ReferenceModel
from test_c_sources import compile_alone, KERNEL_DIR
from test_redundancy import _actives, _args, _range_residual, _rel, _states, check_mujoco, fd_actuator_jacobian

ROBOTS = Path(__file__).parent / "robots" / "redundant"
FRAME = ROBOTS / "5RUU.yaml"
ASYMMETRIC = ROBOTS / "4RRR_PRR_RPR_PRR.yaml"
REL = 1e-9          # against the reference's RNEA
FD = 1e-7           # what Richardson-extrapolated central differences of the leg IK resolve
PARITY = 1e-12      # C against NumPy


def _models(path):
    """(model with backend='auto', NumPy model, reference): one generated artifact per robot."""
    model = load_model(str(path))
    return model, load_model(str(path), backend="python"), ReferenceModel(model.definition)


@pytest.fixture(scope="module")
def frame():
    return _models(FRAME)


@pytest.fixture(scope="module")
def asymmetric():
    return _models(ASYMMETRIC)


@pytest.fixture(params=["frame", "asymmetric"])
def robot(request):
    return request.getfixturevalue(request.param)


def _weighted_efforts(jac, tau_s, w, p):
    """argmin (τ − p)ᵀ W (τ − p) subject to Jᵀ τ = τ_s, by the KKT system (not the model's formula)."""
    n_a, n = jac.shape
    kkt = np.block([[np.diag(w), jac], [jac.T, np.zeros((n, n))]])
    return np.linalg.solve(kkt, np.concatenate([w * p, tau_s]))[:n_a]


def _check(model, ref, s, weights=None, preload=None):
    r = model.inverse_dynamics(*_args(s), weights=weights, preload=preload)
    tau_s = ref.inverse_dynamics(*_args(s))["platform_wrench"]
    jac = fd_actuator_jacobian(ref, _actives(model.definition), s)
    sdot = np.concatenate([s["v"], s["w"]])[[AXES.index(c) for c in ref.dof]]
    tau_a = r.actuator_efforts
    w = model.actuator_weights if weights is None else np.asarray(weights, float)
    p = np.zeros(model.n_actuators) if preload is None else np.asarray(preload, float)
    assert _rel(r.platform_wrench, tau_s) < REL                         # τ_s: RNEA on the legs
    assert _rel(r.inverse_jacobian, jac) < FD                           # J_s^qa: FD of the reference IK
    assert _rel(r.inverse_jacobian.T @ tau_a, tau_s) < REL              # J_s^qaᵀ τ_a = τ_s ...
    assert _rel(jac.T @ tau_a, tau_s) < FD                              # ... with the reference's J too
    assert abs(tau_a @ (jac @ sdot) - tau_s @ sdot) <= FD * np.abs(tau_a).max() * np.abs(jac @ sdot).max() * 10
    assert _range_residual(jac, w * (tau_a - p)) < 1e-6                 # KKT: W (τ_a − p) ∈ range(J)
    assert _rel(tau_a, _weighted_efforts(jac, tau_s, w, p)) < 1e-6      # the weighted optimum itself
    return r


def test_both_robots_are_redundant_and_run_on_the_c_evaluator(frame, asymmetric):
    for (model, python, _), shape in ((frame, (5, 4)), (asymmetric, (4, 3))):
        assert model.backend == "c" and model.backend_reason is None and python.backend == "python"
        assert model.redundant and (model.n_actuators, model.dof) == shape
    assert frame[0].definition.full_frame and not frame[0].definition.asymmetric
    assert asymmetric[0].definition.asymmetric and not asymmetric[0].definition.full_frame
    assert list(frame[0].actuator_weights) == [1.0, 1.0, 1.0, 1.0, 2.5]
    assert list(asymmetric[0].actuator_weights) == [1.0, 1.0, 1.0, 0.5]
    # three kinds of active joint: R (leg 1), P (legs 2, 3), R after the carriage (leg 4)
    assert asymmetric[0].actuator_types == ("R", "P", "P", "R")


def test_efforts_against_reference(robot):
    model, _, ref = robot
    for s in _states(model, 2, seed=11):
        r = _check(model, ref, s)
        assert r.redundant and r.inverse_jacobian.shape == (model.n_actuators, model.dof)


def test_terms_and_regressor_give_the_reference_wrench(robot):
    """M s̈ + c + g and the regressor Y p of the redundant model: τ_s of the reference's RNEA."""
    model, _, ref = robot
    s = _states(model, 1, seed=17)[0]
    tau_s = ref.inverse_dynamics(*_args(s))["platform_wrench"]
    mass, c, grav = model.dynamics_terms(s["position"], s["quaternion"], s["v"], s["w"])
    sdd = np.concatenate([s["a"], s["dw"]])[[AXES.index(a) for a in model.platform_dof]]
    assert _rel(mass @ sdd + c + grav, tau_s) < REL
    y, _ = model.regressor(*_args(s))
    assert _rel(y @ model.dynamics_parameters(), tau_s) < REL


def test_per_call_weights_and_preload_against_reference(robot):
    model, python, ref = robot
    n_a = model.n_actuators
    weights, preload = np.linspace(0.5, 3.0, n_a), 4.0 * (-1.0) ** np.arange(n_a)
    s = _states(model, 1, seed=12)[0]
    plain = model.inverse_dynamics(*_args(s))
    loaded = _check(model, ref, s, weights=weights, preload=preload)
    assert np.array_equal(loaded.platform_wrench, plain.platform_wrench)       # a preload leaves τ_s as it is
    assert np.max(np.abs(loaded.actuator_efforts - plain.actuator_efforts)) > 1e-3
    # C against NumPy, both warm-started from home (the IK's last bits depend on the warm start)
    fast = model.inverse_dynamics(*_args(s), weights=weights, preload=preload, data=model.create_data())
    slow = python.inverse_dynamics(*_args(s), weights=weights, preload=preload, data=python.create_data())
    assert _rel(fast.actuator_efforts, slow.actuator_efforts) < PARITY


FIELDS = ("actuator_efforts", "platform_wrench", "inverse_jacobian", "actuator_positions", "actuator_velocities",
          "actuator_accelerations", "leg_joint_positions", "leg_joint_velocities", "leg_joint_accelerations")


def test_c_and_numpy_agree(robot):
    """Single states warm-started along the same path in both backends, the C batch (which
    warm-starts each state from the previous one, as those singles did) and the flat stream result:
    every output of the redundant layout to 1e-12."""
    model, python, _ = robot
    states = _states(model, 4, seed=13)
    fast, slow = model.create_data(), python.create_data()
    singles = []
    for s in states:
        singles.append(model.inverse_dynamics(*_args(s), data=fast))
        other = python.inverse_dynamics(*_args(s), data=slow)
        for name in FIELDS:
            assert _rel(getattr(singles[-1], name), getattr(other, name)) < PARITY, name
    assert np.allclose(np.concatenate(fast.q), np.concatenate(slow.q), rtol=0, atol=1e-12)
    batch = model.inverse_dynamics(*[np.array([x[k] for x in states])
                                     for k in ("position", "quaternion", "v", "w", "a", "dw")], data=model.create_data())
    assert batch.actuator_efforts.shape == (4, model.n_actuators)
    for k, one in enumerate(singles):
        for name in FIELDS:
            assert _rel(getattr(batch, name)[k], getattr(one, name)) < PARITY, name
    out = np.zeros(model.out_size)
    model.inverse_dynamics_into(model.create_data(), out, *_args(states[0]))
    assert _rel(out[model.out_layout["actuator_efforts"]], batch.actuator_efforts[0]) < PARITY


def test_forward_dynamics_inverts_the_efforts(robot):
    """τ_s = J_s^qaᵀ τ_a is unique: forward dynamics of the preloaded efforts gives back ṡ'."""
    model = robot[0]
    s = _states(model, 1, seed=14)[0]
    r = model.inverse_dynamics(*_args(s), preload=np.linspace(-3.0, 3.0, model.n_actuators))
    acc = model.forward_dynamics(s["position"], s["quaternion"], s["v"], s["w"], r.actuator_efforts)
    got = np.concatenate([acc.linear_acceleration, acc.angular_acceleration])
    assert np.allclose(got, np.concatenate([s["a"], s["dw"]]), rtol=0, atol=1e-9)


def test_mujoco_accelerations_under_the_efforts(robot, tmp_path):
    """A third reference: MuJoCo through the MJCF export (a motor on every active joint) accelerates
    the platform as wanted under τ_a, with and without a preload (which MuJoCo must not see: it lies
    in the null space of J_s^qaᵀ). The 5-RUU's bound is that of the full-frame legs' MuJoCo check
    (test_full_frame.py: the coupling row a revolute joint, two connects on its axis)."""
    model = robot[0]
    check_mujoco(model, tmp_path, 20.0 * (-1.0) ** np.arange(model.n_actuators),
                 bound=5e-5 if model.definition.full_frame else None)


def test_ill_conditioned_jacobian_is_a_singularity_in_both_backends(robot):
    """κ₁ = ‖J‖₁‖J⁺‖₁ of the tall J_s^qa above max_condition: a SingularityError, never a torque."""
    model = robot[0]
    s = _args(_states(model, 1, seed=15)[0])
    jac = model.inverse_dynamics(*s).inverse_jacobian
    kappa = condition_1norm(jac, np.linalg.pinv(jac))
    path = str(FRAME if model.definition.full_frame else ASYMMETRIC)
    for backend in ("c", "python"):
        strict = load_model(path, backend=backend, max_condition=0.99 * kappa)
        with pytest.raises(SingularityError, match=f"J_s\\^qa is singular or ill-conditioned \\(condition "
                                                   f"{kappa:.3g}"):
            strict.inverse_dynamics(*s)


@pytest.mark.parametrize("path", [FRAME, ASYMMETRIC], ids=["frame", "asymmetric"])
def test_evaluator_compiles_alone_without_warnings(path, tmp_path):
    """pkm_redundant_legs.c after the legs' evaluator (pkm_frame.c or pkm_asym.c) and pkm_redundant.c,
    for the layout of each robot; a model's text holds the legs' evaluator, the efforts of
    pkm_redundant.c (not its square-leg evaluate) and this file's evaluate, which the ABI calls."""
    if not shutil.which("gcc"):
        pytest.skip("no C compiler (gcc) on PATH")
    definition = load_definition(path)
    layout = c_kernel.layout_defines(definition)
    assert "#define G_SIZE (G_WEIGHTS + NA)" in layout and "static const int ACTLEG[" in layout
    proc = compile_alone("pkm_redundant_legs.c", layout, tmp_path)
    assert proc.returncode == 0, proc.stderr[-3000:]
    text = c_kernel.kernel_text(definition)
    assert text.endswith(c_kernel.REDUNDANT_EFFORTS + c_kernel.REDUNDANT_LEGS) and "#include" not in text
    assert (KERNEL_DIR / "pkm_redundant_legs.c").read_text().endswith(c_kernel.REDUNDANT_LEGS)
    assert "pkm_red_efforts(" in c_kernel.REDUNDANT_EFFORTS and "pkm_core_evaluate(" not in c_kernel.REDUNDANT_EFFORTS
    legs = c_kernel.FRAME_KERNEL if definition.full_frame else c_kernel.ASYMMETRIC_AFTER
    assert legs in text and text.rstrip().endswith("#define pkm_core_evaluate pkm_red_legs_evaluate")


@pytest.mark.slow       # generates a DynPar 1 and a DynPar 3 model of each robot (~10 s to a minute each)
@pytest.mark.parametrize("path", [FRAME, ASYMMETRIC], ids=["frame", "asymmetric"])
def test_parameter_forms_give_the_same_efforts(path):
    """DynPar 1 (mass, CoM, inertia about the CoM) and DynPar 3 (base parameters, regrouped on random
    states of the redundant model) give DynPar 2's efforts, on the C evaluator."""
    two = load_model(str(path))
    for form, tol in ((1, 1e-12), (3, 1e-10)):
        other = load_model(str(path), parameters=form)
        assert other.backend == "c" and other.info["parameter_form"] == form
        for s in _states(two, 3, seed=16):
            assert _rel(other.inverse_dynamics(*_args(s)).actuator_efforts,
                        two.inverse_dynamics(*_args(s)).actuator_efforts) < tol
