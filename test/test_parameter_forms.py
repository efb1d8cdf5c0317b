"""Dynamics parameter forms (DynPar 1, 2, 3) and the parameter-linear form τ_s = Y p.

- every form gives the same efforts (the forms differ in code, not in physics);
- Y·p equals the explicit model, for the full DynPar 2 regressor and for the base regressor;
- the base regressor has full column rank, equal to the rank of the full regressor;
- identification: efforts along a trajectory plus 1 % noise recover the base parameters by least
  squares within the error that the noise predicts (a wrong regressor or a wrong regrouping fails).
"""

from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import PkmDynamicsError, load_model
from pkm_dynamics.kinematics.trajectory import random_states, smooth_trajectory

REPO = Path(__file__).resolve().parent.parent
ROBOT_PATHS = sorted((REPO / "config" / "robots").glob("*.yaml"))
# structures outside config/robots (generating their three forms takes about a minute: slow)
TEST_ROBOT_PATHS = sorted((REPO / "test" / "robots").glob("*.yaml"))


# the planar robots keep every form's check in `make test`; the spatial ones (their DynPar 1 and 3
# models take 20-40 s each to generate) and the structures outside config/robots run with the slow set
FAST_ROBOTS = {"3RPR", "3RRR"}


@pytest.fixture(scope="module", params=[pytest.param(p, id=p.stem, marks=() if p.stem in FAST_ROBOTS else pytest.mark.slow)
                                        for p in ROBOT_PATHS]
                + [pytest.param(p, id=p.stem, marks=pytest.mark.slow) for p in TEST_ROBOT_PATHS])
def forms(request):
    return {form: load_model(request.param, parameters=form) for form in (1, 2, 3)}


def _state(s, k):
    return [a[k] for a in (s.position, s.quaternion, s.linear_velocity, s.angular_velocity, s.linear_acceleration,
                           s.angular_acceleration)]


def _rel(a, b):
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / max(np.linalg.norm(b), 1e-9))


def test_forms_agree_and_regressors_reproduce_the_model(forms):
    m2 = forms[2]
    # another dimensioning and gravity than the file's: the regrouping must follow the values
    consts = {c: v * 1.07 for c, v in m2.definition.constants.items()}
    others = {f: m.with_values(constants=consts, gravity=[1.2, -2.0, -9.5]) for f, m in forms.items()}
    s = random_states(m2.definition, others[2].values, n=8, rng=np.random.default_rng(3))
    for models in (forms, others):
        for k in range(8):
            x = _state(s, k)
            ref = models[2].inverse_dynamics(*x)
            for f in (1, 3):
                r = models[f].inverse_dynamics(*x)
                assert _rel(r.actuator_efforts, ref.actuator_efforts) < 1e-10, (f, k)
            y, _ = models[2].regressor(*x)
            assert _rel(y @ models[2].dynamics_parameters(), ref.platform_wrench) < 1e-10, k
            yb, names = models[3].regressor(*x, base=True)
            pb = np.array([models[3].base_parameters[n] for n in names])
            assert _rel(yb @ pb, ref.platform_wrench) < 1e-10, k


# The base set is generic in gravity; with gravity normal to a planar robot's plane the first moments
# of the links do no work and cannot be identified, so rank and identification use a tilted gravity.
TILTED = [1.5, -1.0, -9.6]


def test_base_regressor_has_full_rank_equal_to_full_regressor(forms):
    m3 = forms[3].with_values(gravity=TILTED)
    s = random_states(m3.definition, m3.values, n=40, rng=np.random.default_rng(5))
    full = np.vstack([m3.regressor(*_state(s, k))[0] for k in range(40)])
    base = np.vstack([m3.regressor(*_state(s, k), base=True)[0] for k in range(40)])

    def rank(a):
        a = a[:, np.linalg.norm(a, axis=0) > 0]
        sv = np.linalg.svd(a / np.linalg.norm(a, axis=0), compute_uv=False)
        return int(np.sum(sv > 1e-9 * sv[0]))

    info = m3.info["base_parameters"]
    assert set(m3.base_parameters) == set(info["independent"])
    assert base.shape[1] == info["count"] == len(m3.base_parameters)
    assert rank(base) == base.shape[1], "base regressor is rank deficient"
    assert rank(full) == base.shape[1], "base set smaller or larger than the rank of the full regressor"
    assert info["count"] < info["of"]


def test_identification_round_trip(forms):
    """Least squares on efforts with 1 % noise recovers p_base within 5 predicted standard deviations."""
    m3 = forms[3].with_values(gravity=TILTED)
    tr = smooth_trajectory(m3.definition, m3.values, duration=2.0, rate=50.0, amplitude_scale=1.5)
    rng = np.random.default_rng(11)
    rows, taus = [], []
    names = None
    for k in range(1, len(tr.t) - 1):
        x = _state(tr, k)
        r = m3.inverse_dynamics(*x)
        yb, names = m3.regressor(*x, base=True)
        # τ_a = J⁻ᵀ τ_s = J⁻ᵀ Y_b p: the regressor of the measured actuator efforts
        rows.append(np.linalg.solve(r.inverse_jacobian.T, yb))
        taus.append(r.actuator_efforts)
    a, tau = np.vstack(rows), np.concatenate(taus)
    sigma = 0.01 * np.sqrt(np.mean(tau ** 2))
    measured = tau + rng.normal(scale=sigma, size=tau.shape)
    p_true = np.array([m3.base_parameters[n] for n in names])
    p_hat, *_ = np.linalg.lstsq(a, measured, rcond=None)
    std = sigma * np.sqrt(np.diag(np.linalg.pinv(a.T @ a)))
    z = np.abs(p_hat - p_true) / std
    assert np.all(z < 5.0), dict(zip(names, np.round(z, 2)))
    # and the identified model predicts the noise-free efforts to about the noise level
    assert np.sqrt(np.mean((a @ p_hat - tau) ** 2)) < 0.5 * sigma


def test_symbolic_groupings_give_the_base_values(forms):
    """The groupings in model.json (texts in the constants) evaluate to the numerically regrouped
    base parameters, also for another dimensioning (so they are the symbolic regrouping)."""
    from pkm_dynamics.definition import expressions
    from pkm_dynamics.definition.parameters import parameter_values

    m3 = forms[3]
    info = m3.info["base_parameters"]
    if not info.get("groupings_symbolic"):
        pytest.skip("this structure has a regrouping coefficient that is not a monomial in the constants")
    for model in (m3, m3.with_values(constants={c: 1.05 * v for c, v in m3.definition.constants.items()})):
        env = {**model.values.constants, **parameter_values(model.definition, model.values)}
        for name, text in zip(info["independent"], info["groupings"]):
            value = expressions.parse(text, set(env)).evaluate(env)
            assert value == pytest.approx(model.base_parameters[name], rel=1e-9, abs=1e-12), text


@pytest.mark.parametrize("method", ["constraint", "newton_euler"])
def test_reference_methods_in_every_parameter_form(forms, method):
    """The code the report counts for the two reference methods in DynPar 1 and 3 computes the
    same efforts as the main model (not only the DynPar 2 code that test_methods.py checks)."""
    from pkm_dynamics.generator.methods import evaluate_method

    m2, m3 = forms[2], forms[3]
    s = random_states(m2.definition, m2.values, n=3, rng=np.random.default_rng(9))
    for k in range(3):
        x = _state(s, k)
        r = m2.inverse_dynamics(*x)
        for form, extra in ((1, {}), (3, {"base_parameters": m3.base_parameters})):
            tau = evaluate_method(m2.definition, m2.values, method, *x, leg_joint_positions=r.leg_joint_positions,
                                  parameters=form, **extra)
            assert _rel(tau, r.actuator_efforts) < 1e-9, (method, form, k)


@pytest.mark.slow
def test_base_regrouping_follows_how_the_geometry_is_written(forms, tmp_path):
    """The generated regrouping p_base = f(constants, DynPar 2) is written in the constants: a
    definition with the same structure that writes a length differently (d: 1.001*(l1) instead of
    l1) gets its own DynPar 3 model, which agrees with DynPar 2, and the other one is refused for it."""
    from pkm_dynamics.artifact.format import read_artifact
    from pkm_dynamics.definition.load import load_definition

    m3 = forms[3]
    d = m3.definition
    if not d.chain_value_entries() or m3.info["base_parameters"]["function"] is None:
        pytest.skip("no geometry expressed in constants")
    i, key = d.chain_value_entries()[0]
    text = Path(d.source).read_text()
    expr = d.chain[i].mdh[key].text
    old = f"{key}: {expr}"
    assert old in text
    path = tmp_path / f"{d.name}.yaml"
    path.write_text(text.replace(old, f'{key}: "1.001*({expr})"', 1))
    other = load_definition(path)
    assert other.structure_sha256() == d.structure_sha256()
    with pytest.raises(PkmDynamicsError, match="other expressions"):
        read_artifact(m3.model_path, other)
    m3b = load_model(path, model_dir=tmp_path / "models", parameters=3)
    m2b = load_model(path, model_dir=tmp_path / "models").with_values(gravity=TILTED)
    s = random_states(other, m2b.values, n=3, rng=np.random.default_rng(4))
    for k in range(3):
        assert _rel(m3b.with_values(gravity=TILTED).inverse_dynamics(*_state(s, k)).actuator_efforts,
                    m2b.inverse_dynamics(*_state(s, k)).actuator_efforts) < 1e-10


def test_generated_regrouping_equals_the_least_squares_regrouping(forms):
    """p_base from the generated function equals the numeric least-squares regrouping at the same
    values (another dimensioning, tilted gravity); the latter is also the fallback for structures
    whose regrouping is not monomial in the constants."""
    from pkm_dynamics.artifact.base_parameters import base_parameter_values

    m3 = forms[3]
    info = m3.info
    if not info["base_parameters"]["function"]:
        pytest.skip("this structure has no generated regrouping function")
    fitted = {**info, "base_parameters": {**info["base_parameters"], "function": None}}
    consts = {c: v * 1.04 for c, v in m3.definition.constants.items()}
    # (with gravity normal to a planar robot's plane more columns are dependent there, and least
    # squares picks a β valid for that gravity only: compare where the regrouping is unique)
    for model in (m3.with_values(gravity=TILTED), m3.with_values(constants=consts, gravity=TILTED)):
        gen = base_parameter_values(model._module, model.definition, model.values, info)
        lsq = base_parameter_values(model._module, model.definition, model.values, fitted)
        assert gen == model.base_parameters
        scale = max(abs(v) for v in gen.values())
        for name in gen:
            assert abs(gen[name] - lsq[name]) <= 1e-9 * scale, (name, gen[name], lsq[name])
