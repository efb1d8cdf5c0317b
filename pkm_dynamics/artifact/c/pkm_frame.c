/* pkm_frame.c: the evaluator of full-frame legs (docs/robot-definition.md, coupling_euler), the C
   form of pkm_dynamics/kinematics/full_frame.py. A model of such legs pastes it after the kernel
   (pkm_kernel.c), whose linear algebra, J_s^qa step and joint-limit check it uses; the kernel's
   coupling-point entry points stay unused in such a model, and the macros at the end point the
   file that follows (the artifact's ABI, pkm_abi.c) at this file's entry points instead.

   Per leg the IK solves all NQ chain joints for the position of B_i and the orientation of the
   last chain frame: Gauss-Newton on the 6 rows [x_B(q) - x_B*; log(R* R(q)^T)] (frame 0), with
   least-squares steps from a Householder QR of the 6 x NQ frame Jacobian J_B, the step limit,
   tolerance and iteration count of opts. At the solution J_B^+ (NQ x 6, row-major) goes to the
   generated functions (argument B, NLEGS * 6 * NQ), kappa_1 = |J_B|_1 |J_B^+|_1 is checked, and the
   branch signature (elbow, universal-joint and spherical-coupling bits flagged in G_ELBOW, G_UPAIR,
   G_TRIPLE) must equal the home one, else one retry from the home solution. The layout of G is
   in pkm_dynamics/artifact/c_kernel.py (frame_layout_defines).

   The text after the #include line below is pasted verbatim into a model's C file; the include
   is there to compile this file on its own (see pkm_kernel.h). */
#include "pkm_kernel.c"

/* ---- full-frame legs (pkm_dynamics/artifact/c/pkm_frame.c): reentrant, no globals, no allocation ---- */
#if !defined(NQ) || !defined(G_CROT) || !defined(G_ELBOW) || !defined(G_TRIPLE)
#error "define the full-frame layout (pkm_dynamics/artifact/c_kernel.py frame_layout_defines) before pkm_frame.c"
#endif

/* G_TRIG of all NQ chain rows (cos/sin of gamma and alpha), once per value set. */
static void pkm_frame_pack_trig(double *G)
{
    int j;
    for (j = 0; j < NQ; j++) {
        const double *row = G + G_CHAIN + 6 * j;
        double *t = G + G_TRIG + 4 * j;
        t[0] = cos(row[0]); t[1] = sin(row[0]); t[2] = cos(row[2]); t[3] = sin(row[2]);
    }
}

/* z axes and origins (3 per frame) of the MDH frames 1..NQ in the leg base frame at q, and the last
   frame's rotation (row-major): the loop of kinematics/chain.py chain_transforms. */
static void pkm_frame_chain(const double *G, const double *q, double *axes, double *origins, double *rot)
{
    double org[3] = {0.0, 0.0, 0.0};
    int i, j, k;
    for (i = 0; i < 9; i++) rot[i] = i % 4 == 0 ? 1.0 : 0.0;
    for (j = 0; j < NQ; j++) {
        const double *row = G + G_CHAIN + 6 * j, *trig = G + G_TRIG + 4 * j;    /* gamma b alpha d theta r */
        const double cg = trig[0], sg = trig[1], ca = trig[2], sa = trig[3];
        const double c[9] = {cg, -sg * ca, sg * sa, sg, cg * ca, -cg * sa, 0.0, sa, ca};
        const double theta = row[4] + (JTYPE[j] == 0 ? q[j] : 0.0), r = row[5] + (JTYPE[j] == 1 ? q[j] : 0.0);
        const double ct = cos(theta), st = sin(theta);
        double t[9];
        for (i = 0; i < 3; i++) org[i] += rot[3 * i + 2] * row[1];
        for (i = 0; i < 3; i++) for (k = 0; k < 3; k++)
            t[3 * i + k] = rot[3 * i] * c[k] + rot[3 * i + 1] * c[3 + k] + rot[3 * i + 2] * c[6 + k];
        memcpy(rot, t, sizeof t);
        for (i = 0; i < 3; i++) org[i] += rot[3 * i] * row[3] + rot[3 * i + 2] * r;
        for (i = 0; i < 3; i++) {
            const double r0 = rot[3 * i], r1 = rot[3 * i + 1];
            rot[3 * i] = r0 * ct + r1 * st;
            rot[3 * i + 1] = r1 * ct - r0 * st;
            axes[3 * j + i] = rot[3 * i + 2];
            origins[3 * j + i] = org[i];
        }
    }
}

/* Axis-angle vector of the rotation matrix r (row-major), as full_frame.py's rotation_log. */
static void pkm_frame_rotation_log(const double *r, double *out)
{
    double c = (r[0] + r[4] + r[8] - 1.0) / 2.0, s, f;
    const double v[3] = {(r[7] - r[5]) / 2.0, (r[2] - r[6]) / 2.0, (r[3] - r[1]) / 2.0};
    int i;
    c = c > 1.0 ? 1.0 : (c < -1.0 ? -1.0 : c);
    s = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    f = s < 1e-300 ? 0.0 : atan2(s, c) / s;
    for (i = 0; i < 3; i++) out[i] = v[i] * f;
}

/* The 6 residual rows err and their Jacobian jac (6 x NQ), frame 0, of leg i at q for the target
   (tp: B_i, tr: the last frame's orientation, row-major); axes and origins of the frames (frame A). */
static void pkm_frame_linearise(int i, const double *G, const double *tp, const double *tr, const double *q,
                                double *err, double *jac, double *axes, double *origins)
{
    const double *ra = G + 15 * i, *a = G + 15 * i + 9, *b = origins + 3 * (NT - 1);
    double rot[9], r0[9], rel[9], col[6];
    int j, k, l;
    pkm_frame_chain(G, q, axes, origins, rot);
    for (k = 0; k < 3; k++) {
        err[k] = tp[k] - a[k] - (ra[3 * k] * b[0] + ra[3 * k + 1] * b[1] + ra[3 * k + 2] * b[2]);
        for (l = 0; l < 3; l++) r0[3 * k + l] = ra[3 * k] * rot[l] + ra[3 * k + 1] * rot[3 + l] + ra[3 * k + 2] * rot[6 + l];
    }
    for (k = 0; k < 3; k++) for (l = 0; l < 3; l++)      /* R* R(q)^T */
        rel[3 * k + l] = tr[3 * k] * r0[3 * l] + tr[3 * k + 1] * r0[3 * l + 1] + tr[3 * k + 2] * r0[3 * l + 2];
    pkm_frame_rotation_log(rel, err + 3);
    for (j = 0; j < NQ; j++) {
        const double *z = axes + 3 * j, *o = origins + 3 * j;
        if (JTYPE[j] == 0) {
            const double d[3] = {b[0] - o[0], b[1] - o[1], b[2] - o[2]};
            col[0] = z[1] * d[2] - z[2] * d[1]; col[1] = z[2] * d[0] - z[0] * d[2]; col[2] = z[0] * d[1] - z[1] * d[0];
            col[3] = z[0]; col[4] = z[1]; col[5] = z[2];
        } else {
            col[0] = z[0]; col[1] = z[1]; col[2] = z[2]; col[3] = 0.0; col[4] = 0.0; col[5] = 0.0;
        }
        for (k = 0; k < 3; k++) {
            jac[k * NQ + j] = ra[3 * k] * col[0] + ra[3 * k + 1] * col[1] + ra[3 * k + 2] * col[2];
            jac[(3 + k) * NQ + j] = ra[3 * k] * col[3] + ra[3 * k + 1] * col[4] + ra[3 * k + 2] * col[5];
        }
    }
}

/* J^+ (NQ x 6, row-major) of a 6 x NQ matrix by Householder QR (J = Q R, J^+ = R^-1 Q^T): 1, or 0
   if J is rank-deficient (a diagonal of R at or below 6 eps of the largest, as numpy's matrix_rank
   threshold) or not finite. */
static int pkm_frame_pinv(const double *jac, double *pinv)
{
    double a[6 * NQ], qt[36], rmax = 0.0;
    int i, j, k;
    memcpy(a, jac, sizeof a);
    for (i = 0; i < 36; i++) qt[i] = i % 7 == 0 ? 1.0 : 0.0;
    for (k = 0; k < NQ; k++) {
        double norm = 0.0, alpha, v[6], vv = 0.0;
        for (i = k; i < 6; i++) norm += a[i * NQ + k] * a[i * NQ + k];
        norm = sqrt(norm);
        alpha = a[k * NQ + k] > 0.0 ? -norm : norm;
        for (i = k; i < 6; i++) v[i] = a[i * NQ + k];
        v[k] -= alpha;
        for (i = k; i < 6; i++) vv += v[i] * v[i];
        if (!(vv < HUGE_VAL)) return 0;
        if (vv > 0.0) {                        /* a <- H a, qt <- H qt with H = I - 2 v v^T / v^T v */
            for (j = k; j < NQ; j++) {
                double s = 0.0;
                for (i = k; i < 6; i++) s += v[i] * a[i * NQ + j];
                for (i = k; i < 6; i++) a[i * NQ + j] -= 2.0 * s / vv * v[i];
            }
            for (j = 0; j < 6; j++) {
                double s = 0.0;
                for (i = k; i < 6; i++) s += v[i] * qt[i * 6 + j];
                for (i = k; i < 6; i++) qt[i * 6 + j] -= 2.0 * s / vv * v[i];
            }
        }
        if (fabs(a[k * NQ + k]) > rmax) rmax = fabs(a[k * NQ + k]);
    }
    for (k = 0; k < NQ; k++) if (!(fabs(a[k * NQ + k]) > 6.0 * 2.220446049250313e-16 * rmax)) return 0;
    for (j = 0; j < 6; j++)                     /* back substitution R x = (Q^T)_j */
        for (k = NQ - 1; k >= 0; k--) {
            double s = qt[k * 6 + j];
            for (i = k + 1; i < NQ; i++) s -= a[k * NQ + i] * pinv[i * 6 + j];
            pinv[k * 6 + j] = s / a[k * NQ + k];
        }
    return 1;
}

/* kappa_1 = |J|_1 |J^+|_1 of the 6 x NQ jac (HUGE_VAL if rank-deficient); pinv = J^+. */
static double pkm_frame_condition(const double *jac, double *pinv)
{
    double nj = 0.0, np = 0.0;
    int r, c;
    if (!pkm_frame_pinv(jac, pinv)) return HUGE_VAL;
    for (c = 0; c < NQ; c++) {
        double s = 0.0;
        for (r = 0; r < 6; r++) s += fabs(jac[r * NQ + c]);
        if (!(s <= nj)) nj = s;
    }
    for (c = 0; c < 6; c++) {
        double s = 0.0;
        for (r = 0; r < NQ; r++) s += fabs(pinv[r * 6 + c]);
        if (!(s <= np)) np = s;
    }
    return nj * np;
}

/* Gauss-Newton for leg i from q (updated in place): 1 converged, 0 not, -1 first residual not
   finite. err, jac, axes, origins and *res are those of the last linearisation; info[4] counts
   the linearisations. */
static int pkm_frame_newton(int i, const double *tp, const double *tr, double *q, const double *G, const double *opts,
                            double *err, double *jac, double *axes, double *origins, double *res, double *info)
{
    const double tol = opts[0], max_step = opts[3];
    const int max_iter = opts[2] > 0.0 && opts[2] < 1000.0 ? (int)opts[2] : 0;
    double pinv[6 * NQ];
    int it, k, r;
    *res = HUGE_VAL;
    for (it = 0; it < max_iter; it++) {
        double dq[NQ], step = 0.0, s = 0.0, scale;
        pkm_frame_linearise(i, G, tp, tr, q, err, jac, axes, origins);
        info[4] += 1.0;
        for (k = 0; k < 6; k++) s += err[k] * err[k];
        *res = sqrt(s);
        if (it == 0 && !(*res < HUGE_VAL)) return -1;     /* inf or NaN: an input too large */
        if (*res < tol) return 1;
        if (!pkm_frame_pinv(jac, pinv)) return 0;
        for (r = 0; r < NQ; r++) {
            dq[r] = 0.0;
            for (k = 0; k < 6; k++) dq[r] += pinv[r * 6 + k] * err[k];
            step += dq[r] * dq[r];
        }
        step = sqrt(step);
        if (!(step < HUGE_VAL)) return 0;
        scale = step > max_step ? max_step / step : 1.0;
        for (r = 0; r < NQ; r++) q[r] += scale * dq[r];
    }
    return 0;
}

/* Branch signature (kinematics/full_frame.py FullFrameLegSolver.signature) from the frames of a
   solution: the elbow bits, then the universal-joint bits, then the spherical-coupling bits, each
   the sign of (u x w) . t for the feature at the flagged row k. */
static int pkm_frame_signature(const double *G, const double *axes, const double *origins)
{
    const double *b = origins + 3 * (NT - 1);
    const int offset[3] = {G_ELBOW, G_UPAIR, G_TRIPLE};
    int sig = 0, bit = 0, pass, k, l;
    for (pass = 0; pass < 3; pass++)
        for (k = 0; k < NQ; k++) {
            const double *z0 = axes + 3 * k, *o0 = origins + 3 * k, *z1, *o1, *t;
            double u[3], w[3];
            if (G[offset[pass] + k] == 0.0) continue;     /* flags only rows k whose k+1 (k+2) exist */
            z1 = z0 + 3; o1 = o0 + 3;
            t = pass == 0 ? z0 : pass == 1 ? z1 : z1 + 3;
            for (l = 0; l < 3; l++) {
                u[l] = pass == 0 ? o1[l] - o0[l] : z0[l];
                w[l] = pass == 2 ? z1[l] : b[l] - o1[l];
            }
            if ((u[1] * w[2] - u[2] * w[1]) * t[0] + (u[2] * w[0] - u[0] * w[2]) * t[1]
                + (u[0] * w[1] - u[1] * w[0]) * t[2] > 0.0) sig += 1 << bit;
            bit++;
        }
    return sig;
}

/* The target of leg i at the pose (X: R row-major, pos): tp = pos + R p_K, tr = R R_C. */
static void pkm_frame_target(int i, const double *X, const double *pos, const double *G, double *tp, double *tr)
{
    const double *p = G + 15 * i + 12, *rc = G + G_CROT + 9 * i;
    int k, l;
    for (k = 0; k < 3; k++) {
        tp[k] = pos[k] + X[3 * k] * p[0] + X[3 * k + 1] * p[1] + X[3 * k + 2] * p[2];
        for (l = 0; l < 3; l++) tr[3 * k + l] = X[3 * k] * rc[l] + X[3 * k + 1] * rc[3 + l] + X[3 * k + 2] * rc[6 + l];
    }
}

/* Newton's verdict and the leg condition: 0 (pinv = J_B^+) or the status with info[1] set. */
static int pkm_frame_checks(int ok, double res, const double *jac, double max_cond, double *info, double *pinv)
{
    double kappa;
    if (ok < 0) { info[1] = res; return 5; }
    if (!ok) { info[1] = res; return 1; }
    kappa = pkm_frame_condition(jac, pinv);
    if (!(kappa <= max_cond)) { info[1] = kappa; return 3; }
    return 0;
}

/* IK of leg i into q (NQ: warm start in, solution out) in the home assembly mode of G; a solution
   in another mode is retried once from the home solution (full_frame.py solve_inverse). pinv gets
   J_B^+ at the solution. */
static int pkm_frame_leg_solve(int i, const double *X, const double *pos, double *q, const double *G,
                               const double *opts, double *info, double *pinv)
{
    double tp[3], tr[9], err[6], jac[6 * NQ], axes[3 * NQ], origins[3 * NQ], res;
    int status, diff, want = (int)G[G_BRANCH + i];
    pkm_frame_target(i, X, pos, G, tp, tr);
    info[0] = i;
    status = pkm_frame_newton(i, tp, tr, q, G, opts, err, jac, axes, origins, &res, info);
    status = pkm_frame_checks(status, res, jac, opts[4], info, pinv);
    if (status) return status;
    diff = pkm_frame_signature(G, axes, origins) ^ want;
    if (diff) {          /* another assembly mode: once more from the home solution */
        double q2[NQ];
        memcpy(q2, G + G_HOME + i * NQ, sizeof q2);
        if (pkm_frame_newton(i, tp, tr, q2, G, opts, err, jac, axes, origins, &res, info) != 1
            || pkm_frame_signature(G, axes, origins) != want) {
            info[1] = diff;
            return 6;
        }
        status = pkm_frame_checks(1, res, jac, opts[4], info, pinv);
        if (status) return status;
        memcpy(q, q2, sizeof q2);
    }
    return 0;
}

/* The leg joints 1..NT of every leg of qq (NLEGS * NQ) into ql (NLEGS * NT), then the joint limits. */
static int pkm_frame_check_limits(const double *qq, const double *G, double *ql, double *info)
{
    int i;
    for (i = 0; i < NLEGS; i++) memcpy(ql + i * NT, qq + i * NQ, sizeof(double) * NT);
    return pkm_core_check_limits(ql, G, info);
}

/* The home assembly mode (pkm_core_home's contract): Gauss-Newton from the starts qq (NLEGS * NQ,
   overwritten; full_frame.py FullFrameLegSolver.start gives them), any leg condition accepted;
   fills G_TRIG, writes the solution and its branch signatures into G_HOME and G_BRANCH, then
   checks the limits. */
static int pkm_frame_home(const double *X, const double *pos, double *qq, const double *P, double *G,
                          const double *opts, double *info)
{
    double tp[3], tr[9], err[6], jac[6 * NQ], axes[3 * NQ], origins[3 * NQ], pinv[6 * NQ], ql[NLEGS * NT], res;
    int i, status;
    (void)P;
    pkm_frame_pack_trig(G);
    for (i = 0; i < NLEGS; i++) {
        double *q = qq + i * NQ;
        pkm_frame_target(i, X, pos, G, tp, tr);
        info[0] = i;
        status = pkm_frame_newton(i, tp, tr, q, G, opts, err, jac, axes, origins, &res, info);
        status = pkm_frame_checks(status, res, jac, HUGE_VAL, info, pinv);
        if (status) return status;
        memcpy(G + G_HOME + i * NQ, q, sizeof(double) * NQ);
        G[G_BRANCH + i] = pkm_frame_signature(G, axes, origins);
    }
    info[0] = -1.0;
    return pkm_frame_check_limits(qq, G, ql, info);
}

/* Every leg from the warm start qq (NLEGS * NQ, overwritten), then the joint limits: 0 or the
   status; bi (NLEGS * 6 * NQ) gets the legs' J_B^+ (pkm_core_solve_legs' contract; the export's
   terms, regressor and J_s^qa calls). */
static int pkm_frame_solve_legs(const double *X, const double *pos, double *qq, const double *P, const double *G,
                                const double *opts, double *info, double *bi)
{
    double ql[NLEGS * NT];
    int i, status;
    (void)P;
    for (i = 0; i < NLEGS; i++) {
        status = pkm_frame_leg_solve(i, X, pos, qq + i * NQ, G, opts, info, bi + i * 6 * NQ);
        if (status) return status;
    }
    info[0] = -1.0;
    return pkm_frame_check_limits(qq, G, ql, info);
}

/* One state (pkm_core_evaluate's contract; Q: NLEGS * NQ chain joints, out's q: the leg joints
   1..NT of each leg): the legs, tau_s, J_s^qa with its condition, the limits, tau_a = J^-T tau_s. */
static int pkm_frame_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                              const double *opts, double *out, double *info)
{
    double qq[NLEGS * NQ], bi[NLEGS * 6 * NQ], pw[DOF + 2 * NLEGS * NT], jac[DOF * DOF], jinv[DOF * DOF];
    double *ql = out + 4 * DOF + 2 * NLEGS * NT + DOF * DOF;
    int i, j, status;
    memcpy(qq, Q, sizeof qq);
    info[0] = -1.0; info[1] = 0.0; info[2] = -1.0; info[3] = 0.0; info[4] = 0.0;
    for (i = 0; i < NLEGS; i++) {
        status = pkm_frame_leg_solve(i, X, pos, qq + i * NQ, G, opts, info, bi + i * 6 * NQ);
        if (status) return status;
    }
    info[0] = -1.0;
    platform_wrench(X, qq, bi, P, pw);
    status = pkm_core_jacobian(X, qq, bi, P, opts, jac, jinv, info);
    if (status) return status;
    status = pkm_frame_check_limits(qq, G, ql, info);
    if (status) return status;
    for (i = 0; i < DOF; i++) {          /* tau_a = J^-T tau_s, q_a, qd_a = J s_dot */
        double s = 0.0, v = 0.0;
        for (j = 0; j < DOF; j++) {
            s += jinv[j * DOF + i] * pw[j];
            v += jac[i * DOF + j] * X[TWIST[j]];
        }
        out[i] = s;
        out[DOF + i] = qq[i * NQ + ACTIVE[i]];
        out[2 * DOF + i] = v;
    }
    memcpy(out + 3 * DOF, pw, sizeof pw);
    memcpy(out + 4 * DOF + 2 * NLEGS * NT, jac, sizeof jac);
    for (i = 0; i < NOUT; i++) if (!(fabs(out[i]) < HUGE_VAL)) return 5;
    memcpy(Q, qq, sizeof qq);
    return 0;
}

/* What follows (the artifact's ABI) calls the kernel's entry points by name: these are theirs here. */
#define pkm_core_evaluate pkm_frame_evaluate
#define pkm_core_home pkm_frame_home
#define pkm_core_solve_legs pkm_frame_solve_legs
