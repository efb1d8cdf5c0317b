"""The flat run-time parameter vector of a generated model (no SymPy here).

A generated model takes every *value* of a definition as an input (robot-definition.md,
"Structure and values"). This module fixes their names and order, shared by the generator (which
makes one symbol per name) and the runtime (which fills in the numbers):

- ``c<row>_<key>``: MDH entries that are expressions of constants (row 1-based),
- per link body k (DynPar 2, about the body frame origin): ``m<k> mx<k> my<k> mz<k>``,
  ``Ixx<k> Iyy<k> Izz<k> Ixy<k> Ixz<k> Iyz<k>``; the same with suffix ``P`` for the platform,
- ``g_x g_y g_z``: gravity in frame 0,
- per leg i (a contiguous block of ``LEG_BLOCK`` numbers, so one generated leg function serves
  every leg through an offset): ``RA<i>_<r><c>`` base rotation, ``pK<i>_<x>`` coupling point in
  frame P, ``gA<i>_<x>`` gravity in the leg base frame (precomputed once per value set),
- asymmetric PKMs: a leg i with its own ``chain`` or ``links`` continues its block with
  ``c<row>_<key>_leg<i>`` (its own chain's expressions) and the body names of its own links with
  suffix ``<k>_leg<i>`` (``m3_leg2``, ``Ixx3_leg2``: leg 2's link 3); the shared chain entries and
  links are listed only when some leg uses them, so a symmetric robot's names are unchanged.
"""

import numpy as np

from pkm_dynamics.definition.robot import BodyValues

BODY_PARAMS = ("m", "mx", "my", "mz", "Ixx", "Iyy", "Izz", "Ixy", "Ixz", "Iyz")
# DynPar 1: mass, CoM r_S, inertia about the CoM (used with ``form=1``)
BODY_PARAMS_1 = ("m", "rSx", "rSy", "rSz", "ISxx", "ISyy", "ISzz", "ISxy", "ISxz", "ISyz")
AXES = ("x", "y", "z")
LEG_BLOCK = 15


def body_names(suffix, form=2):
    return [f"{p}{suffix}" for p in (BODY_PARAMS_1 if form == 1 else BODY_PARAMS)]


def leg_names(i):
    return ([f"RA{i}_{r}{c}" for r in range(3) for c in range(3)]
            + [f"pK{i}_{a}" for a in AXES] + [f"gA{i}_{a}" for a in AXES])


def parameter_names(definition, form=2):
    names = _shared_chain_names(definition)
    for k in _shared_link_suffixes(definition):
        names += body_names(k, form)
    names += body_names("P", form) + [f"g_{a}" for a in AXES]
    for i in range(1, len(definition.legs) + 1):
        names += leg_names(i) + own_leg_names(definition, i - 1, form)
    return names


def _shared_chain_names(definition):
    return [f"c{i + 1}_{k}" for i, k in definition.chain_value_entries()] if definition.uses_shared_chain else []


def _shared_link_suffixes(definition):
    return [str(k) for k in range(1, definition.n_leg_joints + 1)] if definition.uses_shared_links else []


def own_leg_names(definition, leg_index, form=2):
    """The names that follow leg ``leg_index`` (0-based)'s LEG_BLOCK: its own chain entries and links."""
    i = leg_index + 1
    names = [f"c{r + 1}_{k}_leg{i}" for r, k in definition.leg_chain_value_entries(leg_index)]
    for k in own_link_suffixes(definition, leg_index):
        names += body_names(k, form)
    return names


def own_link_suffixes(definition, leg_index):
    """Body suffixes ``<k>_leg<i>`` of leg ``leg_index``'s own links ([] when it uses the shared ones)."""
    own = definition.legs[leg_index].links
    return [] if own is None else [f"{k}_leg{leg_index + 1}" for k in range(1, len(own) + 1)]


def leg_link_suffixes(definition, leg_index):
    """Body suffixes of the links of leg ``leg_index``: its own or the shared ones."""
    return own_link_suffixes(definition, leg_index) or [str(k) for k in range(1, definition.n_leg_joints + 1)]


def link_suffixes(definition):
    """Body suffixes of every link parameter set: the shared links (if used), then each leg's own."""
    out = _shared_link_suffixes(definition)
    for i in range(len(definition.legs)):
        out += own_link_suffixes(definition, i)
    return out


def leg_function_suffix(group):
    """Name suffix of the generated functions of leg structure ``group`` (0-based): none for the first,
    a symmetric robot's only one (``leg_ik``, ``_leg_wrench``), ``_s<k>`` for the k-th."""
    return "" if group == 0 else f"_s{group + 1}"


def leg_offset(definition, leg_index):
    """Index in the parameter vector of leg ``leg_index`` (0-based)'s block."""
    if not definition.asymmetric:
        return len(parameter_names(definition)) - LEG_BLOCK * (len(definition.legs) - leg_index)
    after = sum(LEG_BLOCK + len(own_leg_names(definition, i)) for i in range(leg_index, len(definition.legs)))
    return len(parameter_names(definition)) - after


def body_dynpar2(body):
    """DynPar 2 numbers of a BodyValues: mass, first moment, inertia about the frame origin."""
    h = body.first_moment()
    i = body.inertia_about_origin()
    return [body.mass, h[0], h[1], h[2], i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]


def body_dynpar1(body):
    c, i = body.com, body.inertia
    return [body.mass, c[0], c[1], c[2], i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]


def parameter_values(definition, values, form=2):
    """Name -> float for every parameter of ``definition`` evaluated at ``values``.

    Both DynPar 1 and DynPar 2 names are filled in; a model picks the ones of its layout.
    """
    shared = definition.uses_shared_chain
    numbers = [float(values.chain[i][k]) for i, k in definition.chain_value_entries()] if shared else []
    for body in values.links if definition.uses_shared_links else ():
        numbers += _body_numbers(body)
    numbers += _body_numbers(values.platform)
    numbers += [float(g) for g in values.gravity]
    for i, leg in enumerate(values.legs):
        g_leg = leg.base_rotation.T @ values.gravity
        numbers += [float(v) for v in (*leg.base_rotation.ravel(), *leg.coupling, *g_leg)]
        numbers += [float(leg.chain[r][k]) for r, k in definition.leg_chain_value_entries(i)]
        for body in leg.links or ():
            numbers += _body_numbers(body)
    return dict(zip(_value_names(definition, len(values.links)), numbers))


def _value_names(definition, n_links):
    """The names of :func:`parameter_values`, in the order of its numbers (DynPar 1 after 2 per body:
    ``m<k>`` is in both with the same number). Kept on the definition (they are its structure)."""
    key = ("parameter_value_names", n_links)
    memo = definition.derived_cache()
    names = memo.get(key)
    if names is None:
        names = _shared_chain_names(definition)
        for k in [*(range(1, n_links + 1) if definition.uses_shared_links else ()), "P"]:
            names += body_names(k) + body_names(k, 1)
        names += [f"g_{a}" for a in AXES]
        for i in range(1, len(definition.legs) + 1):
            names += leg_names(i) + [f"c{r + 1}_{k}_leg{i}" for r, k in definition.leg_chain_value_entries(i - 1)]
            for k in own_link_suffixes(definition, i - 1):
                names += body_names(k) + body_names(k, 1)
        names = memo[key] = tuple(names)
    return names


def _body_numbers(body):
    """DynPar 2 then DynPar 1 numbers of a BodyValues (floats). Kept on a body whose arrays are
    read-only (those of definition.values and combine_payload), so a body that several designs share
    is converted once; a body with writable arrays may still change, so it is converted every time."""
    kept = body.__dict__.get("_dynpar_numbers")
    if kept is None:
        kept = tuple(float(v) for v in body_dynpar2(body) + body_dynpar1(body))
        if not (np.asarray(body.com).flags.writeable or np.asarray(body.inertia).flags.writeable):
            object.__setattr__(body, "_dynpar_numbers", kept)     # frozen dataclass: a cache beside its fields
    return kept


def parameter_vector(names, values_by_name):
    return tuple(float(values_by_name[n]) for n in names)


def combine_payload(platform, mass, com, inertia):
    """Platform + a rigidly attached payload (com in frame P, inertia about its CoM) as one body."""
    com = np.asarray(com, dtype=float)
    i_p = np.asarray(inertia, dtype=float)
    if i_p.shape == (6,):
        xx, yy, zz, xy, xz, yz = i_p
        i_p = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    m = platform.mass + mass
    c = (platform.mass * platform.com + mass * com) / m

    def steiner(i_c, mm, r):
        return i_c + mm * (np.dot(r, r) * np.eye(3) - np.outer(r, r))

    i_total = steiner(platform.inertia, platform.mass, platform.com - c) + steiner(i_p, mass, com - c)
    c.flags.writeable = i_total.flags.writeable = False      # as definition.values' bodies: immutable
    return BodyValues(m, c, i_total)
