"""The two reference projections with full-frame legs (robot-definition.md ``coupling_euler``).

On two robots outside config/robots (4-RUU, 3T1R, fast; 6-RRRRRR, 3T3R, slow: its generation takes
minutes), at random IK-consistent states with a random gravity direction:
- ``constraint`` (6-row closure of the last frame in Euler-angle coordinates) and ``newton_euler``
  (recursive Newton–Euler over the whole chain, the coupling wrench through the cut frame) give the
  same actuator efforts as the main model and as each other (≤ 1e-9 relative);
- each of the three agrees with the independent Pinocchio reference (test/pkm_reference: its own
  frame IK and RNEA of the whole leg chain), which also supplies the methods' chain joints;
- with the inertia of the links beyond Job 2018's restriction perturbed in a method's values only,
  the reference disagrees far beyond the tolerance (the comparison can fail);
- the constraint method's M_z z̈ + c_z + g_z reproduces its τ_z with M_z symmetric.
Generation times and operation counts are printed (run with ``-s``).
"""

import math
import time
import warnings

import numpy as np
import pytest

from pkm_dynamics import load_model
from pkm_dynamics.definition.load import load_definition
from pkm_dynamics.definition.parameters import parameter_names, parameter_values, parameter_vector
from pkm_dynamics.generator import methods
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_reference.states import random_gravity, random_state
from test_full_frame import EXTRA_LINKS, HEXAPOD, SCHOENFLIES, _perturbed_links

RTOL = 1e-9
N_STATES = 6


def rel_err(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def generated_robot(path, n_states, gravity_seed, state_seed):
    """Definition, main model (a random gravity direction) and (state args, reference outputs) at
    random states; each method generated once (times and op counts printed)."""
    d = load_definition(path)
    g = random_gravity(np.random.default_rng(gravity_seed))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # the NumPy fallback warning where the C evaluator lacks the robot
        model = load_model(str(path)).with_values(gravity=list(g))
    values = d.values(gravity=g)
    ref = ReferenceModel(d, values)
    rng = np.random.default_rng(state_seed)
    states = []
    for _ in range(n_states):
        s = random_state(values, d.platform_dof, rng)
        args = (s["position"], s["quaternion"], s["v"], s["w"], s["a"], s["dw"])
        states.append((args, ref.inverse_dynamics(*args)))
    for method, terms in (("constraint", True), ("newton_euler", False)):
        t0 = time.perf_counter()
        module = methods.load_method(d, method, terms=terms)
        counts = {k: v["weighted"] for k, v in module.operation_counts.items() if isinstance(v, dict)}
        print(f"\n{path.stem} {method}: generation {time.perf_counter() - t0:.1f} s, weighted ops {counts}")
    return d, model, states


@pytest.fixture(scope="module", params=[SCHOENFLIES, pytest.param(HEXAPOD, marks=pytest.mark.slow)],
                ids=lambda p: p.stem)
def robot(request):
    """Name, definition, main model, reference outputs at random states; each method generated."""
    return (request.param.stem, *generated_robot(request.param, N_STATES, 23, 7))


def method_efforts(d, values, method, args, reference, parameters=2, base_parameters=None):
    """τ_a of ``method`` at the state ``args``, the leg joints from the reference's IK."""
    return methods.evaluate_method(d, values, method, *args, leg_joint_positions=reference["leg_joint_positions"],
                                   terms=method == "constraint", parameters=parameters,
                                   base_parameters=base_parameters)


def agreement(d, model, states):
    """Max relative deviation of every pair of abdellatif, constraint, newton_euler and the reference
    over ``states`` ((args, reference outputs) pairs)."""
    worst = {}
    for args, reference in states:
        tau = {"abdellatif": model.inverse_dynamics(*args).actuator_efforts}
        for method in ("constraint", "newton_euler"):
            tau[method] = method_efforts(d, model.values, method, args, reference)
        pairs = [(a, b) for a in tau for b in tau if a < b] + [(a, "reference") for a in tau]
        tau["reference"] = reference["actuator_efforts"]
        for a, b in pairs:
            worst[a, b] = max(worst.get((a, b), 0.0), rel_err(tau[a], tau[b]))
    print(f"\n{d.name}: max relative deviations " + ", ".join(f"{a}/{b} {e:.1e}" for (a, b), e in worst.items()))
    return worst


def test_three_methods_agree_with_each_other_and_the_reference(robot):
    name, d, model, states = robot
    worst = agreement(d, model, states)
    assert len(worst) == 6 and all(e <= RTOL for e in worst.values()), worst


def test_the_reference_sees_each_methods_extra_links(robot):
    """The comparison can fail: the extra links' inertia perturbed in the method's values only."""
    name, d, model, states = robot
    perturbed = model.with_values(links=_perturbed_links(model.values, EXTRA_LINKS[name])).values
    for method in ("constraint", "newton_euler"):
        worst = max(rel_err(method_efforts(d, perturbed, method, args, reference), reference["actuator_efforts"])
                    for args, reference in states[:3])
        print(f"\n{name} {method}: extra links' inertia perturbed: deviation {worst:.2e}")
        assert worst > 1e3 * RTOL, (method, worst)


def constraint_terms_residual(d, model, states):
    """Max relative deviation of the constraint method's M_z z̈ + c_z + g_z from its τ_z over
    ``states``, asserting M_z symmetric positive definite at each."""
    module = methods.load_method(d, "constraint", terms=True)
    params = parameter_vector(parameter_names(d), parameter_values(d, model.values))
    n = d.dof
    worst = 0.0
    for args, reference in states:
        q = reference["leg_joint_positions"].tolist()
        x = methods.minimal_state(d, *args)
        extra = (methods.frame_inverses(d, module, x, q, params),) if d.full_frame else ()
        tau = np.array(module.tau(math.sin, math.cos, math.sqrt, x, q, params, *extra), float)
        out = np.array(module.dynamics_terms(math.sin, math.cos, math.sqrt, x, q, params, *extra), float)
        mass, cor, grav = out[:n * n].reshape(n, n), out[n * n:n * n + n], out[n * n + n:]
        assert np.allclose(mass, mass.T, rtol=1e-12, atol=1e-12 * np.abs(mass).max())
        assert np.all(np.linalg.eigvalsh(mass) > 0)
        worst = max(worst, rel_err(mass @ np.array(x[2 * n:]) + cor + grav, tau))
    print(f"\n{d.name} constraint M_z z̈ + c_z + g_z vs τ_z: max rel err {worst:.2e}")
    return worst


def test_constraint_dynamics_terms(robot):
    """M_z z̈ + c_z + g_z = τ_z (eq. 3.25–3.29 with the full-frame closure), M_z symmetric."""
    name, d, model, states = robot
    worst = constraint_terms_residual(d, model, states)
    assert worst <= 1e-10, worst


def test_full_frame_methods_need_all_chain_joints():
    d = load_definition(SCHOENFLIES)
    with pytest.raises(ValueError, match=r"RUU4_schoenflies: full-frame legs need all 5 chain joints"):
        methods.evaluate_method(d, d.values(), "newton_euler", d.values().home_position, [0, 0, 0, 1],
                                leg_joint_positions=np.zeros((4, 4)))
