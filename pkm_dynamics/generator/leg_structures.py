"""The leg structures of an asymmetric PKM in the generator (robot-definition.md, "Per-leg structure").

Legs with equal chain structure, coupling joint and parameter sources share one generated leg
model (``RobotDefinition.leg_structure_groups``). A structure whose legs carry their own chain
values or links reads them after the leg's LEG_BLOCK through generic symbols (``m1_leg_s2``: link
1 of structure 2), as the leg block's own numbers are read through ``RA_00``, ``pK_x``, ``gA_x``;
a symmetric robot has one structure without such symbols.
"""

import sympy as sp

from pkm_dynamics.definition.parameters import body_names, leg_link_suffixes, own_leg_names
from pkm_dynamics.generator.leg_model import build_leg_model
from pkm_dynamics.generator.parameter_forms import dynpar1_body_substitution
from pkm_dynamics.generator.sympy_expressions import expression_to_sympy


def leg_link_names(definition, i, generic=False):
    """DynPar 2 names of leg ``i``'s links 1 .. n in body order (``generic``: the structure's generic
    names of its own links, e.g. ``m1_leg``; shared links keep ``m1``)."""
    out = []
    for sfx in leg_link_suffixes(definition, i):
        out += body_names(sfx.rsplit("_leg", 1)[0] + "_leg" if generic and "_leg" in sfx else sfx)
    return out


def own_dynpar1_substitution(own2, own1):
    """DynPar 2 symbols of the legs' own links as expressions of their DynPar 1 symbols (per structure)."""
    subs = {}
    for two, one in zip(own2, own1):
        for k in range(1, 1 + sum(1 for n in two if n.startswith("m") and n[1:2].isdigit())):
            sfx = f"{k}_leg"
            subs.update(dynpar1_body_substitution([two[n] for n in body_names(sfx)],
                                                  [one[n] for n in body_names(sfx, 1)]))
    return subs


def own_generic_symbols(definition, i, group, form=2):
    """{generic name: symbol} of the own parameters of leg ``i``'s structure ``group`` (chain entries
    ``c2_d_leg``, links ``m1_leg``), in the order of :func:`own_leg_names`; the symbol names carry the
    structure (``c2_d_leg_s2``), as each structure has its own layout after the LEG_BLOCK."""
    names = own_leg_names(definition, i, form)
    generic = [n.rsplit("_leg", 1)[0] + "_leg" for n in names]
    return {g: sp.Symbol(f"{g}_s{group + 1}") for g in generic}


def leg_rows(definition, i, shared, own, count=None):
    """MDH rows 1 .. ``count`` (default: the coupling joint) of leg ``i``'s chain as dicts of SymPy
    numbers/symbols plus 'type': its own chain's expressions from ``own`` (generic names
    ``c2_d_leg``), a shared chain's from ``shared``."""
    rows = []
    chain = definition.leg_chain(i)
    for r, j in enumerate(chain[:definition.leg_coupling_joint(i) if count is None else count]):
        row = {"type": j.type}
        for k, e in j.mdh.items():
            if e.is_literal:
                row[k] = expression_to_sympy(e, {})
            else:
                row[k] = own[f"c{r + 1}_{k}_leg"] if definition.legs[i].chain is not None else shared[f"c{r + 1}_{k}"]
        rows.append(row)
    return rows


def leg_symbol(definition, i, shared, generic_leg, own):
    """name -> symbol of leg ``i``'s structure for build_leg_model: the leg block's generic names
    (``gA_x``, ``RA_00``, ``pK_x``) from ``generic_leg``, its own links' from ``own``
    (``m1_leg``), shared links' from ``shared``."""

    def symbol(name):
        if name.startswith(("gA_", "RA_", "pK_")):
            return generic_leg[name]
        return own.get(f"{name}_leg", shared.get(name)) if definition.legs[i].links is not None else shared[name]

    return symbol


def group_leg_model(definition, i, shared, generic_leg, own):
    """The leg model (build_leg_model) of leg ``i``'s structure: rows 1 .. its coupling joint, the
    values of its own chain and links read from its block (``own``), the others shared."""
    return build_leg_model(leg_rows(definition, i, shared, own), definition.leg_coupling_joint(i) - 1,
                           leg_symbol(definition, i, shared, generic_leg, own))
