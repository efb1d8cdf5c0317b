"""The dynamics parameter forms of Job 2018 (§5.4): DynPar 1 (mass, CoM, inertia about the CoM)
in terms of which the generated DynPar 2 model (mass, first moment, inertia about the body frame)
is rewritten."""

import sympy as sp

from pkm_dynamics.definition.parameters import body_names, link_suffixes


def dynpar1_substitution(definition):
    """DynPar 2 symbols as expressions of DynPar 1 symbols (first moment m·r_S, Steiner)."""
    subs = {}
    for sfx in link_suffixes(definition) + ["P"]:
        m, cx, cy, cz, ixx, iyy, izz, ixy, ixz, iyz = sp.symbols(body_names(sfx, 1))
        two = dict(zip(body_names(sfx), [
            m, m * cx, m * cy, m * cz, ixx + m * (cy * cy + cz * cz), iyy + m * (cx * cx + cz * cz),
            izz + m * (cx * cx + cy * cy), ixy - m * cx * cy, ixz - m * cx * cz, iyz - m * cy * cz]))
        subs.update({sp.Symbol(k): v for k, v in two.items() if k != f"m{sfx}"})
    return subs
