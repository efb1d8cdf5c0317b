"""The one C evaluator of a generated model, shared by the artifact's library and the export.

The generated straight-line functions (``leg_ik``, ``platform_wrench``, ``inverse_jacobian``,
``dynamics_terms``, ``regressor``, leg helpers; generator/codegen.py) are wrapped by the fixed
pipeline below: leg IK by Newton with the generated coupling-point Jacobian, the leg and J_s^qa
condition checks, τ_a = J⁻ᵀ τ_s. Everything here is reentrant: no globals (only constant tables),
no allocation, no I/O, bounded loops; the caller owns the warm start Q.

- :func:`core_source` is the kernel (static functions, prefix ``pkm_core_``), used by both.
- :func:`artifact_runtime` adds the artifact's exported ABI (``pkm_evaluate``, ``pkm_evaluate_batch``,
  ``pkm_layout``, the one native.py binds); :func:`artifact_c_module` is the whole
  ``model_functions.c`` (what generator/csource.py's ``c_module`` returns).
"""

import re

# opts[] layout of the kernel: IK tolerance, plane tolerance, max iterations, max step, max condition
OPTIONS = ("ik_tolerance", "plane_tolerance", "max_iterations", "max_step", "max_condition")
# kernel status codes (out of pkm_core_evaluate); the export's enum starts with the same numbers.
# 6 and 7 are reserved for the kernel's joint-limit and assembly-mode checks (runtime's issue-8 work).
STATUS = {0: "OK", 1: "IK_NOT_CONVERGED", 2: "OFF_MOTION_SPACE", 3: "LEG_SINGULAR", 4: "PARALLEL_SINGULAR",
          5: "NONFINITE_RESULT", 6: "OUTSIDE_JOINT_LIMITS", 7: "OTHER_ASSEMBLY_MODE"}
GENERATED_FUNCTIONS = ("leg_ik", "platform_wrench", "inverse_jacobian", "dynamics_terms", "regressor",
                       "base_regressor")
_LEG_HELPER = re.compile(r"_leg_(wrench|jrow_a\d+|terms|regressor)(_\d+)?$")


def layout_defines(definition):
    """Macros and tables the kernel needs (sizes and the free translational rows)."""
    n, n_legs, n_t = definition.dof, len(definition.legs), definition.n_leg_joints
    rows = [i for i, c in enumerate("xyz") if c in definition.platform_dof]
    other = [i for i in range(3) if i not in rows] or [-1]
    return "\n".join([
        f"#define DOF {n}", f"#define NLEGS {n_legs}", f"#define NT {n_t}",
        "#define NOUT (2 * DOF + 3 * NLEGS * NT + DOF * DOF)",
        f"#define N_OTHER {3 - len(rows)}",
        f"static const int ROWS[{len(rows)}] = {{{', '.join(map(str, rows))}}};",
        f"static const int OTHER[{len(other)}] = {{{', '.join(map(str, other))}}};", ""])


_KERNEL = r"""
/* ---- evaluator kernel (pkm_dynamics/export/c_core.py): reentrant, no globals, no allocation ---- */
static int pkm_core_invert(int n, const double *a, double *inv)
{
    double m[36];
    int i, j, k;
    for (i = 0; i < n * n; i++) { m[i] = a[i]; inv[i] = 0.0; }
    for (i = 0; i < n; i++) inv[i * n + i] = 1.0;
    for (k = 0; k < n; k++) {
        int p = k;
        double best = fabs(m[k * n + k]), d;
        for (i = k + 1; i < n; i++) if (fabs(m[i * n + k]) > best) { best = fabs(m[i * n + k]); p = i; }
        if (!(best > 0.0) || !(best < HUGE_VAL)) return 0;
        if (p != k) for (j = 0; j < n; j++) {
            double t = m[k * n + j]; m[k * n + j] = m[p * n + j]; m[p * n + j] = t;
            t = inv[k * n + j]; inv[k * n + j] = inv[p * n + j]; inv[p * n + j] = t;
        }
        d = 1.0 / m[k * n + k];
        for (j = 0; j < n; j++) { m[k * n + j] *= d; inv[k * n + j] *= d; }
        for (i = 0; i < n; i++) if (i != k) {
            double f = m[i * n + k];
            if (f != 0.0) for (j = 0; j < n; j++) { m[i * n + j] -= f * m[k * n + j]; inv[i * n + j] -= f * inv[k * n + j]; }
        }
    }
    return 1;
}

/* 2x2 / 3x3 inverse by the adjugate (as ik.py's solve_small), the leg Jacobians' case: a third of
   the Gauss-Jordan operations. 0 if singular or not finite. */
static int pkm_core_invert_small(int n, const double *a, double *inv)
{
    double det, d;
    int i;
    if (n == 2) {
        det = a[0] * a[3] - a[1] * a[2];
        inv[0] = a[3]; inv[1] = -a[1]; inv[2] = -a[2]; inv[3] = a[0];
    } else if (n == 3) {
        inv[0] = a[4] * a[8] - a[5] * a[7]; inv[1] = a[2] * a[7] - a[1] * a[8]; inv[2] = a[1] * a[5] - a[2] * a[4];
        inv[3] = a[5] * a[6] - a[3] * a[8]; inv[4] = a[0] * a[8] - a[2] * a[6]; inv[5] = a[2] * a[3] - a[0] * a[5];
        inv[6] = a[3] * a[7] - a[4] * a[6]; inv[7] = a[1] * a[6] - a[0] * a[7]; inv[8] = a[0] * a[4] - a[1] * a[3];
        det = a[0] * inv[0] + a[1] * inv[3] + a[2] * inv[6];
    } else {
        return pkm_core_invert(n, a, inv);
    }
    if (!(fabs(det) > 0.0) || !(fabs(det) < HUGE_VAL)) return 0;
    d = 1.0 / det;
    for (i = 0; i < n * n; i++) inv[i] *= d;
    return 1;
}

static double pkm_core_norm1(int n, const double *a)
{
    double best = 0.0;
    int r, c;
    for (c = 0; c < n; c++) {
        double s = 0.0;
        for (r = 0; r < n; r++) s += fabs(a[r * n + c]);
        if (!(s <= best)) best = s;
    }
    return best;
}

/* Newton for every leg from the warm start qq (overwritten with the solution), then the checks.
   Returns 0 or the status (1 IK, 2 off the motion space, 3 leg singular);
   info = {leg, residual or condition, number of leg_ik evaluations (all legs)}. */
static int pkm_core_solve_legs(const double *X, const double *pos, double *qq, const double *P, const double *G,
                               const double *opts, double *info)
{
    const double tol = opts[0], plane_tol = opts[1], max_step = opts[3], max_cond = opts[4];
    const int max_iter = opts[2] > 0.0 && opts[2] < 1000.0 ? (int)opts[2] : 0;
    int i, k, r, c, it;
    info[2] = 0.0;
    for (i = 0; i < NLEGS; i++) {
        const double *ra = G + 15 * i, *a = G + 15 * i + 9, *p = G + 15 * i + 12;
        double *q = qq + i * NT;
        double target[3], fk[3 + 3 * NT], b[NT * NT], binv[NT * NT], err[NT], e0[3], res = HUGE_VAL, kappa;
        int ok = 0;
        for (k = 0; k < 3; k++) target[k] = pos[k] + X[3 * k] * p[0] + X[3 * k + 1] * p[1] + X[3 * k + 2] * p[2];
        for (it = 0; it < max_iter; it++) {
            double dq[NT], step = 0.0, scale;
            leg_ik(q, P, fk);
            info[2] += 1.0;
            for (k = 0; k < 3; k++) e0[k] = target[k] - a[k] - (ra[3 * k] * fk[0] + ra[3 * k + 1] * fk[1] + ra[3 * k + 2] * fk[2]);
            res = 0.0;
            for (r = 0; r < NT; r++) {
                int row = ROWS[r];
                err[r] = e0[row];
                res += err[r] * err[r];
                for (c = 0; c < NT; c++)
                    b[r * NT + c] = ra[3 * row] * fk[3 + c] + ra[3 * row + 1] * fk[3 + NT + c] + ra[3 * row + 2] * fk[3 + 2 * NT + c];
            }
            res = sqrt(res);
            if (res < tol) { ok = 1; break; }
            if (!pkm_core_invert_small(NT, b, binv)) break;
            for (r = 0; r < NT; r++) {
                dq[r] = 0.0;
                for (c = 0; c < NT; c++) dq[r] += binv[r * NT + c] * err[c];
                step += dq[r] * dq[r];
            }
            step = sqrt(step);
            if (!(step < HUGE_VAL)) break;
            scale = step > max_step ? max_step / step : 1.0;
            for (r = 0; r < NT; r++) q[r] += scale * dq[r];
        }
        info[0] = i;
        if (!ok) { info[1] = res; return 1; }
        for (r = 0; r < N_OTHER; r++) if (fabs(e0[OTHER[r]]) > plane_tol) { info[1] = fabs(e0[OTHER[r]]); return 2; }
        if (!pkm_core_invert_small(NT, b, binv)) { info[1] = HUGE_VAL; return 3; }
        kappa = pkm_core_norm1(NT, b) * pkm_core_norm1(NT, binv);
        if (!(kappa <= max_cond)) { info[1] = kappa; return 3; }
    }
    info[0] = -1.0;
    return 0;
}

/* J_s^qa at the solved legs and its inverse with the condition check (status 4). */
static int pkm_core_jacobian(const double *X, const double *qq, const double *P, const double *opts,
                             double *jac, double *jinv, double *info)
{
    double kappa;
    inverse_jacobian(X, qq, P, jac);
    if (!pkm_core_invert(DOF, jac, jinv)) { info[1] = HUGE_VAL; return 4; }
    kappa = pkm_core_norm1(DOF, jac) * pkm_core_norm1(DOF, jinv);
    info[1] = kappa;
    return kappa <= opts[4] ? 0 : 4;
}

/* One state: X = [R row-major, v, w, a, dw] (21), pos (3), Q warm start (NLEGS*NT, updated only on
   success), P parameters, G per leg [R_A (9), a (3), p (3)], opts (5).
   out = [tau_a (DOF), tau_s (DOF), qd, qdd (NLEGS*NT each), J_s^qa (DOF*DOF), q (NLEGS*NT)].
   status: 0 ok, 1 IK did not converge, 2 coupling point off the motion space, 3 leg singular,
   4 J_s^qa singular, 5 non-finite result; info = {leg or -1, residual or condition, leg_ik
   evaluations}. */
static int pkm_core_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                             const double *opts, double *out, double *info)
{
    double qq[NLEGS * NT], pw[DOF + 2 * NLEGS * NT], jac[DOF * DOF], jinv[DOF * DOF];
    int i, j, status;
    memcpy(qq, Q, sizeof qq);
    info[0] = -1.0; info[1] = 0.0;
    status = pkm_core_solve_legs(X, pos, qq, P, G, opts, info);
    if (status) return status;
    platform_wrench(X, qq, P, pw);
    status = pkm_core_jacobian(X, qq, P, opts, jac, jinv, info);
    if (status) return status;
    for (i = 0; i < DOF; i++) {          /* tau_a = J^-T tau_s */
        double s = 0.0;
        for (j = 0; j < DOF; j++) s += jinv[j * DOF + i] * pw[j];
        out[i] = s;
    }
    memcpy(out + DOF, pw, sizeof pw);
    memcpy(out + 2 * DOF + 2 * NLEGS * NT, jac, sizeof jac);
    memcpy(out + 2 * DOF + 2 * NLEGS * NT + DOF * DOF, qq, sizeof qq);
    for (i = 0; i < NOUT; i++) if (!(fabs(out[i]) < HUGE_VAL)) return 5;
    memcpy(Q, qq, sizeof qq);
    return 0;
}
"""

_ARTIFACT_ABI = r"""
/* ---- the artifact's exported ABI (bound by pkm_dynamics/native.py) ---- */
int pkm_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                 const double *opts, double *out, double *info)
{
    double full[3];
    int status = pkm_core_evaluate(X, pos, Q, P, G, opts, out, full);
    info[0] = full[0]; info[1] = full[1];
    return status;
}

int pkm_evaluate_batch(int n, const double *X, const double *pos, double *Q, const double *P, const double *G,
                       const double *opts, double *out, int *status, double *info)
{
    int failures = 0, s;
    for (s = 0; s < n; s++) {
        status[s] = pkm_evaluate(X + 21 * s, pos + 3 * s, Q, P, G, opts, out + NOUT * s, info + 2 * s);
        if (status[s]) failures++;
    }
    return failures;
}

int pkm_layout(int *dims)
{
    dims[0] = DOF; dims[1] = NLEGS; dims[2] = NT; dims[3] = NOUT;
    return 0;
}
"""


def core_source():
    """The kernel's C text (needs layout_defines() and the generated functions before it)."""
    return _KERNEL


def artifact_runtime():
    """Kernel + the artifact ABI: the replacement of csource.py's ``_RUNTIME``."""
    return _KERNEL + _ARTIFACT_ABI


def artifact_c_module(definition, functions):
    """The whole ``model_functions.c`` of an artifact, built from the shared pieces."""
    head = [f"/* Generated by pkm_dynamics for robot {definition.name} "
            f"(structure {definition.structure_sha256()[:16]}). Do not edit. */",
            "#include <math.h>", "#include <string.h>", "", layout_defines(definition)]
    return "\n".join(head) + "\n" + "\n".join(functions) + artifact_runtime()


def generated_functions(c_text):
    """The generated straight-line functions of a ``model_functions.c`` text, in file order.

    They are the blocks codegen emits: ``static void NAME(...) {`` .. a line ``}``, NAME one of
    :data:`GENERATED_FUNCTIONS` or a leg helper (``_leg_wrench``, ``_leg_jrow_a3``, ...).
    """
    blocks, lines, current = [], c_text.splitlines(), None
    for line in lines:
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
