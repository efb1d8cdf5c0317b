"""The two reference projections against the main model.

- main model (Abdellatif, quasi-coordinates), ``constraint`` (ParaDyn, §3.2) and ``newton_euler``
  (OpenSYMORO, §3.1) give the same actuator efforts (≤ 1e-9 relative) on all five robots at random
  IK-consistent states with a random gravity direction (the same values for all three);
- the constraint method gives the same τ_a in every Euler convention on the 6UPS (states about a
  rotated home where no convention is singular); for rz-only and 3T0R robots the convention does
  not enter the generated code at all;
- the constraint method's explicit form M_z z̈ + c_z + g_z (eq. 3.25–3.29) reproduces its τ_z;
- the run-time conversion to Euler angles, rates and accelerations is checked on its own
  (round trip, finite differences);
- operation counts of each method's τ and Jacobian code and the generation times are printed
  (run with ``-s``) for the report.

Default run: every robot × method and three conventions on the 6UPS; the other nine conventions
are ``slow``.
"""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.generator import methods
from pkm_dynamics.definition.parameters import parameter_names, parameter_values, parameter_vector
from pkm_dynamics.core.rotations import EULER_CONVENTIONS, euler_to_matrix, skew
from pkm_dynamics.kinematics.trajectory import random_states

ROBOTS_DIR = Path(__file__).resolve().parent.parent / "config" / "robots"
ROBOTS = ["3RRR", "3RPR", "delta", "4PRRR", "6UPS"]
METHODS = ["constraint", "newton_euler"]
N_STATES = 12
RTOL = 1e-9
GENERATION_LIMIT = 30.0          # s per method and robot (measured: 1–12 s on a loaded machine)
FAST_CONVENTIONS = ["xyz"]   # the other eleven (a 6UPS constraint model each) run with the slow set


def rel_err(a, b, floor=1e-9):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), floor))


def _gravity(rng):
    g = rng.normal(size=3)
    return 9.81 * g / np.linalg.norm(g)


@pytest.fixture(scope="module")
def main_models():
    cache = {}

    def get(name):
        if name not in cache:
            cache[name] = load_model(ROBOTS_DIR / f"{name}.yaml")
        return cache[name]

    return get


def _compare(model, definition, states, method, euler=None):
    """Max relative error of ``method`` against the main model over ``states``."""
    worst = 0.0
    for k in range(len(states)):
        args = [x[k] for x in states.arrays()]
        ref = model.inverse_dynamics(*args)
        tau = methods.evaluate_method(definition, model.values, method, *args,
                                      leg_joint_positions=ref.leg_joint_positions, euler=euler)
        worst = max(worst, rel_err(tau, ref.actuator_efforts))
    return worst


# ----------------------------------------------------------------------------- all robots, all methods
@pytest.mark.parametrize("name", ROBOTS)
@pytest.mark.parametrize("method", METHODS)
def test_methods_agree_with_main_model(main_models, name, method):
    seed = ROBOTS.index(name) + 10 * METHODS.index(method)
    rng = np.random.default_rng(seed)
    model = main_models(name).with_values(gravity=list(_gravity(rng)))
    d = model.definition
    module = methods.load_method(d, method)
    counts = module.operation_counts
    states = random_states(d, model.values, n=N_STATES, rng=rng)
    err = _compare(model, d, states, method)
    print(f"\n{name:6s} {method:13s} max rel err {err:.2e}  ops tau {counts['tau']['weighted']:5d}  "
          f"J {counts['jacobian']['weighted']:5d}  generation {counts['seconds']:.1f} s")
    assert err <= RTOL, (name, method, err)
    assert counts["seconds"] < GENERATION_LIMIT, counts["seconds"]


@pytest.mark.slow
def test_operation_count_table(main_models):
    """Print robot × method op counts (τ and J) beside the main model's, for the report."""
    lines = ["", f"{'robot':6s} | {'main tau':>8s} {'main J':>6s} | {'constr tau':>10s} {'constr J':>8s} | "
                 f"{'NE tau':>6s} {'NE J':>5s} | {'constr M,c,g':>12s} | gen s (constr incl. M,c,g; NE)"]
    for name in ROBOTS:
        model = main_models(name)
        oc = model.info.get("operation_counts", {})
        c = methods.load_method(model.definition, "constraint", terms=True).operation_counts
        ne = methods.load_method(model.definition, "newton_euler").operation_counts
        lines.append(f"{name:6s} | {oc.get('platform_wrench', '?'):>8} {oc.get('inverse_jacobian', '?'):>6} | "
                     f"{c['tau']['weighted']:10d} {c['jacobian']['weighted']:8d} | "
                     f"{ne['tau']['weighted']:6d} {ne['jacobian']['weighted']:5d} | "
                     f"{c['dynamics_terms']['weighted']:12d} | "
                     f"{c['seconds']:.1f}, {ne['seconds']:.1f}")
        for counts in (c, ne):
            assert counts["tau"]["weighted"] > 0 and counts["jacobian"]["weighted"] > 0
    print("\n".join(lines))


@pytest.mark.parametrize("name", ROBOTS)
def test_constraint_dynamics_terms(main_models, name):
    """ParaDyn's explicit form (3.25–3.29): M_z z̈ + c_z + g_z = τ_z, M_z symmetric."""
    rng = np.random.default_rng(50 + ROBOTS.index(name))
    model = main_models(name).with_values(gravity=list(_gravity(rng)))
    d = model.definition
    module = methods.load_method(d, "constraint", terms=True)
    params = parameter_vector(parameter_names(d), parameter_values(d, model.values))
    n = d.dof
    states = random_states(d, model.values, n=N_STATES, rng=rng)
    worst = 0.0
    for k in range(len(states)):
        args = [x[k] for x in states.arrays()]
        q = model.inverse_dynamics(*args).leg_joint_positions.tolist()
        x = methods.minimal_state(d, *args)
        tau = module.tau(math.sin, math.cos, math.sqrt, x, q, params)
        out = np.array(module.dynamics_terms(math.sin, math.cos, math.sqrt, x, q, params), float)
        mass, cor, grav = out[:n * n].reshape(n, n), out[n * n:n * n + n], out[n * n + n:]
        assert np.allclose(mass, mass.T, rtol=1e-12, atol=1e-12 * np.abs(mass).max())
        worst = max(worst, rel_err(mass @ np.array(x[2 * n:]) + cor + grav, tau))
    print(f"\n{name:6s} constraint M_z z̈ + c_z + g_z vs τ_z: max rel err {worst:.2e}  "
          f"ops {module.operation_counts['dynamics_terms']['weighted']}")
    assert worst <= 1e-10, worst


# ----------------------------------------------------------------------------- Euler conventions
def _rotated_home_states(model, n, seed):
    """States about home rotated by 0.3 rad about (1, 1, 1)/√3: no convention is singular there."""
    k = skew(np.ones(3) / math.sqrt(3))
    r0 = np.eye(3) + math.sin(0.3) * k + (1 - math.cos(0.3)) * k @ k
    values = dataclasses.replace(model.values, home_rotation=r0 @ model.values.home_rotation)
    return random_states(model.definition, values, n=n, rng=seed, rot_scale=0.05)


def _check_convention(main_models, conv):
    rng = np.random.default_rng(100 + EULER_CONVENTIONS.index(conv))
    model = main_models("6UPS").with_values(gravity=list(_gravity(rng)))
    d = model.definition
    states = _rotated_home_states(model, 10, rng)
    for k in range(len(states)):   # regular for this convention: middle angle away from its singularity
        b = methods.matrix_to_euler(states.rotation[k], conv)[1]
        assert (abs(math.cos(b)) > 0.1) if conv[0] != conv[2] else (abs(math.sin(b)) > 0.1), (conv, b)
    err = _compare(model, d, states, "constraint", euler=conv)
    counts = methods.load_method(d, "constraint", conv).operation_counts
    print(f"\n6UPS constraint {conv}: max rel err {err:.2e}  ops tau {counts['tau']['weighted']}  "
          f"J {counts['jacobian']['weighted']}  generation {counts['seconds']:.1f} s")
    assert err <= RTOL, (conv, err)


@pytest.mark.parametrize("conv", FAST_CONVENTIONS)
def test_constraint_conventions_6ups(main_models, conv):
    _check_convention(main_models, conv)


@pytest.mark.slow
@pytest.mark.parametrize("conv", [c for c in EULER_CONVENTIONS if c not in FAST_CONVENTIONS])
def test_constraint_conventions_6ups_all(main_models, conv):
    _check_convention(main_models, conv)


@pytest.mark.parametrize("name", ["3RRR", "4PRRR", "delta"])
def test_reduced_dof_conventions_reduce_trivially(name):
    """rz-only robots: z holds the one angle of Rz; 3T0R: none. The convention does not enter."""
    d = load_definition(ROBOTS_DIR / f"{name}.yaml")
    ref = methods.load_method(d, "constraint").source          # the definition's xyz (cached)
    assert methods.load_method(d, "constraint", "zxz").source == ref


# ----------------------------------------------------------------------------- run-time conversion
@pytest.mark.parametrize("conv", EULER_CONVENTIONS)
def test_euler_round_trip_and_rates(conv):
    rng = np.random.default_rng(EULER_CONVENTIONS.index(conv))
    for _ in range(20):
        phi = rng.uniform(-1.2, 1.2, 3)
        if conv[0] == conv[2]:
            phi[1] = rng.uniform(0.3, 2.8)
        r = euler_to_matrix(phi, conv)
        back = methods.matrix_to_euler(r, conv)
        assert np.allclose(euler_to_matrix(back, conv), r, atol=1e-13)
        # ω = T φ̇ against a central difference of R; ω̇ = T φ̈ + Ṫ φ̇ against a difference of ω(t)
        phid, phidd = rng.normal(size=3), rng.normal(size=3)
        t = methods.euler_rate_matrix(phi, conv)
        h = 1e-6
        rdot = (euler_to_matrix(phi + h * phid, conv) - euler_to_matrix(phi - h * phid, conv)) / (2 * h)
        w_fd = rdot @ r.T
        assert np.allclose(skew(t @ phid), w_fd, atol=1e-8)

        def omega(s):
            return methods.euler_rate_matrix(phi + phid * s + 0.5 * phidd * s * s, conv) @ (phid + phidd * s)

        dw_fd = (omega(h) - omega(-h)) / (2 * h)
        quat = _quat(r)
        x = methods.minimal_state(_fake_definition(conv), [0, 0, 0], quat, [0, 0, 0], t @ phid, [0, 0, 0], dw_fd,
                                  euler=conv)
        assert np.allclose(euler_to_matrix(x[3:6], conv), r, atol=1e-12)
        assert np.allclose(x[9:12], phid, atol=1e-9)
        assert np.allclose(x[15:18], phidd, atol=1e-6)


def _quat(r):
    from pkm_dynamics.core.rotations import matrix_to_quaternion

    return matrix_to_quaternion(r)


@dataclasses.dataclass
class _FakeDefinition:
    euler: str
    platform_dof: tuple = ("x", "y", "z", "rx", "ry", "rz")


def _fake_definition(conv):
    return _FakeDefinition(conv)
