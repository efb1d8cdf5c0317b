"""C form of a generated model: the same CSE'd functions plus a small fixed evaluator.

The evaluator runs the whole single-state pipeline in C — leg IK (Newton with the generated
coupling-point Jacobian), the platform wrench, J_s^qa, its inverse with a condition check and
τ_a = J⁻ᵀ τ_s — so one state costs one foreign call. ``pkm_evaluate_batch`` walks N states,
warm-starting each from the previous solution (a trajectory). The NumPy module stays the
portable form; this library is an accelerator, built with the system C compiler when present.
"""

# EVALUATOR_VERSION: layout of pkm_evaluate's arguments (G, out, info) and status codes; native.py checks it
from ..compiler import (C_FILE, COMPILE_FLAGS, EVALUATOR_VERSION, SO_FILE, compile_library,  # noqa: F401
                        find_compiler)

_RUNTIME = r"""
static int invert(int n, const double *a, double *inv)
{
    double m[36];
    int i, j, k;
    for (i = 0; i < n * n; i++) { m[i] = a[i]; inv[i] = 0.0; }
    for (i = 0; i < n; i++) inv[i * n + i] = 1.0;
    for (k = 0; k < n; k++) {
        int p = k;
        double best = fabs(m[k * n + k]);
        for (i = k + 1; i < n; i++) if (fabs(m[i * n + k]) > best) { best = fabs(m[i * n + k]); p = i; }
        if (!(best > 0.0) || !isfinite(best)) return 0;
        if (p != k) for (j = 0; j < n; j++) {
            double t = m[k * n + j]; m[k * n + j] = m[p * n + j]; m[p * n + j] = t;
            t = inv[k * n + j]; inv[k * n + j] = inv[p * n + j]; inv[p * n + j] = t;
        }
        double d = 1.0 / m[k * n + k];
        for (j = 0; j < n; j++) { m[k * n + j] *= d; inv[k * n + j] *= d; }
        for (i = 0; i < n; i++) if (i != k) {
            double f = m[i * n + k];
            if (f != 0.0) for (j = 0; j < n; j++) { m[i * n + j] -= f * m[k * n + j]; inv[i * n + j] -= f * inv[k * n + j]; }
        }
    }
    return 1;
}

static double norm1(int n, const double *a)
{
    double best = 0.0;
    for (int c = 0; c < n; c++) {
        double s = 0.0;
        for (int r = 0; r < n; r++) s += fabs(a[r * n + c]);
        if (!(s <= best)) best = s;
    }
    return best;
}

/* det of a 2x2 or 3x3 matrix (row-major) */
static double det_small(int n, const double *b)
{
    if (n == 2) return b[0] * b[3] - b[1] * b[2];
    return b[0] * (b[4] * b[8] - b[5] * b[7]) - b[1] * (b[3] * b[8] - b[5] * b[6]) + b[2] * (b[3] * b[7] - b[4] * b[6]);
}

/* Branch signature of one leg solution (see pkm_dynamics/ik.py): bit 0 = det B > 0; bit 1 + m =
   (z_k x (x_K - o_k+1)) . z_k+1 > 0 for the m-th universal-joint pair k flagged in G_UPAIR.
   Frames from the MDH rows in G_CHAIN (the same loop as ik.chain_frames). */
static int branch_signature(const double *G, const double *q, const double *x, const double *b)
{
    int sig = det_small(NT, b) > 0.0 ? 1 : 0, m = 0;
    double rot[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, org[3] = {0, 0, 0}, z_prev[3] = {0, 0, 0};
    const double *chain = G + G_CHAIN, *upair = G + G_UPAIR;
    for (int j = 0; j < NT; j++) {
        const double *row = chain + 6 * j;    /* gamma b alpha d theta r */
        double cg = cos(row[0]), sg = sin(row[0]), ca = cos(row[2]), sa = sin(row[2]);
        double c[9] = {cg, -sg * ca, sg * sa, sg, cg * ca, -cg * sa, 0.0, sa, ca}, t[9];
        for (int i = 0; i < 3; i++) org[i] += rot[3 * i + 2] * row[1];
        for (int i = 0; i < 3; i++) for (int k = 0; k < 3; k++)
            t[3 * i + k] = rot[3 * i] * c[k] + rot[3 * i + 1] * c[3 + k] + rot[3 * i + 2] * c[6 + k];
        memcpy(rot, t, sizeof rot);
        for (int i = 0; i < 3; i++) org[i] += rot[3 * i] * row[3];
        double theta = row[4] + (JTYPE[j] == 0 ? q[j] : 0.0), r = row[5] + (JTYPE[j] == 1 ? q[j] : 0.0);
        double z[3] = {rot[2], rot[5], rot[8]};
        for (int i = 0; i < 3; i++) org[i] += z[i] * r;
        if (j > 0 && upair[j - 1] != 0.0) {
            double d[3] = {x[0] - org[0], x[1] - org[1], x[2] - org[2]};
            double n[3] = {z_prev[1] * d[2] - z_prev[2] * d[1], z_prev[2] * d[0] - z_prev[0] * d[2],
                           z_prev[0] * d[1] - z_prev[1] * d[0]};
            if (n[0] * z[0] + n[1] * z[1] + n[2] * z[2] > 0.0) sig += 2 << m;
            m++;
        }
        double ct = cos(theta), st = sin(theta);
        for (int i = 0; i < 3; i++) {
            double r0 = rot[3 * i], r1 = rot[3 * i + 1];
            rot[3 * i] = r0 * ct + r1 * st;
            rot[3 * i + 1] = r1 * ct - r0 * st;
        }
        memcpy(z_prev, z, sizeof z);
    }
    return sig;
}

/* Newton for one leg from q (updated in place). Returns 1 if converged, 0 if not, -1 if the
   first residual is not finite (an input too large). e0, b (free-row Jacobian), fk (x_K, J) and
   *res are those of the last linearisation. */
static int leg_newton(const double *P, const double *ra, const double *a, const double *target, double *q,
                      const double *opts, double *e0, double *b, double *fk, double *res)
{
    const double tol = opts[0], max_step = opts[3];
    const int max_iter = (int)opts[2];
    double binv[NT * NT], err[NT];
    *res = INFINITY;
    for (int it = 0; it < max_iter; it++) {
        leg_ik(q, P, fk);
        for (int k = 0; k < 3; k++) e0[k] = target[k] - a[k] - (ra[3 * k] * fk[0] + ra[3 * k + 1] * fk[1] + ra[3 * k + 2] * fk[2]);
        double s = 0.0;
        for (int r = 0; r < NT; r++) {
            int row = ROWS[r];
            err[r] = e0[row];
            s += err[r] * err[r];
            for (int c = 0; c < NT; c++)
                b[r * NT + c] = ra[3 * row] * fk[3 + c] + ra[3 * row + 1] * fk[3 + NT + c] + ra[3 * row + 2] * fk[3 + 2 * NT + c];
        }
        *res = sqrt(s);
        if (it == 0 && !isfinite(*res)) return -1;
        if (*res < tol) return 1;
        if (!invert(NT, b, binv)) return 0;
        double dq[NT], step = 0.0;
        for (int r = 0; r < NT; r++) {
            dq[r] = 0.0;
            for (int c = 0; c < NT; c++) dq[r] += binv[r * NT + c] * err[c];
            step += dq[r] * dq[r];
        }
        step = sqrt(step);
        if (!isfinite(step)) return 0;
        double scale = step > max_step ? max_step / step : 1.0;
        for (int r = 0; r < NT; r++) q[r] += scale * dq[r];
    }
    return 0;
}

/* IK of leg i into q (warm start in, solution out; limits are checked by the caller). Status and
   info as pkm_evaluate's. */
static int leg_solve(int i, const double *X, const double *pos, double *q, const double *P, const double *G,
                     const double *opts, double *info)
{
    const double plane_tol = opts[1], max_cond = opts[4];
    const double *ra = G + 15 * i, *a = G + 15 * i + 9, *p = G + 15 * i + 12;
    double target[3], fk[3 + 3 * NT], b[NT * NT], binv[NT * NT], e0[3], res;
    for (int k = 0; k < 3; k++) target[k] = pos[k] + X[3 * k] * p[0] + X[3 * k + 1] * p[1] + X[3 * k + 2] * p[2];
    info[0] = i;
    int ok = leg_newton(P, ra, a, target, q, opts, e0, b, fk, &res);
    if (ok < 0) { info[1] = res; return 5; }
    if (!ok) { info[1] = res; return 1; }
    for (int r = 0; r < 3 - NT; r++) if (fabs(e0[OTHER[r]]) > plane_tol) { info[1] = fabs(e0[OTHER[r]]); return 2; }
    if (!invert(NT, b, binv)) { info[1] = INFINITY; return 3; }
    double kappa = norm1(NT, b) * norm1(NT, binv);
    if (!(kappa <= max_cond)) { info[1] = kappa; return 3; }
    const int want = (int)G[G_BRANCH + i];
    int diff = branch_signature(G, q, fk, b) ^ want;
    if (diff) {          /* another assembly mode: once more from the home solution */
        double q2[NT];
        memcpy(q2, G + G_HOME + i * NT, sizeof q2);
        if (leg_newton(P, ra, a, target, q2, opts, e0, b, fk, &res) == 1 && branch_signature(G, q2, fk, b) == want
            && invert(NT, b, binv) && norm1(NT, b) * norm1(NT, binv) <= max_cond) {
            memcpy(q, q2, sizeof q2);
        } else {
            info[1] = diff;
            return 6;
        }
    }
    return 0;
}

/* out = [tau_a, q_a, qd_a, tau_s (DOF each), qd, qdd (NLEGS*NT each), J_s^qa (DOF*DOF), q (NLEGS*NT)].
   status: 0 ok, 1 IK did not converge, 2 coupling point off the motion plane, 3 leg singular,
   4 J_s^qa singular, 5 non-finite intermediate or result, 6 another assembly mode, 7 outside
   the joint limits. info = {leg or -1, residual / condition / differing branch bits / q_j,
   joint (status 7), violated bound (status 7)}. Q is updated only on success. Reentrant: all
   state is in the arguments. */
int pkm_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                 const double *opts, double *out, double *info)
{
    const double max_cond = opts[4];
    double qq[NLEGS * NT], pw[DOF + 2 * NLEGS * NT], jac[DOF * DOF], jinv[DOF * DOF];
    memcpy(qq, Q, sizeof qq);
    info[0] = -1.0; info[1] = 0.0; info[2] = -1.0; info[3] = 0.0;
    for (int i = 0; i < NLEGS; i++) {
        int status = leg_solve(i, X, pos, qq + i * NT, P, G, opts, info);
        if (status) return status;
    }
    info[0] = -1.0;
    platform_wrench(X, qq, P, pw);
    inverse_jacobian(X, qq, P, jac);
    if (!invert(DOF, jac, jinv)) { info[1] = INFINITY; return 4; }
    double kappa = norm1(DOF, jac) * norm1(DOF, jinv);
    info[1] = kappa;
    if (!(kappa <= max_cond)) return 4;
    for (int i = 0; i < NLEGS; i++)           /* joint limits, once the state is known to be regular */
        for (int j = 0; j < NT; j++) {
            const double lo = G[G_LIMITS + 2 * j], hi = G[G_LIMITS + 2 * j + 1], v = qq[i * NT + j];
            if (!(v >= lo && v <= hi)) { info[0] = i; info[1] = v; info[2] = j; info[3] = v > hi ? hi : lo; return 7; }
        }
    for (int i = 0; i < DOF; i++) {          /* tau_a = J^-T tau_s, q_a, qd_a = J s_dot */
        double s = 0.0, v = 0.0;
        for (int j = 0; j < DOF; j++) {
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
    for (int i = 0; i < NOUT; i++) if (!isfinite(out[i])) return 5;
    memcpy(Q, qq, sizeof qq);
    return 0;
}

int pkm_evaluate_batch(int n, const double *X, const double *pos, double *Q, const double *P, const double *G,
                       const double *opts, double *out, int *status, double *info)
{
    int failures = 0;
    for (int s = 0; s < n; s++) {
        status[s] = pkm_evaluate(X + 21 * s, pos + 3 * s, Q, P, G, opts, out + NOUT * s, info + NINFO * s);
        if (status[s]) failures++;
    }
    return failures;
}

int pkm_layout(int *dims)
{
    dims[0] = DOF; dims[1] = NLEGS; dims[2] = NT; dims[3] = NOUT; dims[4] = G_SIZE; dims[5] = NINFO;
    dims[6] = EVALUATOR_VERSION;
    return 0;
}
"""


def c_module(definition, functions):
    n, n_legs, n_t = definition.dof, len(definition.legs), definition.n_leg_joints
    rows = [i for i, c in enumerate("xyz") if c in definition.platform_dof]
    other = [i for i in range(3) if i not in rows] or [-1]
    twist = [9 + i for i in rows] + [12 + i for i, c in enumerate(("rx", "ry", "rz")) if c in definition.platform_dof]
    head = [
        f"/* Generated by pkm_dynamics for robot {definition.name} "
        f"(structure {definition.structure_sha256()[:16]}). Do not edit. */",
        "#include <math.h>", "#include <string.h>", "",
        f"#define DOF {n}", f"#define NLEGS {n_legs}", f"#define NT {n_t}",
        "#define NOUT (4 * DOF + 3 * NLEGS * NT + DOF * DOF)",
        "#define NINFO 4",
        f"#define EVALUATOR_VERSION {EVALUATOR_VERSION}",
        "/* G (values, see native.geometry_vector): per leg R_A (9), a (3), p_K (3); then the leg joints'",
        "   MDH rows (6 each), universal-pair flags (NT), limits (lo, hi per joint), the home solution",
        "   (NLEGS*NT) and the home branch signature per leg */",
        "#define G_CHAIN (15 * NLEGS)", "#define G_UPAIR (G_CHAIN + 6 * NT)", "#define G_LIMITS (G_UPAIR + NT)",
        "#define G_HOME (G_LIMITS + 2 * NT)", "#define G_BRANCH (G_HOME + NLEGS * NT)",
        "#define G_SIZE (G_BRANCH + NLEGS)",
        f"static const int ROWS[{len(rows)}] = {{{', '.join(map(str, rows))}}};",
        f"static const int OTHER[{len(other)}] = {{{', '.join(map(str, other))}}};",
        f"static const int JTYPE[{n_t}] = {{{', '.join('1' if j.type == 'P' else '0' for j in definition.chain[:n_t])}}};",
        f"static const int ACTIVE[{n_legs}] = {{{', '.join(str(leg.active_joint - 1) for leg in definition.legs)}}};",
        f"static const int TWIST[{n}] = {{{', '.join(map(str, twist))}}};", "",
    ]
    return "\n".join(head) + "\n" + "\n".join(functions) + _RUNTIME
