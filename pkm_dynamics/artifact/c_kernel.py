"""The Python side of the one C evaluator: its layout, and its text for a model's C file.

The evaluator itself is C, in ``pkm_dynamics/artifact/c/`` (package data): ``pkm_kernel.c`` (the
static ``pkm_core_*`` pipeline: leg IK, plane, condition and assembly-mode checks, J_s^qa, joint
limits, τ_a = J⁻ᵀ τ_s), ``pkm_abi.c`` (the artifact's exported symbols ``pkm_evaluate``,
``pkm_evaluate_packed``, ``pkm_evaluate_batch``, ``pkm_home``, ``pkm_layout``: what native.py
binds) and ``pkm_kernel.h`` (what the kernel needs, to compile it on its own). This module reads
them (:data:`KERNEL`, :data:`ARTIFACT_ABI`) and emits the robot-specific layout macros and tables
(:func:`layout_defines`) that the kernel text uses.

- csource.c_module emits ``layout_defines + generated functions + KERNEL + ARTIFACT_ABI``; the
  export (pkm_dynamics/export/c_project.py, a later stage) emits the same ``layout_defines`` and
  ``KERNEL`` with its public API instead of the ABI.

G (geometry vector, built by native.geometry_vector for the runtime, by the export's
values_update): per leg R_A (9), a (3), p_K (3); the leg joints' MDH rows (6 each: gamma b alpha d
theta r), universal-pair flags (NT), limits (lo, hi per joint, ±inf if none), the home solution
(NLEGS*NT), the home branch signature per leg, and cos/sin of the rows' constant angles (4 each:
cos gamma, sin gamma, cos alpha, sin alpha; pkm_core_pack_trig), so that the branch signature of
every call evaluates only the joint angles' cos/sin.

Full-frame legs (``coupling_euler``) run ``pkm_frame.c`` (pasted after the kernel, before the ABI,
whose entry points it takes over) on another G (:func:`frame_geometry_size`, built by
native.frame_geometry_vector): per leg R_A, a, p_K (15); the MDH rows of all NQ chain joints (6
each), universal-pair flags (NQ), the leg joints' limits (2 NT), the home solution (NLEGS*NQ), the
home branch signature per leg, cos/sin of the rows' constant angles (4 NQ), per leg the coupling
rotation R_C (9, the last chain frame in frame P), elbow flags (NQ) and spherical-triple flags (NQ).
The warm start holds all NQ chain joints per leg and B is each leg's J_B⁺ (6 NQ).

Asymmetric PKMs (a leg's own chain, coupling_joint or links) run the kernel's leg functions on a
view of G per leg (``pkm_asym.c``, pasted around the kernel, whose entry points it takes over): G
is NLEGS views of G_STRIDE numbers (:func:`asymmetric_geometry_size`, built by
native.asymmetric_geometry_vector), leg i's a whole G of the layout above with leg i's own MDH
rows, universal-pair flags, limits and cos/sin, followed by the leg's number (G_LEG); the joint
types are per leg (LEG_JTYPE) and ``pkm_asym_leg_ik`` (:func:`asymmetric_leg_ik`) calls the
generated leg_ik of the view's leg structure.

Asymmetric PKMs with full-frame legs run ``pkm_asym_frame.c`` around the kernel and pkm_frame.c
(whose entry points it takes over): pkm_frame.c's leg functions on a view of G per leg, as
pkm_asym.c does with the kernel's. G is NLEGS views of G_STRIDE numbers
(:func:`asymmetric_frame_geometry_size`, built by native.asymmetric_frame_geometry_vector), leg i's a
whole G of full-frame legs with leg i's own rows, flags, limits and cos/sin, then the leg's number
(G_LEG); LEG_JTYPE holds the types of all NQ chain joints per leg, and ACTLEG the leg of each
actuator (a passive leg, ``active_joint: []``, has none).

Actuation redundancy (NA actuators > DOF) runs ``pkm_redundant.c`` after the kernel in place of
its square pkm_core_evaluate; G is the kernel's followed by the NA weights (G_WEIGHTS). Together
with full-frame or asymmetric legs it runs that legs' evaluator (home and the legs' solve), then
``pkm_redundant.c``'s weighted efforts (:data:`REDUNDANT_EFFORTS`) and the evaluate of
``pkm_redundant_legs.c`` (:func:`redundant_legs_text`); G is that legs' G followed by the weights.

A 3T2R platform (full-frame legs, the rotation about the tool axis dependent) runs ``pkm_torsion.c``
after ``pkm_frame.c`` (its evaluate takes over the ABI's; home stays the frame evaluator's): the
legs' loop closure for that rotation, the dependent rates and the reduction of the generated
6-row functions to the five free coordinates. G is that of full-frame legs; the warm start holds
the chain joints and then the last closed orientation (9), and ``out`` the kernel's layout
followed by :data:`TORSION_OUTPUTS` numbers; its own statuses are :data:`TORSION_STATUS`.

Per call each leg's free-row Jacobian B is inverted once (the adjugate, for the condition check
after Newton); that B⁻¹ goes on to the generated platform_wrench and inverse_jacobian (argument B,
NLEGS*NT*NT), which therefore contain no leg inverse of their own.
"""

from importlib import resources
import re

from pkm_dynamics.artifact.compiler import EVALUATOR_VERSION
from pkm_dynamics.core.checks import dependent_torsion
from pkm_dynamics.definition.parameters import leg_function_suffix, leg_offset
from pkm_dynamics.kinematics.tool_axis import TORSION_SENSITIVITY

# opts[] layout: IK tolerance, plane tolerance, max iterations, max step, max condition
OPTIONS = ("ik_tolerance", "plane_tolerance", "max_iterations", "max_step", "max_condition")
# kernel status codes (native.raise_status turns them into exceptions; the export's enum starts with them)
STATUS = {0: "OK", 1: "IK_NOT_CONVERGED", 2: "OFF_MOTION_SPACE", 3: "LEG_SINGULAR", 4: "PARALLEL_SINGULAR",
          5: "NONFINITE_RESULT", 6: "OTHER_ASSEMBLY_MODE", 7: "OUTSIDE_JOINT_LIMITS"}
# pkm_torsion.c's statuses (3T2R): after the exported API's own codes (export/c/pkm_X.h, the same names there)
TORSION_STATUS = {"TORSION_NOT_CONVERGED": 16, "TORSION_SINGULAR": 17}
NINFO = 5     # info = {leg or -1, residual / condition / branch bits / q_j, joint, bound, leg_ik evaluations}
GENERATED_FUNCTIONS = ("leg_ik", "platform_wrench", "inverse_jacobian", "dynamics_terms", "regressor",
                       "base_regressor")
# a 3T2R platform's outputs after the kernel's: ψ, the quaternion, ω, ω̇, τ_s6 (runtime/dependent_torsion.py
# EXTRA_OUTPUTS; pkm_torsion.c writes them)
TORSION_OUTPUTS = 17
# a leg helper per leg model: none, _<leg> (folded values) or _s<k> (the k-th leg structure)
_LEG_HELPER = re.compile(r"(_leg_(wrench|jrow_a\d+|terms|regressor)|leg_ik)(_\d+|_s\d+)?$")


def frame_geometry_size(n_legs, n_q, n_t):
    """len(G) of full-frame legs (the G_SIZE macro of :func:`layout_defines`)."""
    return 15 * n_legs + 6 * n_q + n_q + 2 * n_t + n_legs * n_q + n_legs + 4 * n_q + 9 * n_legs + 2 * n_q


def frame_branch_offset(n_legs, n_q, n_t):
    """G_BRANCH of full-frame legs."""
    return 15 * n_legs + 6 * n_q + n_q + 2 * n_t + n_legs * n_q


_G_OFFSETS = ["#define G_CHAIN (15 * NLEGS)", "#define G_UPAIR (G_CHAIN + 6 * NT)", "#define G_LIMITS (G_UPAIR + NT)",
              "#define G_HOME (G_LIMITS + 2 * NT)", "#define G_BRANCH (G_HOME + NLEGS * NT)",
              "#define G_TRIG (G_BRANCH + NLEGS)", "#define G_SIZE (G_TRIG + 4 * NT)"]
_G_FRAME_OFFSETS = ["#define G_CHAIN (15 * NLEGS)", "#define G_UPAIR (G_CHAIN + 6 * NQ)",
                    "#define G_LIMITS (G_UPAIR + NQ)",
                    "#define G_HOME (G_LIMITS + 2 * NT)", "#define G_BRANCH (G_HOME + NLEGS * NQ)",
                    "#define G_TRIG (G_BRANCH + NLEGS)", "#define G_CROT (G_TRIG + 4 * NQ)",
                    "#define G_ELBOW (G_CROT + 9 * NLEGS)", "#define G_TRIPLE (G_ELBOW + NQ)",
                    "#define G_SIZE (G_TRIPLE + NQ)"]


_G_ASYMMETRIC_FRAME_OFFSETS = _G_FRAME_OFFSETS[:-1] + [
    "#define G_LEG (G_TRIPLE + NQ)", "#define G_STRIDE (G_LEG + 1)", "#define G_SIZE (NLEGS * G_STRIDE)"]
_G_ASYMMETRIC_OFFSETS = _G_OFFSETS[:-1] + ["#define G_LEG (G_TRIG + 4 * NT)", "#define G_STRIDE (G_LEG + 1)",
                                           "#define G_SIZE (NLEGS * G_STRIDE)"]


def asymmetric_joint_types(definition):
    """LEG_JTYPE of an asymmetric PKM: per leg the types of its own leg joints (full-frame legs: of all
    its chain joints; 1 prismatic, 0 revolute)."""
    n = definition.n_chain_joints
    rows = ["{" + ", ".join("1" if j.type == "P" else "0" for j in definition.leg_chain(i)[:n])
            + "}" for i in range(len(definition.legs))]
    return f"static const int LEG_JTYPE[{len(rows)}][{n}] = {{{', '.join(rows)}}};"


def asymmetric_geometry_size(n_legs, n_t):
    """len(G) of an asymmetric PKM (the G_SIZE macro): NLEGS views of G_STRIDE numbers."""
    return n_legs * (geometry_size(n_legs, n_t) + 1)


def asymmetric_branch_offsets(n_legs, n_t):
    """Where leg i's home branch signature is in the G of an asymmetric PKM: G_BRANCH + i of its view."""
    stride, branch = geometry_size(n_legs, n_t) + 1, geometry_size(n_legs, n_t) - 4 * n_t - n_legs
    return [i * stride + branch + i for i in range(n_legs)]


def asymmetric_frame_geometry_size(n_legs, n_q, n_t):
    """len(G) of an asymmetric PKM with full-frame legs: NLEGS views of G_STRIDE numbers (pkm_asym_frame.c)."""
    return n_legs * (frame_geometry_size(n_legs, n_q, n_t) + 1)


def asymmetric_frame_branch_offsets(n_legs, n_q, n_t):
    """Where leg i's home branch signature is in that G: G_BRANCH + i of its view."""
    stride = frame_geometry_size(n_legs, n_q, n_t) + 1
    return [i * stride + frame_branch_offset(n_legs, n_q, n_t) + i for i in range(n_legs)]


def asymmetric_leg_ik(definition):
    """``pkm_asym_leg_ik``: the generated leg_ik of the leg structure of the view's leg (G[G_LEG]), at
    the leg's parameter offset when its own chain has values (ik.leg_ik_function)."""
    groups = definition.leg_structure_groups()
    cases = []
    for i in range(len(definition.legs)):
        offset = f"{leg_offset(definition, i)}, " if definition.leg_chain_value_entries(i) else ""
        label = "default: case 0" if i == 0 else f"case {i}"
        cases.append(f"    {label}: leg_ik{leg_function_suffix(groups[i])}(q, P, {offset}out); return;")
    return "\n".join(["/* the generated leg_ik of the structure of the view's leg (pkm_asym.c) */",
                      "static void pkm_asym_leg_ik(const double *G, const double *q, const double *P, double *out)",
                      "{", "    switch ((int)G[G_LEG]) {", *cases, "    }", "}", ""])


def layout_defines(definition):
    """Macros and constant tables the kernel needs (sizes, G offsets, free rows, joint types); for
    full-frame legs also NQ (the chain joints the IK solves) and their G offsets; with actuation
    redundancy (:data:`REDUNDANT`) also NA, ACTLEG and the weights at G_WEIGHTS (after the G of any
    legs, :func:`_geometry_offsets`); for asymmetric PKMs
    G_LEG, G_STRIDE and the joint types per leg (LEG_JTYPE) instead of JTYPE."""
    n, n_legs, n_t = definition.dof, len(definition.legs), definition.n_leg_joints
    frame = definition.full_frame
    n_q = definition.n_chain_joints
    rows = [i for i, c in enumerate("xyz") if c in definition.platform_dof]
    other = [i for i in range(3) if i not in rows] or [-1]
    twist = [9 + i for i in rows] + [12 + i for i, c in enumerate(("rx", "ry", "rz")) if c in definition.platform_dof]
    jtype = ["1" if j.type == "P" else "0" for j in definition.chain[:n_q]]
    red = definition.redundant
    legs, joints = zip(*definition.actuators)
    asym_frame = frame and definition.asymmetric
    return "\n".join([
        f"#define DOF {n}", f"#define NLEGS {n_legs}", f"#define NT {n_t}",
        *([f"#define NA {len(joints)}", "#define NOUT (3 * NA + DOF + 3 * NLEGS * NT + NA * DOF)"] if red else
          torsion_defines() if dependent_torsion(definition.platform_dof) else
          ["#define NOUT (4 * DOF + 3 * NLEGS * NT + DOF * DOF)"]),
        f"#define NINFO {NINFO}", f"#define N_OTHER {3 - len(rows)}",
        f"#define EVALUATOR_VERSION {EVALUATOR_VERSION}"] + ([f"#define NQ {n_q}"] if frame else []) + (
        _geometry_offsets(definition)) + [
        f"static const int ROWS[{len(rows)}] = {{{', '.join(map(str, rows))}}};",
        f"static const int OTHER[{len(other)}] = {{{', '.join(map(str, other))}}};",
        asymmetric_joint_types(definition) if definition.asymmetric else
        f"static const int JTYPE[{n_q}] = {{{', '.join(jtype)}}};",
        f"static const int ACTIVE[{len(joints)}] = {{{', '.join(map(str, joints))}}};",
        *([f"static const int ACTLEG[{len(legs)}] = {{{', '.join(map(str, legs))}}};"] if red or asym_frame else []),
        f"static const int TWIST[{n}] = {{{', '.join(map(str, twist))}}};", ""])


def _geometry_offsets(definition):
    """The G offset macros of :func:`layout_defines`: those of the legs' evaluator (asymmetric
    full-frame, full-frame, asymmetric or the kernel's), with actuation redundancy followed by the
    weights (G_WEIGHTS, NA)."""
    if definition.full_frame and definition.asymmetric:     # redundancy on these legs is refused
        return _G_ASYMMETRIC_FRAME_OFFSETS
    legs = (_G_FRAME_OFFSETS if definition.full_frame else _G_ASYMMETRIC_OFFSETS if definition.asymmetric
            else _G_OFFSETS)
    if not definition.redundant:
        return legs
    after = "G_TRIPLE + NQ" if definition.full_frame else "NLEGS * G_STRIDE" if definition.asymmetric else \
        "G_TRIG + 4 * NT"
    return legs[:-1] + [f"#define G_WEIGHTS ({after})", "#define G_SIZE (G_WEIGHTS + NA)"]


def torsion_defines():
    """NOUT of a 3T2R platform (the kernel's layout and :data:`TORSION_OUTPUTS` after it) and the
    sensitivity below which the legs do not fix the rotation about the tool axis (pkm_torsion.c)."""
    return [f"#define NOUT (4 * DOF + 3 * NLEGS * NT + DOF * DOF + {TORSION_OUTPUTS})",
            f"#define TORSION_SENSITIVITY {TORSION_SENSITIVITY!r}"]


def geometry_size(n_legs, n_t, n_weights=0):
    """len(G) (the G_SIZE macro); ``n_weights``: NA for a redundant model (G_WEIGHTS), else 0."""
    return 15 * n_legs + 6 * n_t + n_t + 2 * n_t + n_legs * n_t + n_legs + 4 * n_t + n_weights


def generated_functions(c_text):
    """The generated straight-line functions of a ``model_functions.c`` text, in file order.

    They are the blocks codegen emits: ``static void NAME(...) {`` .. a line ``}``, NAME one of
    :data:`GENERATED_FUNCTIONS` or a leg helper (``_leg_wrench``, ``_leg_jrow_a3``, ...).
    """
    blocks, current = [], None
    for line in c_text.splitlines():
        if current is None:
            m = re.match(r"static void (\w+)\(", line)
            if m and (m.group(1) in GENERATED_FUNCTIONS or _LEG_HELPER.match(m.group(1))):
                current = [line]
            continue
        current.append(line)
        if line == "}":
            blocks.append("\n".join(current) + "\n")
            current = None
    return blocks


def kernel_file(name):
    """The text of ``pkm_dynamics/artifact/c/<name>`` (package data, next to the installed modules)."""
    return (resources.files("pkm_dynamics.artifact") / "c" / name).read_text(encoding="utf-8")


def pasted_text(name):
    """What a model's C file holds of ``artifact/c/<name>``: the text after its one ``#include "..."``
    line (that include, and the comment above it, serve compiling the file on its own)."""
    head, include, body = kernel_file(name).partition('\n#include "')
    if not include or "\n" not in body:
        raise RuntimeError(f"artifact/c/{name} has no #include line to paste after")
    return body.split("\n", 1)[1]


# the kernel's static pkm_core_* functions, and the artifact's exported ABI (pkm_evaluate,
# pkm_evaluate_packed, pkm_evaluate_batch, pkm_home, pkm_layout: what native.py binds)
KERNEL = pasted_text("pkm_kernel.c")
ARTIFACT_ABI = pasted_text("pkm_abi.c")
# the evaluator of full-frame legs (pkm_frame_* and the macros that hand the ABI its entry points)
FRAME_KERNEL = pasted_text("pkm_frame.c")


# around the kernel in a model of full-frame legs, whose coupling-point entry points it does not call
_UNUSED_ON = ('#if defined(__GNUC__)\n#pragma GCC diagnostic push\n#pragma GCC diagnostic ignored "-Wunused-function"\n'
              "#endif\n")
_UNUSED_OFF = "#if defined(__GNUC__)\n#pragma GCC diagnostic pop\n#endif\n"


def kernel_text(definition):
    """The evaluator text of a model of ``definition``: the kernel; for full-frame legs the frame
    evaluator after it (the kernel's own entry points unused there, and not warned about); for a
    3T2R platform (full-frame legs) also :data:`TORSION` after that; for
    actuation redundancy the kernel with its square pkm_core_evaluate renamed, followed by
    :data:`REDUNDANT`'s; for asymmetric PKMs the kernel between the two parts of ``pkm_asym.c``, after
    the generated :func:`asymmetric_leg_ik` (the kernel's own entry points unused there too); for
    actuation redundancy with full-frame or asymmetric legs :func:`redundant_legs_text`."""
    if dependent_torsion(definition.platform_dof):      # the frame evaluator's own evaluate unused there
        return _UNUSED_ON + KERNEL + FRAME_KERNEL + _UNUSED_OFF + TORSION
    if definition.full_frame and definition.asymmetric:
        return (asymmetric_leg_ik(definition) + ASYMMETRIC_FRAME_BEFORE + _UNUSED_ON + KERNEL + FRAME_KERNEL
                + _UNUSED_OFF + ASYMMETRIC_FRAME_AFTER)
    if definition.redundant and (definition.full_frame or definition.asymmetric):
        return redundant_legs_text(definition)
    if definition.full_frame:
        return _UNUSED_ON + KERNEL + _UNUSED_OFF + FRAME_KERNEL
    if definition.redundant:
        return ("#define pkm_core_evaluate pkm_core_evaluate_square\n" + KERNEL + "#undef pkm_core_evaluate\n"
                + REDUNDANT)
    if definition.asymmetric:
        return asymmetric_leg_ik(definition) + ASYMMETRIC_BEFORE + _UNUSED_ON + KERNEL + _UNUSED_OFF + ASYMMETRIC_AFTER
    return KERNEL


# the evaluate of a model with actuation redundancy (after the kernel: kernel_text)
_MARK = "/* ---- actuation redundancy"
REDUNDANT = _MARK + pasted_text("pkm_redundant.c").split("\n" + _MARK, 1)[1]


# the evaluator of asymmetric PKMs: the text before the kernel (the per-leg names the kernel's leg
# functions read from their view of G) and after it (the legs' views, the entry points)
_ASYMMETRIC_MARK = "/* ---- asymmetric PKMs"
ASYMMETRIC_BEFORE, ASYMMETRIC_AFTER = (_ASYMMETRIC_MARK + pasted_text("pkm_asym.c").split("\n" + _ASYMMETRIC_MARK, 1)[1]
                                       ).split('#include "pkm_kernel.c"\n', 1)


# the evaluator of asymmetric PKMs with full-frame legs: the text before the kernel and the full-frame
# evaluator (the per-leg names their leg functions read from their view of G) and after them
_ASYMMETRIC_FRAME_MARK = "/* ---- asymmetric full-frame legs"
ASYMMETRIC_FRAME_BEFORE, ASYMMETRIC_FRAME_AFTER = (
    _ASYMMETRIC_FRAME_MARK + pasted_text("pkm_asym_frame.c").split("\n" + _ASYMMETRIC_FRAME_MARK, 1)[1]
).split('#include "pkm_frame.c"\n', 1)


# the evaluate of a 3T2R platform (after the full-frame evaluator: kernel_text)
_TORSION_MARK = "/* ---- 3T2R platforms"
TORSION = _TORSION_MARK + pasted_text("pkm_torsion.c").split("\n" + _TORSION_MARK, 1)[1]


# actuation redundancy with full-frame or asymmetric legs: pkm_redundant.c's weighted efforts (its text
# up to its evaluate of square legs) and the evaluate of pkm_redundant_legs.c
_REDUNDANT_EVALUATE = "\n/* pkm_core_evaluate of the kernel"
if REDUNDANT.count(_REDUNDANT_EVALUATE) != 1:
    raise RuntimeError(f"artifact/c/pkm_redundant.c: expected one {_REDUNDANT_EVALUATE.strip()!r} after its efforts")
REDUNDANT_EFFORTS = REDUNDANT.split(_REDUNDANT_EVALUATE, 1)[0] + "\n"
_REDUNDANT_LEGS_MARK = "/* ---- actuation redundancy with full-frame or asymmetric legs"
REDUNDANT_LEGS = _REDUNDANT_LEGS_MARK + pasted_text("pkm_redundant_legs.c").split("\n" + _REDUNDANT_LEGS_MARK, 1)[1]


def redundant_legs_text(definition):
    """The evaluator text of actuation redundancy with full-frame or asymmetric legs: that legs'
    evaluator (its own evaluate unused, not warned about), then :data:`REDUNDANT_EFFORTS` and
    :data:`REDUNDANT_LEGS`, whose evaluate takes over pkm_core_evaluate."""
    if definition.full_frame and definition.asymmetric:
        raise RuntimeError(f"{definition.name}: no C evaluator of asymmetric full-frame legs with actuation redundancy")
    legs = (_UNUSED_ON + KERNEL + FRAME_KERNEL if definition.full_frame else
            asymmetric_leg_ik(definition) + ASYMMETRIC_BEFORE + _UNUSED_ON + KERNEL + ASYMMETRIC_AFTER)
    return legs + _UNUSED_OFF + "#undef pkm_core_evaluate\n" + REDUNDANT_EFFORTS + REDUNDANT_LEGS
