"""``pkm-dynamics export ROBOT --lang c``: a self-contained C99 project of one model.

    DIR/include/pkm_<name>.h      documented API (values, state, result, workspace, status codes)
    DIR/src/pkm_<name>.c          generated functions + the shared evaluator kernel (artifact/c/pkm_kernel.c)
    DIR/tools/pkm_<name>_eval.c   stdin states -> stdout efforts (reference consumer, test tool)
    DIR/CMakeLists.txt, DIR/cmake/pkm_<name>Config.cmake.in, DIR/README.md

The fixed text of these files is in pkm_dynamics/export/c/ (c_text.py fills it); this module
generates the robot-specific pieces.

Everything is deterministic (same definition and values -> same bytes).
"""

from pathlib import Path
import textwrap

from pkm_dynamics.artifact import c_kernel
from pkm_dynamics.core.checks import dependent_torsion, DOF_TOLERANCE, QUATERNION_TOLERANCE
from pkm_dynamics.core.errors import PkmDynamicsError
from pkm_dynamics.core.version import __version__
from pkm_dynamics.definition.parameters import (body_names, BODY_PARAMS, BODY_PARAMS_1, leg_names, parameter_values)
from pkm_dynamics.definition.robot import MDH_KEYS
from pkm_dynamics.export import c_legs, c_redundant, c_torsion
from pkm_dynamics.export.c_expr import c_identifier, c_number, expr_to_c
from pkm_dynamics.export.c_text import fill, prefix, readme, status_names, substitute
from pkm_dynamics.export.output import write_files
from pkm_dynamics.kinematics.ik import (IK_TOLERANCE, MAX_ITERATIONS, MAX_STEP, PLANE_TOLERANCE,
                                        universal_pairs)
from pkm_dynamics.runtime import forward_kinematics as fk
from pkm_dynamics.runtime.model import MAX_CONDITION
from pkm_dynamics.runtime.native import asymmetric_geometry_vector, frame_geometry_vector, geometry_vector


# pkm_X_options in field order with the Python runtime's defaults (the first five are the
# kernel's opts[], c_kernel.OPTIONS); the header's PKM_X_DEFAULT_<FIELD> macros are these numbers
DEFAULT_OPTIONS = (("ik_tolerance", IK_TOLERANCE), ("plane_tolerance", PLANE_TOLERANCE),
                   ("max_iterations", float(MAX_ITERATIONS)), ("max_step", MAX_STEP),
                   ("max_condition", MAX_CONDITION), ("quaternion_tolerance", QUATERNION_TOLERANCE),
                   ("dof_tolerance", DOF_TOLERANCE))


# pkm_X_forward_kinematics' Newton: the Python runtime's (runtime/forward_kinematics.py)
FK_SETTINGS = (("FK_TOLERANCE", c_number(fk.FK_TOLERANCE)), ("FK_STALL_TOLERANCE", c_number(fk.FK_STALL_TOLERANCE)),
               ("FK_MAX_ITERATIONS", str(fk.FK_MAX_ITERATIONS)), ("FK_MAX_STEP", c_number(fk.FK_MAX_STEP)))


def fields(form):
    return BODY_PARAMS_1 if form == 1 else BODY_PARAMS


def _strings(items):
    return "{" + ", ".join(f'"{s}"' for s in items) + "}"


def header(src):
    d, info = src.definition, src.info
    form, p = info["parameter_form"], prefix(d).upper()
    consts = list(d.constants)
    chain = [name for name, *_ in c_legs.chain_entries(d)]
    macros = [
        (f"{p}_ROBOT_NAME", f'"{d.name}"'), (f"{p}_STRUCTURE_SHA256", f'"{info["structure_sha256"]}"'),
        (f"{p}_DEFAULT_VALUES_SHA256", f'"{src.values.sha256()}"'),
        (f"{p}_GENERATOR_VERSION", f'"{__version__}"'), (f"{p}_PARAMETER_FORM", str(form)),
        (f"{p}_DOF", str(d.dof)), (f"{p}_N_ACTUATORS", str(d.n_actuators)), (f"{p}_N_LEGS", str(len(d.legs))),
        (f"{p}_N_LEG_JOINTS", str(d.n_leg_joints)), (f"{p}_N_CONSTANTS", str(len(consts))),
        (f"{p}_N_GEOMETRY", str(_geometry_size(d))),
        (f"{p}_N_CHAIN_VALUES", str(len(chain))), (f"{p}_N_CHAIN_STORED", str(max(1, len(chain)))),
        (f"{p}_N_PARAMETERS", str(len(info["parameters"]))),
        (f"{p}_N_REGRESSOR", str(len(info["regressor_parameters"]))), (f"{p}_N_STATUS", str(len(status_names()))),
        (f"{p}_ACTUATOR_NAMES", _strings(d.actuator_names)),
        (f"{p}_ACTUATOR_TYPES", '"' + "".join(info["actuator_types"]) + '"'),
        (f"{p}_PLATFORM_DOF_NAMES", _strings(d.platform_dof)), (f"{p}_CONSTANT_NAMES", _strings(consts or [""])),
        (f"{p}_CHAIN_NAMES", _strings(chain or [""])), (f"{p}_PARAMETER_NAMES", _strings(info["parameters"])),
        (f"{p}_REGRESSOR_NAMES", _strings(info["regressor_parameters"])),
    ] + c_legs.header_macros(d, p) + [(f"{p}_CONSTANT_{c_identifier(c)}", str(i)) for i, c in enumerate(consts)]
    if d.full_frame:        # the IK's joints per leg: the whole chain (ik_seed, the workspace)
        macros.insert(9, (f"{p}_N_IK_JOINTS", str(d.n_chain_joints)))
    if dependent_torsion(d.platform_dof):       # the result carries the dependent rotation (c_torsion.py)
        macros.insert(6, (f"{p}_DEPENDENT_TORSION", "1"))
    macros += [(m, c_number(x)) for m, (_, x) in zip(_default_option_macros(p), DEFAULT_OPTIONS)]
    macros += [(f"{p}_{name}", number) for name, number in FK_SETTINGS]
    defines = "\n".join(f"#define {k} {v}" for k, v in macros)
    body_doc = {1: "   DynPar 1: m (kg), CoM rSx rSy rSz (m, body frame), inertia about the CoM ISxx .. ISyz (kg m^2).",
                2: "   DynPar 2: m (kg), first moment mx my mz = m r_S (kg m), inertia about the body frame origin\n"
                   "   Ixx .. Iyz (kg m^2), Steiner included."}[form]
    const_fields = "\n".join(f"    double {c_identifier(c)};   /* default {c_number(v)} */"
                             for c, v in d.constants.items()) or "    double unused_;   /* no constants */"
    text = fill("pkm_X.h", d, {
        "ROBOT": d.name, "VERSION": __version__, "DESCRIPTION": d.description, "DEFINES": defines,
        "BODY_DOC": body_doc, "BODY_FIELDS": ", ".join(fields(form)), "CONSTANT_FIELDS": const_fields,
        "IK_JOINTS": _ik_joints(d),
        **dict(zip(("LINKS_FIELD", "LIMITS_FIELD"), (substitute(f, d) for f in c_legs.header_fields(d)))),
        "LEG_FRAME": "\n    double coupling_rotation[9];   /* last chain frame in frame P (coupling_euler), "
                     "row-major */" if d.full_frame else "", **c_torsion.header_pieces(d)})
    return c_redundant.header(text, d) if d.redundant else text


def _ik_joints(d):
    """The macro of the IK's joints per leg (the leg joints, or every chain joint of full-frame legs)."""
    return prefix(d).upper() + ("_N_IK_JOINTS" if d.full_frame else "_N_LEG_JOINTS")


def _geometry_size(d):
    n_legs, n_weights = len(d.legs), d.n_actuators if d.redundant else 0      # G_WEIGHTS, last
    if d.full_frame:
        return c_kernel.frame_geometry_size(n_legs, d.n_chain_joints, d.n_leg_joints) + n_weights
    if d.asymmetric:
        return c_kernel.asymmetric_geometry_size(n_legs, d.n_leg_joints) + n_weights
    return c_kernel.geometry_size(n_legs, d.n_leg_joints, d.n_actuators if d.redundant else 0)


def _pack(src):
    """Assignments P[i] = <field> in the order of the model's parameter layout."""
    d, form = src.definition, src.info["parameter_form"]
    where = {name: f"v->chain[{j}]" for j, (name, *_) in enumerate(c_legs.chain_entries(d))}
    for m, (suffix, _) in enumerate(c_legs.link_bodies(d)):
        where.update({n: f"v->links[{m}].{f}" for n, f in zip(body_names(suffix, form), fields(form))})
    where.update({n: f"platform[{j}]" for j, n in enumerate(body_names("P", form))})
    where.update({f"g_{a}": f"v->gravity[{j}]" for j, a in enumerate("xyz")})
    for i in range(len(d.legs)):
        leg, names = f"v->legs[{i}]", leg_names(i + 1)
        where.update({n: f"{leg}.base_rotation[{j}]" for j, n in enumerate(names[:9])})
        where.update({n: f"{leg}.coupling[{j}]" for j, n in enumerate(names[9:12])})
        for j, n in enumerate(names[12:]):       # gravity in the leg base frame: R_A^T g
            where[n] = " + ".join(f"{leg}.base_rotation[{3 * r + j}] * v->gravity[{r}]" for r in range(3))
    return "\n".join(f"    P[{i}] = {where[n]};" for i, n in enumerate(src.info["parameters"]))


def _pack_chain(src):
    """G's MDH rows (expression entries from v->chain, literals otherwise) and universal-pair flags;
    for full-frame legs all chain rows, the legs' coupling rotations and the elbow and triple flags.

    The pairs (elbows, triples) are found at export time from the default values
    (ik.universal_pairs, full_frame.py): whether two axes intersect is fixed by the structure's
    literal entries in every robot we know of."""
    d = src.definition
    if d.asymmetric:
        return c_legs.pack_views(src)
    n_rows = d.n_chain_joints
    where = {e: f"v->chain[{j}]" for j, e in enumerate(d.chain_value_entries())}
    rows = src.values.chain[:n_rows]
    lines = [f"    G[G_CHAIN + {6 * i + k}] = {where.get((i, key)) or c_number(rows[i][key])};"
             for i in range(n_rows) for k, key in enumerate(MDH_KEYS)]
    if not d.full_frame:
        pairs = universal_pairs([dict(r) for r in rows])
        return "\n".join(lines + [f"    G[G_UPAIR + {k}] = {1.0 if k in pairs else 0.0};" for k in range(n_rows)])
    solver = src.model._solvers[0]
    for offset, flagged in (("G_UPAIR", solver.pairs), ("G_ELBOW", solver.elbows), ("G_TRIPLE", solver.triples)):
        lines += [f"    G[{offset} + {k}] = {1.0 if k in flagged else 0.0};" for k in range(n_rows)]
    lines.append("    for (i = 0; i < NLEGS; i++)\n"
                 "        for (k = 0; k < 9; k++) G[G_CROT + 9 * i + k] = v->legs[i].coupling_rotation[k];")
    return "\n".join(lines)


def _body_pieces(form):
    """(body_from_com, platform as DynPar 2, DynPar 2 back to the form) C statements."""
    members = fields(form)
    assign = " ".join(f"b->{f} = p[{k}];" for k, f in enumerate(members))
    if form == 2:
        return (f"pkm_X_dynpar2(m, c, i6, p);\n    {assign}",
                " ".join(f"p2[{k}] = b->{f};" for k, f in enumerate(members)),
                "for (k = 0; k < 10; k++) out[k] = p2[k];")
    from_com = ("p[0] = m; p[1] = c[0]; p[2] = c[1]; p[3] = c[2];\n    "
                + " ".join(f"p[{4 + k}] = i6[{k}];" for k in range(6)) + "\n    " + assign)
    to_two = ("{\n        const double com[3] = {b->rSx, b->rSy, b->rSz};\n"
              "        const double i6[6] = {b->ISxx, b->ISyy, b->ISzz, b->ISxy, b->ISxz, b->ISyz};\n"
              "        pkm_X_dynpar2(b->m, com, i6, p2);\n    }")
    back = ("{   /* re-centre: CoM = h / m, inertia about it (Steiner backwards) */\n"
            "        const double m = p2[0], c[3] = {p2[1] / p2[0], p2[2] / p2[0], p2[3] / p2[0]};\n"
            "        const double cc = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];\n"
            "        out[0] = m; out[1] = c[0]; out[2] = c[1]; out[3] = c[2];\n"
            "        out[4] = p2[4] - m * (cc - c[0] * c[0]); out[5] = p2[5] - m * (cc - c[1] * c[1]);\n"
            "        out[6] = p2[6] - m * (cc - c[2] * c[2]); out[7] = p2[7] + m * c[0] * c[1];\n"
            "        out[8] = p2[8] + m * c[0] * c[2]; out[9] = p2[9] + m * c[1] * c[2];\n    }")
    return from_com, to_two, back


def _evaluate(src):
    """C statements re-evaluating every definition expression from the constants struct ``c``."""
    d = src.definition
    e = expr_to_c
    lines = [f"    v->chain[{j}] = {e((d.chain if leg is None else d.legs[leg].chain)[r].mdh[k])};"
             for j, (_, leg, r, k) in enumerate(c_legs.chain_entries(d))]

    def body(b, target):
        return ("    {\n        const double com[3] = {" + ", ".join(e(x) for x in b.com) + "};\n"
                "        const double i6[6] = {" + ", ".join(e(x) for x in b.inertia) + "};\n"
                f"        pkm_X_body_from_com({e(b.mass)}, com, i6, {target});\n    }}")

    lines += [body(b, f"&v->links[{m}]") for m, (_, b) in enumerate(c_legs.link_bodies(d))]
    lines.append(body(d.platform, "&v->platform"))
    lines += [f"    v->gravity[{k}] = {e(x)};" for k, x in enumerate(d.gravity)]
    for i, leg in enumerate(d.legs):
        lines.append("    {\n        const double euler[3] = {" + ", ".join(e(x) for x in leg.base_euler) + "};\n"
                     f"        pkm_X_euler_matrix(euler, v->legs[{i}].base_rotation);\n    }}")
        lines += [f"    v->legs[{i}].base_position[{k}] = {e(x)};" for k, x in enumerate(leg.base_position)]
        lines += [f"    v->legs[{i}].coupling[{k}] = {e(x)};" for k, x in enumerate(leg.coupling)]
        if leg.coupling_euler is not None:
            lines.append("    {\n        const double euler[3] = {" + ", ".join(e(x) for x in leg.coupling_euler) +
                         "};\n"
                         f"        pkm_X_euler_matrix(euler, v->legs[{i}].coupling_rotation);\n    }}")
    lines += c_legs.evaluate_limits(d, e)
    lines += [f"    v->home_position[{k}] = {e(x)};" for k, x in enumerate(d.home_position)]
    lines.append("    {\n        const double euler[3] = {" + ", ".join(e(x) for x in d.home_euler) + "};\n"
                 "        pkm_X_euler_matrix(euler, v->home_rotation);\n    }")
    return "    (void)c;\n" + "\n".join(lines)


def _defaults(src):
    """The initializer of the default values: literals of the Python runtime's numbers."""
    d, v, form = src.definition, src.values, src.info["parameter_form"]
    num = parameter_values(d, v)

    def arr(xs):
        return "{" + ", ".join(c_number(x) for x in xs) + "}"

    consts = arr(d.constants.values()) if d.constants else "{0.0}"
    chain = arr([(v.chain if leg is None else v.leg_chain(leg))[r][k] for _, leg, r, k in c_legs.chain_entries(d)]
                or [0.0])
    links = "{" + ", ".join(arr([num[n] for n in body_names(sfx, form)]) for sfx, _ in c_legs.link_bodies(d)) + "}"
    platform = arr([num[n] for n in body_names("P", form)])
    legs = "{" + ", ".join("{" + ", ".join(_leg_defaults(src, i, arr)) + "}" for i in range(len(v.legs))) + "}"
    limits = c_legs.limit_defaults(d, v)
    # G exactly as the Python runtime passes it to the artifact's library (the model's home solution)
    n_t = d.n_leg_joints
    weights = tuple(src.model.actuator_weights) if d.redundant else ()    # G_WEIGHTS (pkm_redundant.c), last
    if d.full_frame:
        packed = frame_geometry_vector(src.model._solvers, n_t) + list(weights)
    elif d.asymmetric:
        packed = asymmetric_geometry_vector(src.model._solvers, n_t) + list(weights)
    else:
        packed = geometry_vector(src.model._solvers, n_t, weights)
    geometry = "{" + ", ".join(c_legs.limit_number(x) for x in packed) + "}"
    macros = _default_option_macros("PKM_X")
    options = "{" + ", ".join(macros) + "}"
    packed_options = "{" + ", ".join(macros[:5]) + "}"
    parts = [consts, chain, links, platform, "{0.0, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}}",
             arr(v.gravity), legs, arr(v.home_position), arr(v.home_rotation.ravel()), limits, options,
             arr(src.parameters), geometry, packed_options, "1"]
    # a redundant robot: no square J_s^qa, no mode sign; its weights (c_redundant.WEIGHTS_FIELD)
    parts += ["0.0", arr(weights)] if d.redundant else [c_number(_home_mode_sign(src.model))]
    parts += c_torsion.default_fields(src, arr)
    return "    static const pkm_X_values defaults = {\n        " + ",\n        ".join(parts) + "\n    };"


def _home_mode_sign(model):
    """sign(det J_s^qa) at home (the C library's values.home_mode_sign), 0 for a robot singular at home
    (as pkm_X_values_update: forward kinematics then refuses with PARALLEL_SINGULAR)."""
    try:
        return fk.home_mode_sign(model)
    except PkmDynamicsError:
        return 0.0


def _leg_defaults(src, i, arr):
    """The initializer fields of leg ``i``. The ik_seed of full-frame legs is the full start of
    every chain joint (FullFrameLegSolver.start at the default values: the coupling rows fitted at
    the seed), which values_update solves home from."""
    lg = src.values.legs[i]
    fields_ = [arr(lg.base_rotation.ravel()), arr(lg.base_position), arr(lg.coupling)]
    if not src.definition.full_frame:
        return fields_ + [arr(lg.ik_seed)]
    solver = src.model._solvers[i]
    start = solver.start(solver.target(src.values.home_position, src.values.home_rotation), lg.ik_seed)
    return fields_ + [arr(start), arr(lg.coupling_rotation.ravel())]


def _default_option_macros(p):
    return [f"{p}_DEFAULT_{name.upper()}" for name, _ in DEFAULT_OPTIONS]


def source(src):
    d, form = src.definition, src.info["parameter_form"]
    from_com, plat2, plat_out = _body_pieces(form)
    consts = [f"v->constants.{c_identifier(c)}" for c in d.constants]
    finite = (f"    {{\n        const double k[{len(consts)}] = {{{', '.join(consts)}}};\n"
              f"        if (!pkm_X_finite(k, {len(consts)})) return 0;\n    }}") if consts else ""
    free = set(d.platform_dof)
    pieces = {
        "VERSION": __version__, "ROBOT": d.name, "STRUCTURE": src.info["structure_sha256"],
        "LAYOUT": c_kernel.layout_defines(d), "FUNCTIONS": "\n".join(src.c_functions),
        "KERNEL": c_kernel.kernel_text(d), "IK_JOINTS": _ik_joints(d), "NQ": "NQ" if d.full_frame else "NT",
        "BI": c_torsion.bi_size(d),
        "BODY_FROM_COM": from_com, "PLATFORM_DYNPAR2": plat2, "PLATFORM_OUT": plat_out,
        "BODY_MEMBERS_B": ", ".join(f"b->{f}" for f in fields(form)), "CONSTANTS_FINITE": finite,
        "PACK": _pack(src), "PACK_CHAIN": _pack_chain(src), "EVALUATE": _evaluate(src), "EULER": d.euler,
        "SET_CONSTANT_CASES": "\n".join(f"    case {i}: c.{c_identifier(c)} = value; break;"
                                        for i, c in enumerate(d.constants)),
        "STATUS_NAMES": "\n        ".join(textwrap.wrap(", ".join(f'"{n}"' for n in status_names()), 100)),
        "N_LINKS": c_legs.link_count(d), "PACK_LIMITS": c_legs.pack_limits(d),
        "LIN_FREE": ", ".join("1" if a in free else "0" for a in ("x", "y", "z")),
        "ANG_FREE": ", ".join("1" if a in free else "0" for a in ("rx", "ry", "rz")),
    }
    pieces.update({k: substitute(text, d) for k, text in c_torsion.source_pieces(d).items()})   # 3T2R
    pieces["DEFAULTS"] = ("void pkm_X_default_values(pkm_X_values *v)\n{\n" + _defaults(src)
                          + "\n    if (v) *v = defaults;\n}\n")
    if d.redundant:
        pieces["PACK_CHAIN"] += c_redundant.pack_weights(d)
    generated = ("BODY_FROM_COM", "PLATFORM_DYNPAR2", "PLATFORM_OUT", "CONSTANTS_FINITE", "EVALUATE", "DEFAULTS",
                 "N_LINKS", "PACK_LIMITS")
    pieces.update({k: substitute(pieces[k], d) for k in generated})     # these call the pkm_X helpers
    text = fill("pkm_X.c", d, pieces)
    return c_redundant.source(text, d) if d.redundant else text


def write_project(src, out_dir):
    """Write the C project of ``src`` (a ModelSource) into ``out_dir``; returns the Path."""
    d, out = src.definition, Path(out_dir)
    name = prefix(d)
    files = {
        f"include/{name}.h": header(src),
        f"src/{name}.c": source(src),
        f"tools/{name}_eval.c": fill("pkm_X_eval.c", d),
        "CMakeLists.txt": fill("CMakeLists.txt.in", d, {"VERSION": __version__}),
        f"cmake/{name}Config.cmake.in": fill("pkm_XConfig.cmake.in", d),
        "README.md": c_redundant.readme(readme(d, src.info), d) if d.redundant else readme(d, src.info),
    }
    write_files(out, files)
    return out
