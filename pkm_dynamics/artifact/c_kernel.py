"""The one C evaluator of a generated model: the artifact's library and the exported C project.

The generated straight-line functions (``leg_ik``, ``platform_wrench``, ``inverse_jacobian``,
``dynamics_terms``, ``regressor``, leg helpers; generator/codegen.py) are wrapped by the fixed
pipeline below: leg IK by Newton with the generated coupling-point Jacobian (2x2/3x3 leg systems by
the adjugate, as ik.py's ``solve_small``), the plane and leg-condition checks, the branch signature
of the assembly mode (ik.py's module docstring), J_s^qa and its inverse with the condition check,
the joint limits, τ_a = J⁻ᵀ τ_s. Everything is reentrant: no globals (constant tables only), no
allocation, no I/O, bounded loops; the caller owns the warm start Q and the vectors P, G.

- :data:`KERNEL`: static functions ``pkm_core_*``; :data:`ARTIFACT_ABI`: ``pkm_evaluate``,
  ``pkm_evaluate_packed`` (the same, its pointers in one array), ``pkm_evaluate_batch``,
  ``pkm_home`` (the home solve of a value set, ``pkm_core_home``), ``pkm_layout``, the exported
  symbols native.py binds.
- csource.c_module emits ``layout_defines + generated functions + KERNEL + ARTIFACT_ABI``; the
  export (pkm_dynamics/export/c_project.py, a later stage) emits the same ``layout_defines`` and
  ``KERNEL`` with its public API instead of the ABI.

G (geometry vector, built by native.geometry_vector for the runtime, by the export's
values_update): per leg R_A (9), a (3), p_K (3); the leg joints' MDH rows (6 each: gamma b alpha d
theta r), universal-pair flags (NT), limits (lo, hi per joint, ±inf if none), the home solution
(NLEGS*NT), the home branch signature per leg, and cos/sin of the rows' constant angles (4 each:
cos gamma, sin gamma, cos alpha, sin alpha; pkm_core_pack_trig), so that the branch signature of
every call evaluates only the joint angles' cos/sin.

Per call each leg's free-row Jacobian B is inverted once (the adjugate, for the condition check
after Newton); that B⁻¹ goes on to the generated platform_wrench and inverse_jacobian (argument B,
NLEGS*NT*NT), which therefore contain no leg inverse of their own.
"""

import re

from pkm_dynamics.artifact.compiler import EVALUATOR_VERSION

# opts[] layout: IK tolerance, plane tolerance, max iterations, max step, max condition
OPTIONS = ("ik_tolerance", "plane_tolerance", "max_iterations", "max_step", "max_condition")
# kernel status codes (native.raise_status turns them into exceptions; the export's enum starts with them)
STATUS = {0: "OK", 1: "IK_NOT_CONVERGED", 2: "OFF_MOTION_SPACE", 3: "LEG_SINGULAR", 4: "PARALLEL_SINGULAR",
          5: "NONFINITE_RESULT", 6: "OTHER_ASSEMBLY_MODE", 7: "OUTSIDE_JOINT_LIMITS"}
NINFO = 5     # info = {leg or -1, residual / condition / branch bits / q_j, joint, bound, leg_ik evaluations}
GENERATED_FUNCTIONS = ("leg_ik", "platform_wrench", "inverse_jacobian", "dynamics_terms", "regressor",
                       "base_regressor")
_LEG_HELPER = re.compile(r"_leg_(wrench|jrow_a\d+|terms|regressor)(_\d+)?$")


def geometry_size(n_legs, n_t):
    """len(G) (the G_SIZE macro)."""
    return 15 * n_legs + 6 * n_t + n_t + 2 * n_t + n_legs * n_t + n_legs + 4 * n_t


def layout_defines(definition):
    """Macros and constant tables the kernel needs (sizes, G offsets, free rows, joint types)."""
    n, n_legs, n_t = definition.dof, len(definition.legs), definition.n_leg_joints
    rows = [i for i, c in enumerate("xyz") if c in definition.platform_dof]
    other = [i for i in range(3) if i not in rows] or [-1]
    twist = [9 + i for i in rows] + [12 + i for i, c in enumerate(("rx", "ry", "rz")) if c in definition.platform_dof]
    return "\n".join([
        f"#define DOF {n}", f"#define NLEGS {n_legs}", f"#define NT {n_t}",
        "#define NOUT (4 * DOF + 3 * NLEGS * NT + DOF * DOF)",
        f"#define NINFO {NINFO}", f"#define N_OTHER {3 - len(rows)}",
        f"#define EVALUATOR_VERSION {EVALUATOR_VERSION}",
        "#define G_CHAIN (15 * NLEGS)", "#define G_UPAIR (G_CHAIN + 6 * NT)", "#define G_LIMITS (G_UPAIR + NT)",
        "#define G_HOME (G_LIMITS + 2 * NT)", "#define G_BRANCH (G_HOME + NLEGS * NT)",
        "#define G_TRIG (G_BRANCH + NLEGS)", "#define G_SIZE (G_TRIG + 4 * NT)",
        f"static const int ROWS[{len(rows)}] = {{{', '.join(map(str, rows))}}};",
        f"static const int OTHER[{len(other)}] = {{{', '.join(map(str, other))}}};",
        f"static const int JTYPE[{n_t}] = {{{', '.join('1' if j.type == 'P' else '0' for j in definition.chain[:n_t])}}};",
        f"static const int ACTIVE[{n_legs}] = {{{', '.join(str(leg.active_joint - 1) for leg in definition.legs)}}};",
        f"static const int TWIST[{n}] = {{{', '.join(map(str, twist))}}};", ""])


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


_LINEAR_ALGEBRA = r"""
/* ---- evaluator kernel (pkm_dynamics/generator/c_kernel.py): reentrant, no globals, no allocation ---- */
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

/* 1 if b (NT x NT) is invertible with kappa_1 <= max_cond; *kappa gets the condition (inf if singular),
   binv the inverse (what the generated leg functions use: the leg's only inverse of the call). */
static int pkm_core_leg_regular(const double *b, double max_cond, double *kappa, double *binv)
{
    if (!pkm_core_invert_small(NT, b, binv)) { *kappa = HUGE_VAL; return 0; }
    *kappa = pkm_core_norm1(NT, b) * pkm_core_norm1(NT, binv);
    return *kappa <= max_cond;
}

/* det of a 2x2 or 3x3 matrix (row-major) */
static double pkm_core_det_small(int n, const double *b)
{
    if (n == 2) return b[0] * b[3] - b[1] * b[2];
    return b[0] * (b[4] * b[8] - b[5] * b[7]) - b[1] * (b[3] * b[8] - b[5] * b[6]) + b[2] * (b[3] * b[7] - b[4] * b[6]);
}

/* G_TRIG from the MDH rows in G_CHAIN: cos/sin of gamma and alpha, once per value set. */
static void pkm_core_pack_trig(double *G)
{
    int j;
    for (j = 0; j < NT; j++) {
        const double *row = G + G_CHAIN + 6 * j;
        double *t = G + G_TRIG + 4 * j;
        t[0] = cos(row[0]); t[1] = sin(row[0]); t[2] = cos(row[2]); t[3] = sin(row[2]);
    }
}
"""

_LEG_IK = r"""
/* Branch signature of one leg solution (see pkm_dynamics/ik.py): bit 0 = det B > 0; bit 1 + m =
   (z_k x (x_K - o_k+1)) . z_k+1 > 0 for the m-th universal-joint pair k flagged in G_UPAIR.
   Frames from the MDH rows in G_CHAIN and their constant cos/sin in G_TRIG (the same loop as
   ik.chain_frames), only up to the last flagged pair (the per-call cost: this runs on every leg
   solution). */
static int pkm_core_branch_signature(const double *G, const double *q, const double *x, const double *b)
{
    int sig = pkm_core_det_small(NT, b) > 0.0 ? 1 : 0, m = 0, last = -1, i, j, k;
    double rot[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, org[3] = {0, 0, 0}, z_prev[3] = {0, 0, 0};
    const double *chain = G + G_CHAIN, *upair = G + G_UPAIR;
    for (j = 1; j < NT; j++) if (upair[j - 1] != 0.0) last = j;
    for (j = 0; j <= last; j++) {
        const double *row = chain + 6 * j, *trig = G + G_TRIG + 4 * j;    /* gamma b alpha d theta r */
        const double cg = trig[0], sg = trig[1], ca = trig[2], sa = trig[3];
        const double c[9] = {cg, -sg * ca, sg * sa, sg, cg * ca, -cg * sa, 0.0, sa, ca};
        double t[9], z[3], theta, r, ct, st;
        for (i = 0; i < 3; i++) org[i] += rot[3 * i + 2] * row[1];
        for (i = 0; i < 3; i++) for (k = 0; k < 3; k++)
            t[3 * i + k] = rot[3 * i] * c[k] + rot[3 * i + 1] * c[3 + k] + rot[3 * i + 2] * c[6 + k];
        memcpy(rot, t, sizeof rot);
        for (i = 0; i < 3; i++) org[i] += rot[3 * i] * row[3];
        theta = row[4] + (JTYPE[j] == 0 ? q[j] : 0.0);
        r = row[5] + (JTYPE[j] == 1 ? q[j] : 0.0);
        z[0] = rot[2]; z[1] = rot[5]; z[2] = rot[8];
        for (i = 0; i < 3; i++) org[i] += z[i] * r;
        if (j > 0 && upair[j - 1] != 0.0) {
            const double d[3] = {x[0] - org[0], x[1] - org[1], x[2] - org[2]};
            const double n[3] = {z_prev[1] * d[2] - z_prev[2] * d[1], z_prev[2] * d[0] - z_prev[0] * d[2],
                                 z_prev[0] * d[1] - z_prev[1] * d[0]};
            if (n[0] * z[0] + n[1] * z[1] + n[2] * z[2] > 0.0) sig += 2 << m;
            m++;
        }
        if (j == last) break;                 /* the frames after the last pair are not needed */
        ct = cos(theta); st = sin(theta);
        for (i = 0; i < 3; i++) {
            const double r0 = rot[3 * i], r1 = rot[3 * i + 1];
            rot[3 * i] = r0 * ct + r1 * st;
            rot[3 * i + 1] = r1 * ct - r0 * st;
        }
        memcpy(z_prev, z, sizeof z);
    }
    return sig;
}

/* Newton for leg i from q (updated in place). Returns 1 if converged, 0 if not, -1 if the first
   residual is not finite (an input too large). e0, b (free-row Jacobian), fk (x_K, J) and *res
   are those of the last linearisation; info[4] counts the leg_ik evaluations. */
static int pkm_core_leg_newton(int i, const double *target, double *q, const double *P, const double *G,
                               const double *opts, double *e0, double *b, double *fk, double *res, double *info)
{
    const double *ra = G + 15 * i, *a = G + 15 * i + 9;
    const double tol = opts[0], max_step = opts[3];
    const int max_iter = opts[2] > 0.0 && opts[2] < 1000.0 ? (int)opts[2] : 0;
    double binv[NT * NT], err[NT];
    int it, k, r, c;
    *res = HUGE_VAL;
    for (it = 0; it < max_iter; it++) {
        double dq[NT], step = 0.0, s = 0.0, scale;
        leg_ik(q, P, fk);
        info[4] += 1.0;
        for (k = 0; k < 3; k++) e0[k] = target[k] - a[k] - (ra[3 * k] * fk[0] + ra[3 * k + 1] * fk[1] + ra[3 * k + 2] * fk[2]);
        for (r = 0; r < NT; r++) {
            const int row = ROWS[r];
            err[r] = e0[row];
            s += err[r] * err[r];
            for (c = 0; c < NT; c++)
                b[r * NT + c] = ra[3 * row] * fk[3 + c] + ra[3 * row + 1] * fk[3 + NT + c] + ra[3 * row + 2] * fk[3 + 2 * NT + c];
        }
        *res = sqrt(s);
        if (it == 0 && !(*res < HUGE_VAL)) return -1;     /* inf or NaN: an input too large */
        if (*res < tol) return 1;
        if (!pkm_core_invert_small(NT, b, binv)) return 0;
        for (r = 0; r < NT; r++) {
            dq[r] = 0.0;
            for (c = 0; c < NT; c++) dq[r] += binv[r * NT + c] * err[c];
            step += dq[r] * dq[r];
        }
        step = sqrt(step);
        if (!(step < HUGE_VAL)) return 0;
        scale = step > max_step ? max_step / step : 1.0;
        for (r = 0; r < NT; r++) q[r] += scale * dq[r];
    }
    return 0;
}

static void pkm_core_target(int i, const double *X, const double *pos, const double *G, double *target)
{
    const double *p = G + 15 * i + 12;
    int k;
    for (k = 0; k < 3; k++) target[k] = pos[k] + X[3 * k] * p[0] + X[3 * k + 1] * p[1] + X[3 * k + 2] * p[2];
}

/* Converged, on the motion plane and regular: 0, or the status with info[1] set; binv = b^-1. */
static int pkm_core_leg_checks(int ok, double res, const double *e0, const double *b, double max_cond, double plane_tol,
                               double *info, double *binv)
{
    double kappa;
    int r;
    if (ok < 0) { info[1] = res; return 5; }
    if (!ok) { info[1] = res; return 1; }
    for (r = 0; r < N_OTHER; r++) if (fabs(e0[OTHER[r]]) > plane_tol) { info[1] = fabs(e0[OTHER[r]]); return 2; }
    if (!pkm_core_leg_regular(b, max_cond, &kappa, binv)) { info[1] = kappa; return 3; }
    return 0;
}

/* IK of leg i into q (warm start in, solution out) in the home assembly mode of G; a solution in
   another mode is retried once from the home solution (ik.py LegSolver.solve). binv (NT x NT) gets
   the inverse of the free-row leg Jacobian at the solution. */
static int pkm_core_leg_solve(int i, const double *X, const double *pos, double *q, const double *P, const double *G,
                              const double *opts, double *info, double *binv)
{
    const double max_cond = opts[4];
    double target[3], fk[3 + 3 * NT], b[NT * NT], e0[3], res, kappa;
    int ok, status, diff, want = (int)G[G_BRANCH + i];
    pkm_core_target(i, X, pos, G, target);
    info[0] = i;
    ok = pkm_core_leg_newton(i, target, q, P, G, opts, e0, b, fk, &res, info);   /* sets res: call first */
    status = pkm_core_leg_checks(ok, res, e0, b, max_cond, opts[1], info, binv);
    if (status) return status;
    diff = pkm_core_branch_signature(G, q, fk, b) ^ want;
    if (diff) {          /* another assembly mode: once more from the home solution */
        double q2[NT];
        memcpy(q2, G + G_HOME + i * NT, sizeof q2);
        if (pkm_core_leg_newton(i, target, q2, P, G, opts, e0, b, fk, &res, info) == 1
            && pkm_core_branch_signature(G, q2, fk, b) == want && pkm_core_leg_regular(b, max_cond, &kappa, binv)) {
            memcpy(q, q2, sizeof q2);
        } else {
            info[1] = diff;
            return 6;
        }
    }
    return 0;
}

/* Status 7 if a leg joint of qq is outside [lo, hi] of G_LIMITS (info: leg, value, joint, bound). */
static int pkm_core_check_limits(const double *qq, const double *G, double *info)
{
    int i, j;
    for (i = 0; i < NLEGS; i++)
        for (j = 0; j < NT; j++) {
            const double lo = G[G_LIMITS + 2 * j], hi = G[G_LIMITS + 2 * j + 1], v = qq[i * NT + j];
            if (!(v >= lo && v <= hi)) { info[0] = i; info[1] = v; info[2] = j; info[3] = v > hi ? hi : lo; return 7; }
        }
    return 0;
}

/* Every leg from the warm start qq (overwritten), then the joint limits: 0 or the status. bi
   (NLEGS*NT*NT) gets the legs' B^-1 (the argument B of platform_wrench and inverse_jacobian). */
static int pkm_core_solve_legs(const double *X, const double *pos, double *qq, const double *P, const double *G,
                               const double *opts, double *info, double *bi)
{
    int i, status;
    for (i = 0; i < NLEGS; i++) {
        status = pkm_core_leg_solve(i, X, pos, qq + i * NT, P, G, opts, info, bi + i * NT * NT);
        if (status) return status;
    }
    info[0] = -1.0;
    return pkm_core_check_limits(qq, G, info);
}

/* The home assembly mode: Newton from the seed qq (NLEGS*NT, overwritten) at the pose (X, pos),
   any leg condition accepted; fills G_TRIG from G_CHAIN, writes the solution and its branch
   signatures into G_HOME and G_BRANCH of G, then checks the limits (as model.py's _home_ik; the
   artifact's pkm_home, the runtime's home solve). */
static int pkm_core_home(const double *X, const double *pos, double *qq, const double *P, double *G,
                         const double *opts, double *info)
{
    double target[3], fk[3 + 3 * NT], b[NT * NT], binv[NT * NT], e0[3], res;
    int i, status;
    pkm_core_pack_trig(G);
    for (i = 0; i < NLEGS; i++) {
        double *q = qq + i * NT;
        pkm_core_target(i, X, pos, G, target);
        info[0] = i;
        const int ok = pkm_core_leg_newton(i, target, q, P, G, opts, e0, b, fk, &res, info);
        status = pkm_core_leg_checks(ok, res, e0, b, HUGE_VAL, opts[1], info, binv);
        if (status) return status;
        memcpy(G + G_HOME + i * NT, q, sizeof(double) * NT);
        G[G_BRANCH + i] = pkm_core_branch_signature(G, q, fk, b);
    }
    info[0] = -1.0;
    return pkm_core_check_limits(qq, G, info);
}
"""

_EVALUATE = r"""
/* J_s^qa at the solved legs (bi: their B^-1) and its inverse with the condition check (status 4). */
static int pkm_core_jacobian(const double *X, const double *qq, const double *bi, const double *P, const double *opts,
                             double *jac, double *jinv, double *info)
{
    double kappa;
    inverse_jacobian(X, qq, bi, P, jac);
    if (!pkm_core_invert(DOF, jac, jinv)) { info[1] = HUGE_VAL; return 4; }
    kappa = pkm_core_norm1(DOF, jac) * pkm_core_norm1(DOF, jinv);
    info[1] = kappa;
    return kappa <= opts[4] ? 0 : 4;
}

/* One state: X = [R row-major, v, w, a, dw] (21), pos (3), Q warm start (NLEGS*NT, updated only on
   success), P parameters, G geometry (module docstring of c_kernel.py), opts (5).
   out = [tau_a, q_a, qd_a, tau_s (DOF each), qd, qdd (NLEGS*NT each), J_s^qa (DOF*DOF), q (NLEGS*NT)].
   status: 0 ok, 1 IK did not converge, 2 coupling point off the motion plane, 3 leg singular,
   4 J_s^qa singular, 5 non-finite intermediate or result, 6 another assembly mode, 7 outside
   the joint limits (checked once the state is known to be regular). info (NINFO) = {leg or -1,
   residual / condition / differing branch bits / q_j, joint (7), violated bound (7), leg_ik
   evaluations}. */
static int pkm_core_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                             const double *opts, double *out, double *info)
{
    double qq[NLEGS * NT], bi[NLEGS * NT * NT], pw[DOF + 2 * NLEGS * NT], jac[DOF * DOF], jinv[DOF * DOF];
    int i, j, status;
    memcpy(qq, Q, sizeof qq);
    info[0] = -1.0; info[1] = 0.0; info[2] = -1.0; info[3] = 0.0; info[4] = 0.0;
    for (i = 0; i < NLEGS; i++) {
        status = pkm_core_leg_solve(i, X, pos, qq + i * NT, P, G, opts, info, bi + i * NT * NT);
        if (status) return status;
    }
    info[0] = -1.0;
    platform_wrench(X, qq, bi, P, pw);
    status = pkm_core_jacobian(X, qq, bi, P, opts, jac, jinv, info);
    if (status) return status;
    status = pkm_core_check_limits(qq, G, info);
    if (status) return status;
    for (i = 0; i < DOF; i++) {          /* tau_a = J^-T tau_s, q_a, qd_a = J s_dot */
        double s = 0.0, v = 0.0;
        for (j = 0; j < DOF; j++) {
            s += jinv[j * DOF + i] * pw[j];
            v += jac[i * DOF + j] * X[TWIST[j]];
        }
        out[i] = s;
        out[DOF + i] = qq[i * NT + ACTIVE[i]];
        out[2 * DOF + i] = v;
    }
    memcpy(out + 3 * DOF, pw, sizeof pw);
    memcpy(out + 4 * DOF + 2 * NLEGS * NT, jac, sizeof jac);
    memcpy(out + 4 * DOF + 2 * NLEGS * NT + DOF * DOF, qq, sizeof qq);
    for (i = 0; i < NOUT; i++) if (!(fabs(out[i]) < HUGE_VAL)) return 5;
    memcpy(Q, qq, sizeof qq);
    return 0;
}
"""

KERNEL = _LINEAR_ALGEBRA + _LEG_IK + _EVALUATE

ARTIFACT_ABI = r"""
/* ---- the artifact's exported ABI (bound by pkm_dynamics/native.py) ---- */
int pkm_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                 const double *opts, double *out, double *info)
{
    return pkm_core_evaluate(X, pos, Q, P, G, opts, out, info);
}

/* pkm_evaluate with its eight pointers in one array a (x, pos, Q, P, G, opts, out, info): a foreign
   call from Python converts one argument instead of eight (native.Workspace keeps a). */
int pkm_evaluate_packed(double *const *a)
{
    return pkm_core_evaluate(a[0], a[1], a[2], a[3], a[4], a[5], a[6], a[7]);
}

int pkm_evaluate_batch(int n, const double *X, const double *pos, double *Q, const double *P, const double *G,
                       const double *opts, double *out, int *status, double *info)
{
    int failures = 0, s;
    for (s = 0; s < n; s++) {
        status[s] = pkm_core_evaluate(X + 21 * s, pos + 3 * s, Q, P, G, opts, out + NOUT * s, info + NINFO * s);
        if (status[s]) failures++;
    }
    return failures;
}

/* The home assembly mode of a value set (model.py's Model, once per set of values): pkm_core_home on the
   caller's G, whose G_TRIG, G_HOME and G_BRANCH it writes; X (9: the home rotation row-major), pos
   (3), qq the ik_seed per leg in, the home solution out; info as pkm_evaluate's. */
int pkm_home(const double *X, const double *pos, double *qq, const double *P, double *G, const double *opts,
             double *info)
{
    info[0] = -1.0; info[1] = 0.0; info[2] = -1.0; info[3] = 0.0; info[4] = 0.0;
    return pkm_core_home(X, pos, qq, P, G, opts, info);
}

int pkm_layout(int *dims)
{
    dims[0] = DOF; dims[1] = NLEGS; dims[2] = NT; dims[3] = NOUT; dims[4] = G_SIZE; dims[5] = NINFO;
    dims[6] = EVALUATOR_VERSION;
    return 0;
}
"""
