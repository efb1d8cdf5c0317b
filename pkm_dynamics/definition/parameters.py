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
  frame P, ``gA<i>_<x>`` gravity in the leg base frame (precomputed once per value set).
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
    names = [f"c{i + 1}_{k}" for i, k in definition.chain_value_entries()]
    for k in range(1, definition.n_leg_joints + 1):
        names += body_names(k, form)
    names += body_names("P", form) + [f"g_{a}" for a in AXES]
    for i in range(1, len(definition.legs) + 1):
        names += leg_names(i)
    return names


def leg_offset(definition, leg_index):
    """Index in the parameter vector of leg ``leg_index`` (0-based)'s block."""
    return len(parameter_names(definition)) - LEG_BLOCK * (len(definition.legs) - leg_index)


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
    numbers = [float(values.chain[i][k]) for i, k in definition.chain_value_entries()]
    for body in values.links:
        numbers += _body_numbers(body)
    numbers += _body_numbers(values.platform)
    numbers += [float(g) for g in values.gravity]
    for leg in values.legs:
        g_leg = leg.base_rotation.T @ values.gravity
        numbers += [float(v) for v in (*leg.base_rotation.ravel(), *leg.coupling, *g_leg)]
    return dict(zip(_value_names(definition, len(values.links)), numbers))


def _value_names(definition, n_links):
    """The names of :func:`parameter_values`, in the order of its numbers (DynPar 1 after 2 per body:
    ``m<k>`` is in both with the same number). Kept on the definition (they are its structure)."""
    key = ("parameter_value_names", n_links)
    memo = definition.derived_cache()
    names = memo.get(key)
    if names is None:
        names = [f"c{i + 1}_{k}" for i, k in definition.chain_value_entries()]
        for k in [*range(1, n_links + 1), "P"]:
            names += body_names(k) + body_names(k, 1)
        names += [f"g_{a}" for a in AXES]
        for i in range(1, len(definition.legs) + 1):
            names += leg_names(i)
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
