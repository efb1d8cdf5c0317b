"""The dynamics parameter forms of Job 2018 (§5.4): DynPar 1 (mass, CoM, inertia about the CoM)
in terms of which the generated DynPar 2 model (mass, first moment, inertia about the body frame)
is rewritten."""

import sympy as sp

from pkm_dynamics.definition.parameters import body_names, link_suffixes


def dynpar1_substitution(definition):
    """DynPar 2 symbols as expressions of DynPar 1 symbols (first moment m·r_S, Steiner)."""
    subs = {}
    for sfx in link_suffixes(definition) + ["P"]:
        subs.update(dynpar1_body_substitution(sp.symbols(body_names(sfx)), sp.symbols(body_names(sfx, 1))))
    return subs


def dynpar1_body_substitution(two, one):
    """{DynPar 2 symbol: expression of the DynPar 1 symbols} of one body (10 symbols each, BODY_PARAMS
    order; the mass is the same symbol in both forms and is not substituted)."""
    m, cx, cy, cz, ixx, iyy, izz, ixy, ixz, iyz = one
    exprs = [m, m * cx, m * cy, m * cz, ixx + m * (cy * cy + cz * cz), iyy + m * (cx * cx + cz * cz),
             izz + m * (cx * cx + cy * cy), ixy - m * cx * cy, ixz - m * cx * cz, iyz - m * cy * cz]
    return dict(zip(two[1:], exprs[1:]))
