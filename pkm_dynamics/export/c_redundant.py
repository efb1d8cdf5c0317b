"""The exported C project of a robot with actuation redundancy (n_a actuators > n DOF).

It is the project of c_project.py with the pieces that hold one actuator per DOF adapted, here
in one place, so that the project of every other robot stays the text of the templates:

- every actuator is returned: ``pkm_X_result`` has PKM_X_N_ACTUATORS efforts, positions,
  velocities and accelerations, and J_s^qa has one row per actuator (the out layout of
  artifact/c/pkm_redundant.c, whose evaluator the kernel text already holds; with full-frame or
  asymmetric legs artifact/c/pkm_redundant_legs.c's, the same layout);
- ``values.actuator_weights`` (W, > 0, set with ``pkm_X_set_actuator_weights``) are the evaluator's
  G_WEIGHTS; ``pkm_X_inverse_dynamics_preload`` takes a null-space preload (export/c/pkm_X_redundant.c);
- ``pkm_X_inverse_jacobian`` and ``pkm_X_forward_dynamics`` take the tall J (M s'' = J^T tau_a + ...);
- forward kinematics is not part of the API: the loop closure of NA > DOF actuator positions is
  over-determined and has no assembly-mode sign det J_s^qa (the Python runtime has none either), so
  pkm_X_forward_kinematics and its helpers are left out (calling it is a compile error, not a
  status) and ``values.home_mode_sign`` is 0.

Each adaptation names the exact template text it replaces and fails at generation time when the
template no longer holds it once (tests export the redundant robots, so a template edit that
breaks an adaptation is seen at once).
"""

import re

from pkm_dynamics.export.c_text import substitute, template

WEIGHTS_FIELD = ("    double actuator_weights[PKM_X_N_ACTUATORS];    /* W > 0 of the efforts' min (tau_a - p)^T W "
                 "(tau_a - p),\n                                                      leg order; "
                 "pkm_X_set_actuator_weights */\n")

# (template text, redundant text) of the header
_HEADER = (
    ("actuator efforts tau_a = J^-T tau_s, one per leg (N m or N).",
     "actuator efforts tau_a, one per actuator (N m or N).\n"
     "   Actuation redundancy (more actuators than DOF): tau_a is the solution of J^T tau_a = tau_s nearest\n"
     "   a preload p in the norm of the actuator weights W, tau_a = p + W^-1 J (J^T W^-1 J)^-1 (tau_s - J^T p)\n"
     "   (p = 0: pkm_X_inverse_dynamics). No forward kinematics: the actuator positions over-determine\n"
     "   the pose (values.home_mode_sign is 0)."),
    ("} pkm_X_values;", WEIGHTS_FIELD + "} pkm_X_values;"),
    ("    double inverse_jacobian[PKM_X_DOF][PKM_X_DOF]; /* J_s^qa: qd_a = J [v; omega] (free rows) */",
     "    double inverse_jacobian[PKM_X_N_ACTUATORS][PKM_X_DOF]; /* J_s^qa: qd_a = J [v; omega] (free rows) */"),
    ("pkm_X_status pkm_X_set_gravity(pkm_X_values *v, const double gravity[3]);\n",
     "pkm_X_status pkm_X_set_gravity(pkm_X_values *v, const double gravity[3]);\n"
     "/* The actuator weights W (PKM_X_N_ACTUATORS numbers > 0, leg order); v unchanged on error. */\n"
     "pkm_X_status pkm_X_set_actuator_weights(pkm_X_values *v, const double weights[PKM_X_N_ACTUATORS]);\n"),
    ("                                    pkm_X_result *r);\n",
     "                                    pkm_X_result *r);\n"
     "/* The same with a null-space preload p (PKM_X_N_ACTUATORS numbers, N m / N, leg order; NULL = none):\n"
     "   tau_a is the solution of J^T tau_a = tau_s nearest p in the W norm, tau_s is unchanged (internal\n"
     "   tension of the actuators). A non-finite p is NONFINITE_INPUT; the warm start advances only on success. */\n"
     "pkm_X_status pkm_X_inverse_dynamics_preload(const pkm_X_values *v, pkm_X_workspace *ws, const pkm_X_state *s,\n"
     "                                            const double *preload, pkm_X_result *r);\n"),
    ("/* J_s^qa (DOF x DOF, row-major) at the pose of s: qd_a = J [v; omega] (free rows). */",
     "/* J_s^qa (PKM_X_N_ACTUATORS x DOF, row-major) at the pose of s: qd_a = J [v; omega] (free rows);\n"
     "   PARALLEL_SINGULAR where J has not full column rank (condition of J and (J^T J)^-1 J^T). */"),
)

# (function, template text in it, redundant text) of the source
_SOURCE = (
    ("pkm_X_values_update", "    v->home_mode_sign = pkm_X_home_mode_sign(v, X, qq);\n",
     "    v->home_mode_sign = 0.0;       /* no square J_s^qa: no forward kinematics (c_redundant.py) */\n"),
    ("pkm_X_inverse_dynamics",
     "qd = out + 4 * DOF; qdd = qd + NLEGS * NT; jac = qdd + NLEGS * NT; q = jac + DOF * DOF;",
     "qd = out + 3 * NA + DOF; qdd = qd + NLEGS * NT; jac = qdd + NLEGS * NT; q = jac + NA * DOF;"),
    ("pkm_X_inverse_dynamics", "memcpy(r->platform_wrench, out + 3 * DOF,", "memcpy(r->platform_wrench, out + 3 * NA,"),
    ("pkm_X_inverse_dynamics",
     "    for (i = 0; i < NLEGS; i++) {\n        r->actuator_positions[i] = out[DOF + i];\n"
     "        r->actuator_velocities[i] = out[2 * DOF + i];\n"
     "        r->actuator_accelerations[i] = qdd[i * NT + ACTIVE[i]];\n",
     "    for (i = 0; i < NA; i++) {\n        r->actuator_positions[i] = out[NA + i];\n"
     "        r->actuator_velocities[i] = out[2 * NA + i];\n"
     "        r->actuator_accelerations[i] = qdd[ACTLEG[i] * NT + ACTIVE[i]];\n"),
    ("pkm_X_inverse_jacobian", " jinv[DOF * DOF],", ""),
    ("pkm_X_inverse_jacobian",
     "st = pkm_core_jacobian(X, qq, bi, v->packed_parameters, v->packed_options, jacobian, jinv, info);",
     "st = pkm_X_redundant_jacobian(v, X, qq, bi, jacobian, info);"),
    ("pkm_X_forward_dynamics", "jac[DOF * DOF], rhs[DOF];", "jac[NA * DOF], rhs[DOF];"),
    ("pkm_X_forward_dynamics", "!pkm_X_finite(tau_a, DOF)", "!pkm_X_finite(tau_a, NA)"),
    ("pkm_X_forward_dynamics", "for (k = 0; k < DOF; k++) f += jac[k * DOF + i] * tau_a[k];",
     "for (k = 0; k < NA; k++) f += jac[k * DOF + i] * tau_a[k];"),
)
# the functions of forward kinematics and its assembly-mode sign (only they use them)
_LEFT_OUT = ("pkm_X_det", "pkm_X_home_mode_sign", "pkm_X_rotate_left", "pkm_X_fk_linearise", "pkm_X_fk_step",
             "pkm_X_forward_kinematics")
_API_MARK = "/* ---- workspace ---- */"
# the kernel's square evaluate, renamed by c_kernel.kernel_text, is not called (nor warned about)
_SQUARE_EVALUATE = ("#define pkm_core_evaluate pkm_core_evaluate_square\n", "#undef pkm_core_evaluate\n")
_UNUSED_ON = ('#if defined(__GNUC__)\n#pragma GCC diagnostic push\n#pragma GCC diagnostic ignored "-Wunused-function"\n'
              "#endif\n")
_UNUSED_OFF = "#if defined(__GNUC__)\n#pragma GCC diagnostic pop\n#endif\n"


def _once(text, old, new, where):
    count = text.count(old)
    if count != 1:
        raise RuntimeError(f"export/c/{where}: the actuation-redundancy adaptation expects {old[:60]!r} once, "
                           f"found it {count} times (c_redundant.py)")
    return text.replace(old, new)


def _span(text, name, end, where):
    """(start, stop) of the definition of ``name`` (its line from column 0 up to ``end``), the comment
    right above it included."""
    starts = [m.start() for m in re.finditer(rf"^[A-Za-z][^\n;(]*[ *]{re.escape(name)}\(", text, re.M)]
    if len(starts) != 1:
        raise RuntimeError(f"export/c/{where}: expected one definition of {name}, found {len(starts)} (c_redundant.py)")
    start = starts[0]
    if text.endswith("*/\n", 0, start):
        start = text.rfind("\n/*", 0, start) + 1
    return start, text.index(end, start) + len(end)


def header(text, definition):
    """The header text of c_project.header adapted to actuation redundancy."""
    for old, new in _HEADER:
        text = _once(text, substitute(old, definition), substitute(new, definition), "pkm_X.h")
    start, stop = _span(text, substitute("pkm_X_forward_kinematics", definition), ");\n", "pkm_X.h")
    return text[:start] + text[stop:]


def source(text, definition):
    """The source text of c_project.source adapted to actuation redundancy."""
    for name, old, new in _SOURCE:
        start, stop = _span(text, substitute(name, definition), "\n}\n", "pkm_X.c")
        adapted = _once(text[start:stop], substitute(old, definition), substitute(new, definition), "pkm_X.c")
        text = text[:start] + adapted + text[stop:]
    for name in _LEFT_OUT:
        start, stop = _span(text, substitute(name, definition), "\n}\n", "pkm_X.c")
        text = text[:start] + text[stop:].lstrip("\n")
    if not (definition.full_frame or definition.asymmetric):     # their kernel text has no square evaluate
        text = _once(text, _SQUARE_EVALUATE[0], _UNUSED_ON + _SQUARE_EVALUATE[0], "pkm_X.c")
        text = _once(text, _SQUARE_EVALUATE[1], _SQUARE_EVALUATE[1] + _UNUSED_OFF, "pkm_X.c")
    api = substitute(template("pkm_X_redundant.c"), definition)
    return _once(text, _API_MARK, api + _API_MARK, "pkm_X.c")


def pack_weights(definition):
    """values_update's packing of the weights into G_WEIGHTS (after the MDH rows, c_project._pack_chain)."""
    return substitute("\n    for (k = 0; k < NA; k++) {     /* the weights W of the efforts (pkm_redundant.c), > 0 */\n"
                      "        if (!(v->actuator_weights[k] > 0.0 && v->actuator_weights[k] < HUGE_VAL)) "
                      "return PKM_X_INVALID_VALUES;\n"
                      "        G[G_WEIGHTS + k] = v->actuator_weights[k];\n    }", definition)


README_SECTION = """## Actuation redundancy

@ROBOT@ has more actuators (PKM_X_N_ACTUATORS) than DOF (PKM_X_DOF). `pkm_X_result` holds every
actuator, `inverse_jacobian` one row per actuator. τ_a is the solution of Jᵀ τ_a = τ_s nearest a
preload p in the norm of the weights W: τ_a = p + W⁻¹ J (Jᵀ W⁻¹ J)⁻¹ (τ_s − Jᵀ p).

| call | what |
|---|---|
| `pkm_X_inverse_dynamics_preload(&v, &ws, &state, p, &r)` | τ_a nearest the preload `p` \
(NULL: p = 0, as `pkm_X_inverse_dynamics`); τ_s unchanged |
| `pkm_X_set_actuator_weights(&v, w)` | the weights W (`v.actuator_weights`, each > 0; \
default the definition's `actuator_weights`) |

Forward kinematics is not part of this API: the NA > DOF actuator positions over-determine the
pose, and there is no assembly-mode sign det J_s^qa to keep.

"""


def readme(text, definition):
    """The README of c_text.readme with the redundancy section."""
    text = _once(text, "τ_a: one effort per leg\n", "τ_a: one effort per actuator\n", "README.md.in")
    mark = "## From a ros2_control controller"
    section = substitute(README_SECTION.replace("@ROBOT@", definition.name), definition)
    text = _once(text, mark, section + mark, "README.md.in")
    row = text.index(substitute("| `pkm_X_home_state(", definition))     # the forward kinematics row
    return text[:row] + text[text.index("\n", row) + 1:]
