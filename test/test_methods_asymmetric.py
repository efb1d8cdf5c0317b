"""The two reference projections on asymmetric PKMs (a leg's own ``chain``, ``coupling_joint``, ``links``).

On the robots of test/robots/asymmetric (outside config/robots: an RRR, a PRR and an RPR leg, 2T1R,
fast; three UPS and three RUS legs, 3T3R, slow), at random IK-consistent states with a random
gravity direction, the leg joints from the independent Pinocchio reference's own IK:
- ``constraint`` (implicit constraints, Euler-angle coordinates) and ``newton_euler`` (recursive
  Newton–Euler on the cut tree) give the same actuator efforts as the main (abdellatif) model and
  as each other, and each agrees with the Pinocchio reference (RNEA on each leg's own MDH rows and
  links), ≤ 1e-9 relative;
- with the inertia of one link of one leg perturbed in a method's values only, the reference
  disagrees far beyond the tolerance, for every leg (so each leg's own links reach each method);
- the constraint method's M_z z̈ + c_z + g_z reproduces its τ_z, M_z symmetric positive definite;
- a leg with its own links on the shared chain and one with the shared links on its own chain
  agree with the reference too;
- DynPar 1 gives the DynPar 2 efforts (the legs' own links rewritten in mass, CoM, inertia about
  the CoM); DynPar 3 (base parameters) the reference's (slow);
- asymmetric full-frame legs with a passive leg: test_asymmetric_frame.py (slow).
Generation times and operation counts are printed (run with ``-s``).
"""

import copy
import warnings

import numpy as np
import pytest
import yaml

from pkm_dynamics import load_model
from pkm_dynamics.definition.load import load_definition_text
from pkm_dynamics.generator import methods
from pkm_reference.pinocchio_reference import ReferenceModel
from pkm_reference.states import random_gravity, random_state
from test_asymmetric import HEXAPOD, PLANAR, _perturbed_leg_link
from test_full_frame import _perturbed_links
from test_methods_full_frame import (RTOL, agreement, constraint_terms_residual, generated_robot, method_efforts,
                                     rel_err)

METHODS = ("constraint", "newton_euler")


@pytest.fixture(scope="module")
def planar():
    return generated_robot(PLANAR, 8, 31, 32)


def test_three_methods_agree_with_each_other_and_the_reference(planar):
    d, model, states = planar
    assert d.asymmetric and d.leg_structure_groups() == (0, 1, 2)
    worst = agreement(d, model, states)
    assert len(worst) == 6 and all(e <= RTOL for e in worst.values()), worst


def _one_leg_perturbed(model, leg):
    """The model's values with the inertia of link 2 of leg ``leg`` (0-based) perturbed: its own
    link, or the shared one for a leg without own links."""
    if model.values.legs[leg].links is not None:
        return _perturbed_leg_link(model.values, leg, 1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # the NumPy fallback warning of the new values' model
        return model.with_values(links=_perturbed_links(model.values, [1])).values


def test_the_reference_sees_each_legs_links_in_each_method(planar):
    """The comparison can fail: one link's inertia of one leg perturbed in the method's values only."""
    d, model, states = planar
    assert [leg.links is None for leg in model.values.legs] == [True, False, False]
    for leg in range(len(d.legs)):
        perturbed = _one_leg_perturbed(model, leg)
        for method in METHODS:
            worst = max(rel_err(method_efforts(d, perturbed, method, args, reference), reference["actuator_efforts"])
                        for args, reference in states[:3])
            print(f"\n{d.name} {method}: leg {leg + 1}'s link 2 inertia perturbed: deviation {worst:.2e}")
            assert worst > 1e3 * RTOL, (leg, method, worst)


def test_constraint_dynamics_terms(planar):
    """M_z z̈ + c_z + g_z = τ_z (eq. 3.25–3.29 with each leg's own model), M_z symmetric positive definite."""
    d, model, states = planar
    worst = constraint_terms_residual(d, model, states)
    assert worst <= 1e-10, worst


def test_dynpar_1_gives_the_dynpar_2_efforts(planar):
    d, model, states = planar
    for method in METHODS:
        worst = max(rel_err(method_efforts(d, model.values, method, args, reference, parameters=1),
                            method_efforts(d, model.values, method, args, reference)) for args, reference in states[:3])
        assert worst <= RTOL, (method, worst)


def test_own_links_on_the_shared_chain_and_shared_links_on_an_own_chain():
    """The other two sources of a leg's values: leg 1 (the shared RRR chain) with its own links, leg 3
    (its own RPR chain) with the shared links; each method against the reference (no main model)."""
    data = yaml.safe_load(PLANAR.read_text())
    data["legs"][0]["links"] = copy.deepcopy(data["legs"][1]["links"])
    del data["legs"][2]["links"]
    d = load_definition_text(yaml.safe_dump(data, sort_keys=False), "robots/asym_sources.yaml")
    assert [(leg.chain is None, leg.links is None) for leg in d.legs] == [(True, False), (False, False), (False, True)]
    values = d.values(gravity=random_gravity(np.random.default_rng(51)))
    ref = ReferenceModel(d, values)
    rng = np.random.default_rng(52)
    states = []
    for _ in range(3):
        st = random_state(values, d.platform_dof, rng)
        args = (st["position"], st["quaternion"], st["v"], st["w"], st["a"], st["dw"])
        states.append((args, ref.inverse_dynamics(*args)))
    for method in METHODS:
        worst = max(rel_err(method_efforts(d, values, method, args, reference), reference["actuator_efforts"])
                    for args, reference in states)
        print(f"\n{d.name} {method} (own links on the shared chain, shared links on an own chain): {worst:.1e}")
        assert worst <= RTOL, (method, worst)


@pytest.mark.slow
def test_dynpar_3_against_the_reference(planar):
    """Base parameters over the shared and the legs' own link columns (the main model's DynPar 3)."""
    d, model, states = planar
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        base = load_model(str(PLANAR), parameters=3).with_values(gravity=list(model.values.gravity)).base_parameters
    for method in METHODS:
        worst = max(rel_err(method_efforts(d, model.values, method, args, reference, parameters=3,
                                           base_parameters=base), reference["actuator_efforts"])
                    for args, reference in states[:3])
        assert worst <= RTOL, (method, worst)


@pytest.mark.slow
def test_spatial_hexapod():
    """Three UPS and three RUS legs (3T3R), two leg structures sharing their generic legs: the three
    methods and the reference agree, and the reference sees a RUS leg's own link in each method."""
    d, model, states = generated_robot(HEXAPOD, 4, 41, 42)
    assert d.leg_structure_groups() == (0, 1, 0, 1, 0, 1)
    worst = agreement(d, model, states)
    assert len(worst) == 6 and all(e <= RTOL for e in worst.values()), worst
    perturbed = _perturbed_leg_link(model.values, 3, 2)
    for method in METHODS:
        dev = max(rel_err(method_efforts(d, perturbed, method, args, reference), reference["actuator_efforts"])
                  for args, reference in states[:2])
        assert dev > 1e3 * RTOL, (method, dev)
