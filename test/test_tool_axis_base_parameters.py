"""Base parameters (DynPar 3) of 3T2R platforms (robot-definition.md "3T2R platforms").

The actuator efforts τ_a = J_s^qa⁻ᵀ Tᵀ τ_s6 see the DynPar 2 parameters only through the reduced
wrench τ_s = Tᵀ τ_s6 (T the state-dependent map of the five free quasi-velocities to the twist), so
the regrouping is that of the reduced regressor Tᵀ Y6: a column that reaches τ_s6 only along the
legs' constraint (the null space of Tᵀ) is not identifiable from any effort. Checked here against
references that do not use the regressor code or the rank analysis:

- DynPar 3 efforts equal DynPar 2 efforts on random states (C and NumPy evaluators), also at
  another dimensioning and gravity (the generated regrouping follows the values);
- the base parameter count is the rank of the reduced regressor obtained by finite differences of
  the DynPar 2 model's τ_s with respect to each DynPar 2 parameter (a DynPar 2 values file per
  parameter: the generated platform_wrench, not the regressor), and it is smaller than the rank of
  the same differences of the full wrench τ_s6, which would keep a column no effort distinguishes;
- the base regressor reproduces τ_s, and through identification's actuator-space regressor the
  DynPar 2 efforts; least squares on those efforts recovers the base parameters;
- the platform motion from the actuators' rates (what `identify` takes from a log) equals the
  trajectory's inputs, with the rates from finite differences of the actuator positions; `identify`
  of a log of a DynPar 2 model with other masses predicts another log's efforts.

Robots outside config/robots: test/robots/t2r/5RRRPR.yaml (fast) and test/robots/t2r/5RRRPR_wrist.yaml
(another leg: offsets along the arm's joint axes, which regroup the parameters differently, and
actuated wrist revolutes with passive struts; slow).
"""

from dataclasses import replace
from pathlib import Path
from types import MappingProxyType
import warnings

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.artifact.values_file import ValuesFile
from pkm_dynamics.identification.logs import write_actuator_log
from pkm_dynamics.identification.pipeline import identify, Options
from pkm_dynamics.identification.regression import actuator_regressor
from pkm_dynamics.kinematics.trajectory import random_states, smooth_trajectory, trajectory_at
from pkm_dynamics.runtime.forward_kinematics import platform_trajectory
from pkm_dynamics.runtime.regressor import regressor_batch

ROBOTS = Path(__file__).resolve().parent / "robots" / "t2r"
GRAVITY = [1.3, -0.8, -9.6]          # generic: no first moment hides behind a gravity normal to it
N_STATES = 10


def _load(path, form, backend="auto"):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # a NumPy fallback warning where no C compiler is there
        return load_model(str(path), parameters=form, backend=backend)


@pytest.fixture(scope="module", params=[pytest.param("5RRRPR"),
                                        pytest.param("5RRRPR_wrist", marks=pytest.mark.slow)])
def forms(request):
    path = ROBOTS / f"{request.param}.yaml"
    return {2: _load(path, 2).with_values(gravity=GRAVITY), 3: _load(path, 3).with_values(gravity=GRAVITY),
            "2py": _load(path, 2, backend="python").with_values(gravity=GRAVITY),
            "3py": _load(path, 3, backend="python").with_values(gravity=GRAVITY)}


def _states(model, n=N_STATES, seed=3):
    """Random states within 1 cm and 0.04 rad of home (the legs' loop closure from home converges
    there for both robots; at 0.08 rad it fails for a few)."""
    s = random_states(model.definition, model.values, n=n, rng=np.random.default_rng(seed), pos_scale=0.01,
                      rot_scale=0.04)
    return [s.position, s.quaternion, s.linear_velocity, s.angular_velocity, s.linear_acceleration,
            s.angular_acceleration]


def _rel(ours, theirs):
    return float(np.max(np.abs(np.asarray(ours) - theirs)) / np.max(np.abs(theirs)))


def test_dynpar3_efforts_equal_dynpar2_efforts(forms):
    m2, m3, m3py = forms[2], forms[3], forms["3py"]
    base = m3.info["base_parameters"]
    # the generated regrouping where every coefficient is a monomial in the constants (5RRRPR); the
    # wrist robot's 5·(l2² + o2²) is a sum: the runtime's least-squares regrouping at the values
    assert m3.info["parameter_form"] == 3 and (base["function"] == "base_parameters") == base["groupings_symbolic"]
    assert m3py.backend == "python" and m3.backend == m2.backend, "backend='auto' picks C where it compiles"
    states = _states(m2, n=30)
    # each evaluator against itself: the C and NumPy loop closures stop at their own 1e-12 residual
    for model, dynpar2 in ((m3, m2), (m3py, forms["2py"])):
        r, ref = model.inverse_dynamics(*states), dynpar2.inverse_dynamics(*states)
        assert _rel(r.actuator_efforts, ref.actuator_efforts) < 1e-12, model.backend
        assert _rel(r.platform_wrench, ref.platform_wrench) < 1e-12, model.backend
    # another dimensioning and gravity: the generated regrouping (monomials in the constants) follows them
    consts = {c: v * 1.03 for c, v in m2.definition.constants.items()}
    o2, o3 = (m.with_values(constants=consts, gravity=[-0.9, 1.1, -9.7]) for m in (m2, m3))
    states = _states(o2, seed=8)
    assert _rel(o3.inverse_dynamics(*states).actuator_efforts, o2.inverse_dynamics(*states).actuator_efforts) < 1e-12


def _unit_columns(m2, states):
    """Finite differences of τ_s and τ_s6 of the DynPar 2 model with respect to each DynPar 2
    parameter (one values file per parameter; τ is linear in them): (N·5, n_p), (N·6, n_p)."""
    names = list(m2.info["regressor_parameters"])
    p0 = dict(zip(names, m2.dynamics_parameters()))

    def wrenches(params):
        vf = ValuesFile(2, MappingProxyType(params), MappingProxyType({}), MappingProxyType({}))
        r = m2.with_values_file(vf).inverse_dynamics(*states)
        return r.platform_wrench.ravel(), r.dependent_rotation.full_wrench.ravel()

    base5, base6 = wrenches(p0)
    cols5, cols6 = [], []
    for n in names:
        step = 1e-2 * max(abs(p0[n]), 1e-3)
        w5, w6 = wrenches({**p0, n: p0[n] + step})
        cols5.append((w5 - base5) / step)
        cols6.append((w6 - base6) / step)
    return np.array(cols5).T, np.array(cols6).T, names


def _rank(y):
    y = y[:, np.linalg.norm(y, axis=0) > 1e-9 * np.linalg.norm(y, axis=0).max()]
    sv = np.linalg.svd(y / np.linalg.norm(y, axis=0), compute_uv=False)
    return int(np.sum(sv > 1e-7 * sv[0]))


def test_base_count_is_the_rank_of_the_reduced_regressor(forms):
    m2, m3 = forms[2], forms[3]
    states = _states(m2, n=12, seed=5)
    y5, y6, names = _unit_columns(m2, states)
    info = m3.info["base_parameters"]
    assert info["count"] == len(m3.base_parameters) == _rank(y5) < info["of"]
    # the full wrench sees more: a regrouping of Y6 would keep a column no actuator effort distinguishes
    assert _rank(y6) > _rank(y5)
    # the finite differences are the DynPar 2 regressor Tᵀ Y6 (the regressor code against platform_wrench)
    y, reg_names, _ = regressor_batch(m2, *states)
    assert reg_names == names
    assert _rel(y.reshape(-1, len(names)), y5) < 1e-6
    # and the base regressor has full column rank at the rank of the differences
    yb, _, _ = regressor_batch(m3, *states, base=True)
    assert _rank(yb.reshape(-1, yb.shape[-1])) == yb.shape[-1] == _rank(y5)


def test_base_regressor_and_identification(forms):
    m2, m3 = forms[2], forms[3]
    states = _states(m2, n=16, seed=11)
    ref = m2.inverse_dynamics(*states)
    yb, names, _ = regressor_batch(m3, *states, base=True)
    p_base = np.array([m3.base_parameters[n] for n in names])
    assert _rel(yb @ p_base, ref.platform_wrench) < 1e-10
    # identification's actuator-space regressor τ_a = J_s^qa⁻ᵀ Y_b p_base against the DynPar 2 efforts
    stacked = actuator_regressor(m3, states, ref.actuator_velocities)
    a = stacked.matrix.reshape(-1, stacked.matrix.shape[-1])
    assert list(stacked.names) == list(names)
    tau = ref.actuator_efforts.ravel()
    assert _rel(a @ p_base, tau) < 1e-10
    p_hat, *_ = np.linalg.lstsq(a, tau, rcond=None)
    assert _rel(p_hat, p_base) < 1e-6


def test_forward_dynamics_equals_dynpar2(forms):
    m2 = forms[2]
    states = _states(m2, n=6, seed=13)
    efforts = m2.inverse_dynamics(*states).actuator_efforts
    ref = m2.forward_dynamics(*states[:4], efforts)
    assert _rel(ref.linear_acceleration, states[4]) < 1e-9      # the inverse of the inverse dynamics
    for model, dynpar2 in ((forms[3], m2), (forms["3py"], forms["2py"])):
        f, ref = model.forward_dynamics(*states[:4], efforts), dynpar2.forward_dynamics(*states[:4], efforts)
        assert _rel(f.linear_acceleration, ref.linear_acceleration) < 1e-10, model.backend
        assert _rel(f.angular_acceleration, ref.angular_acceleration) < 1e-10, model.backend


def test_platform_motion_from_actuator_rates(forms):
    """q̇_a, q̈_a by 5-point finite differences of q_a(t) (no J_s^qa): the motion equals the inputs."""
    m2, h = forms[2], 1e-3
    t = np.linspace(0.2, 2.6, 5)
    q, states = [], None
    for k in (-2, -1, 0, 1, 2):
        s = trajectory_at(m2.definition, m2.values, t + k * h, duration=3.0, amplitude_scale=0.4)
        q.append(m2.inverse_dynamics(s.position, s.quaternion, s.linear_velocity, s.angular_velocity,
                                     s.linear_acceleration, s.angular_acceleration).actuator_positions)
        states = s if k == 0 else states
    qd = (q[0] - 8 * q[1] + 8 * q[3] - q[4]) / (12 * h)
    qdd = (-q[0] + 16 * q[1] - 30 * q[2] + 16 * q[3] - q[4]) / (12 * h * h)
    pos, _, v, w_in, a, dw_in = platform_trajectory(m2, q[2], qd, qdd)
    assert np.max(np.abs(pos - states.position)) < 1e-9
    for got, ref in ((v, states.linear_velocity), (w_in, states.angular_velocity), (a, states.linear_acceleration),
                     (dw_in, states.angular_acceleration)):
        assert _rel(got, ref) < 1e-6
    one = m2.platform_motion(q[2][1], qd[1], qdd[1])
    assert _rel(one.angular_acceleration, states.angular_acceleration[1]) < 1e-6


def _log(path, model, truth, duration, amplitude):
    tr = smooth_trajectory(model.definition, model.values, duration=duration, rate=1000.0, amplitude_scale=amplitude)
    r = truth.inverse_dynamics(tr.position, tr.quaternion, tr.linear_velocity, tr.angular_velocity,
                               tr.linear_acceleration, tr.angular_acceleration)
    write_actuator_log(path, model, 1_700_000_000_000_000_000 + np.round(tr.t * 1e9).astype(np.int64),
                       r.actuator_positions, r.actuator_efforts)
    return str(path)


def test_identify_a_log(forms, tmp_path):
    """Efforts of a DynPar 2 model with masses ±20 % and shifted CoMs (noise-free, 1 kHz); the
    trajectory stays near home (the 5RRRPR's J_s^qa changes sign at larger tilts)."""
    m2, m3 = forms[2], forms[3]
    rng = np.random.default_rng(3)

    def body(b):
        return replace(b, mass=b.mass * rng.choice([0.8, 1.2]), com=np.asarray(b.com) + rng.uniform(-0.01, 0.01, 3),
                       inertia=np.asarray(b.inertia) * rng.uniform(0.8, 1.2))
    truth = m2.with_values(platform=body(m2.values.platform), links=[body(b) for b in m2.values.links])
    train = _log(tmp_path / "train.mcap", m3, truth, 2.0, 0.4)
    valid = _log(tmp_path / "valid.mcap", m3, truth, 1.5, 0.3)
    result = identify(m3, [train], [valid], Options(effort_delay=0.0, cutoff=40.0))
    assert result.estimate.names == tuple(m3.base_parameters)
    identified, cad = result.residuals[valid]
    assert identified.max() < 0.01 and cad.min() > 0.05, (identified, cad)
