"""The per-leg pieces of the exported C project: where the legs' chain values, links and joint
limits live in ``pkm_<name>_values`` and how they go into P and G.

A symmetric PKM has one chain, one set of links and one set of limits, shared by every leg
(``v->chain``, ``v->links[k]``, ``v->joint_limits[k]``). An asymmetric PKM (a leg's own chain,
coupling_joint or links) lists in ``v->chain`` the shared chain's expression entries (if a leg
uses it), then each leg's own (PKM_<NAME>_CHAIN_NAMES: the parameter names ``c3_d_leg2``); in
``v->links`` the shared links (if a leg uses them), then each leg's own
(PKM_<NAME>_LINK_NAMES: the body suffixes ``2``, ``1_leg2``, the regressor's order); and in
``v->joint_limits[i][k]`` the limits of leg i's joint k. Its G is the C evaluator's: one view per
leg (artifact/c/pkm_asym.c, artifact/c_kernel.py), each with the leg's own MDH rows and limits.
"""

import math

from pkm_dynamics.definition.parameters import link_suffixes
from pkm_dynamics.definition.robot import MDH_KEYS
from pkm_dynamics.export.c_expr import c_number
from pkm_dynamics.kinematics.ik import universal_pairs


def chain_entries(d):
    """(name, leg or None, row, key) of every MDH entry that is an expression of constants, in the
    order of ``v->chain``: the shared chain's (if a leg uses it), then each leg's own."""
    out = [(f"c{r + 1}_{k}", None, r, k) for r, k in d.chain_value_entries()] if d.uses_shared_chain else []
    for i in range(len(d.legs)):
        out += [(f"c{r + 1}_{k}_leg{i + 1}", i, r, k) for r, k in d.leg_chain_value_entries(i)]
    return out


def link_bodies(d):
    """(body suffix, Body) of every link parameter set in the order of ``v->links``."""
    bodies = list(d.links) if d.uses_shared_links else []
    for leg in d.legs:
        bodies += list(leg.links or ())
    return list(zip(link_suffixes(d), bodies))


def header_macros(d, p):
    """The extra macros of an asymmetric PKM's header: the number and names of its link sets."""
    if not d.asymmetric:
        return []
    names = "{" + ", ".join(f'"{s}"' for s, _ in link_bodies(d)) + "}"
    return [(f"{p}_N_LINKS", str(len(link_bodies(d)))), (f"{p}_LINK_NAMES", names)]


def header_fields(d):
    """The ``links`` and ``joint_limits`` fields of ``pkm_<name>_values``."""
    if not d.asymmetric:
        return ("    pkm_X_body links[PKM_X_N_LEG_JOINTS]; /* body k in MDH frame k, shared by every leg */",
                "    double joint_limits[PKM_X_N_LEG_JOINTS][2];   /* [lo, hi] rad or m per leg joint, "
                "+-HUGE_VAL: none */")
    return ("    pkm_X_body links[PKM_X_N_LINKS];      /* the link sets PKM_X_LINK_NAMES: body k of a set in MDH\n"
            "                                             frame k */",
            "    double joint_limits[PKM_X_N_LEGS][PKM_X_N_LEG_JOINTS][2];   /* [lo, hi] rad or m of leg i's joint k,\n"
            "                                                                +-HUGE_VAL: none */")


def link_count(d):
    return "PKM_X_N_LINKS" if d.asymmetric else "PKM_X_N_LEG_JOINTS"


def _pairs_flags(rows, target):
    pairs = universal_pairs([dict(r) for r in rows])
    return [f"    {target}{k}] = {1.0 if k in pairs else 0.0};" for k in range(len(rows))]


def pack_views(src):
    """values_update's G of an asymmetric PKM after the legs' frames (written in view 0): those
    frames into every view, then per view the leg's MDH rows (expression entries from v->chain),
    universal-pair flags and number. The pairs are found at export time from the default values,
    as for a symmetric PKM (c_project._pack_chain)."""
    d, n_t = src.definition, src.definition.n_leg_joints
    where = {(leg, r, k): f"v->chain[{j}]" for j, (_, leg, r, k) in enumerate(chain_entries(d))}
    lines = ["    for (i = 1; i < NLEGS; i++) memcpy(G + i * G_STRIDE, G, sizeof(double) * G_CHAIN);"]
    for i in range(len(d.legs)):
        own = None if d.legs[i].chain is None else i
        rows = src.values.leg_chain(i)[:n_t]
        view = f"G[{i} * G_STRIDE + "
        lines += [f"    {view}G_CHAIN + {6 * r + c}] = {where.get((own, r, key)) or c_number(rows[r][key])};"
                  for r in range(n_t) for c, key in enumerate(MDH_KEYS)]
        lines += _pairs_flags(rows, view + "G_UPAIR + ")
        lines.append(f"    {view}G_LEG] = {float(i)};")
    return "\n".join(lines)


def pack_limits(d):
    """values_update's joint limits into G (each a checked [lo, hi])."""
    if not d.asymmetric:
        return ("    for (k = 0; k < NT; k++) {\n"
                "        if (!(v->joint_limits[k][0] <= v->joint_limits[k][1])) return PKM_X_INVALID_VALUES;\n"
                "        G[G_LIMITS + 2 * k] = v->joint_limits[k][0]; "
                "G[G_LIMITS + 2 * k + 1] = v->joint_limits[k][1];\n"
                "    }")
    return ("    for (i = 0; i < NLEGS; i++)\n"
            "        for (k = 0; k < NT; k++) {\n"
            "            const double *lim = v->joint_limits[i][k];\n"
            "            if (!(lim[0] <= lim[1])) return PKM_X_INVALID_VALUES;\n"
            "            G[i * G_STRIDE + G_LIMITS + 2 * k] = lim[0];\n"
            "            G[i * G_STRIDE + G_LIMITS + 2 * k + 1] = lim[1];\n"
            "        }")


def home_solution(d):
    """workspace_init's copy of the home solution out of G (leg i's in its view for an asymmetric PKM)."""
    if not d.asymmetric:
        return "    memcpy(ws->q_home, v->packed_geometry + G_HOME, sizeof ws->q_home);"
    return ("    {\n        int i;\n        for (i = 0; i < NLEGS; i++)\n"
            "            memcpy(ws->q_home + i * NT, v->packed_geometry + i * G_STRIDE + G_HOME + i * NT,\n"
            "                   sizeof(double) * NT);\n    }")


def evaluate_limits(d, e):
    """pkm_X_evaluate_definition's joint limits from their expressions."""
    if not d.asymmetric:
        return [f"    v->joint_limits[{i}][{k}] = {e(x)};" for i, j in enumerate(d.chain[:d.n_leg_joints])
                if j.limits is not None for k, x in enumerate(j.limits)]
    return [f"    v->joint_limits[{i}][{r}][{k}] = {e(x)};" for i in range(len(d.legs))
            for r, j in enumerate(d.leg_chain(i)[:d.n_leg_joints]) if j.limits is not None
            for k, x in enumerate(j.limits)]


def limit_number(x):
    """A limit (or any G entry) as a C literal: ±HUGE_VAL for ±inf."""
    return c_number(x) if math.isfinite(x) else ("HUGE_VAL" if x > 0 else "-HUGE_VAL")


def limit_defaults(d, v):
    """The initializer of ``joint_limits`` (±HUGE_VAL where a joint has none)."""
    n_t = d.n_leg_joints

    def legs_limits(lims):
        lims = list(lims or ())[:n_t] + [None] * n_t
        return "{" + ", ".join("{" + ", ".join(limit_number(x) for x in (lim or (-math.inf, math.inf))) + "}"
                               for lim in lims[:n_t]) + "}"

    if not d.asymmetric:
        return legs_limits(v.limits)
    return "{" + ", ".join(legs_limits(v.leg_limits(i)) for i in range(len(d.legs))) + "}"
