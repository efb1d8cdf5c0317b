/* pkm_torsion.c: the evaluator of a 3T2R platform (docs/robot-definition.md, "3T2R platforms"), the
   C form of pkm_dynamics/kinematics/tool_axis.py and runtime/dependent_torsion.py. A model of such
   a platform pastes it after the full-frame evaluator (pkm_frame.c), whose leg IK, pseudo-inverse
   and home it uses; the macro at the end points the ABI's evaluate at this file's.

   The state X = [R_in row-major, v, w_in, a, dw_in] gives the tool axis z = R_in e_z and its motion
   (w_in, dw_in perpendicular to z); the legs fix the rotation psi about z, R = R_in Rz(psi). Per
   call: the legs' loop closure by Gauss-Newton on (psi, q_1 .. q_n) from the warm start (psi from
   the last closed orientation, kept after the legs' joints in Q), the legs' IK at the closed pose
   (pkm_frame.c), the dependent rates (w = w_in + lambda z, dw = dw_in + lambda z' + mu z) and the
   map T (6 x DOF) of the free quasi-velocities [v; w.x_P; w.y_P] to the twist, the generated
   platform_wrench and inverse_jacobian on the closed state (6 rows), then
       tau_s = T^T tau_s6,   J_s^qa = J_a6 T,   tau_a = J_s^qa^-T tau_s.
   Checks in the NumPy evaluator's order: closure (status 16 not converged, 17 the legs do not fix
   the rotation: info[1] the sensitivity; after the exported API's own codes 8 .. 15), the legs, the joint limits, the sensitivity at the solution,
   finiteness of the generated terms, kappa_1 of J_s^qa, finiteness of out.
   Q: NLEGS * NQ chain joints, then the last closed R (9, row-major). out: the kernel's layout, then
   psi (remainder to 2 pi), the quaternion (x, y, z, w; w >= 0) of R, w, dw and tau_s6 (17).

   The text after the #include line below is pasted verbatim into a model's C file; the include
   is there to compile this file on its own (see pkm_kernel.h). */
#include "pkm_frame.c"

/* compiled on its own, the ABI does not call it (a model's file holds the text from the marker below) */
static int pkm_torsion_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                                const double *opts, double *out, double *info) PKM_KERNEL_ENTRY;

/* ---- 3T2R platforms (pkm_dynamics/artifact/c/pkm_torsion.c): reentrant, no globals, no allocation ---- */
#if !defined(TORSION_SENSITIVITY) || NLEGS != DOF
#error "define the 3T2R layout (pkm_dynamics/artifact/c_kernel.py layout_defines; one actuated leg per DOF) before pkm_torsion.c"
#endif
#undef pkm_core_evaluate

static void pkm_torsion_cross(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* R = R_in Rz(psi), row-major. */
static void pkm_torsion_rotation(const double *rin, double psi, double *rot)
{
    const double c = cos(psi), s = sin(psi);
    int k;
    for (k = 0; k < 3; k++) {
        rot[3 * k] = rin[3 * k] * c + rin[3 * k + 1] * s;
        rot[3 * k + 1] = rin[3 * k + 1] * c - rin[3 * k] * s;
        rot[3 * k + 2] = rin[3 * k + 2];
    }
}

/* psi of R_in Rz(psi) closest to the orientation prev (tool_axis.py torsion_start). */
static double pkm_torsion_start(const double *rin, const double *prev)
{
    double m[4] = {0.0, 0.0, 0.0, 0.0};
    int i, j, k;
    for (i = 0; i < 2; i++) for (j = 0; j < 2; j++) for (k = 0; k < 3; k++) m[2 * i + j] += rin[3 * k + i] * prev[3 * k + j];
    return atan2(m[2] - m[1], m[0] + m[3]);
}

/* y = (I - J J^+) y for the 6 x NQ jac of full column rank: the component of y in the orthogonal
   complement of J's range, Q_2 Q_2^T y from the Householder QR of J (no cancellation against J J^+ y). */
static void pkm_torsion_complement(const double *jac, double *y)
{
    double a[6 * NQ], v[NQ][6], vv[NQ];
    int i, j, k;
    memcpy(a, jac, sizeof a);
    for (k = 0; k < NQ; k++) {
        double norm = 0.0, alpha;
        for (i = k; i < 6; i++) norm += a[i * NQ + k] * a[i * NQ + k];
        norm = sqrt(norm);
        alpha = a[k * NQ + k] > 0.0 ? -norm : norm;
        vv[k] = 0.0;
        for (i = 0; i < 6; i++) v[k][i] = i < k ? 0.0 : a[i * NQ + k];
        v[k][k] -= alpha;
        for (i = k; i < 6; i++) vv[k] += v[k][i] * v[k][i];
        for (j = k; j < NQ && vv[k] > 0.0; j++) {       /* a <- H_k a */
            double s = 0.0;
            for (i = k; i < 6; i++) s += v[k][i] * a[i * NQ + j];
            for (i = k; i < 6; i++) a[i * NQ + j] -= 2.0 * s / vv[k] * v[k][i];
        }
    }
    for (k = 0; k < NQ; k++) if (vv[k] > 0.0) {         /* y <- Q^T y = H_NQ-1 .. H_0 y */
        double s = 0.0;
        for (i = k; i < 6; i++) s += v[k][i] * y[i];
        for (i = k; i < 6; i++) y[i] -= 2.0 * s / vv[k] * v[k][i];
    }
    for (i = 0; i < NQ; i++) y[i] = 0.0;
    for (k = NQ - 1; k >= 0; k--) if (vv[k] > 0.0) {    /* y <- Q y = H_0 .. H_NQ-1 y */
        double s = 0.0;
        for (i = k; i < 6; i++) s += v[k][i] * y[i];
        for (i = k; i < 6; i++) y[i] -= 2.0 * s / vv[k] * v[k][i];
    }
}

/* The constraint part pd = (I - J J^+) d of leg i's torsion column d = [z x r; z] (r = R p_K, z = R e_z)
   for its frame Jacobian jac (6 x NQ) and pinv = J^+; t = J^+ d; r out. */
static void pkm_torsion_column(int i, const double *rot, const double *G, const double *jac, const double *pinv,
                               double *pd, double *t, double *r)
{
    const double *p = G + 15 * i + 12, z[3] = {rot[2], rot[5], rot[8]};
    int k, l;
    for (k = 0; k < 3; k++) r[k] = rot[3 * k] * p[0] + rot[3 * k + 1] * p[1] + rot[3 * k + 2] * p[2];
    pkm_torsion_cross(z, r, pd);
    for (k = 0; k < 3; k++) pd[3 + k] = z[k];
    for (l = 0; l < NQ; l++) {
        t[l] = 0.0;
        for (k = 0; k < 6; k++) t[l] += pinv[l * 6 + k] * pd[k];
    }
    pkm_torsion_complement(jac, pd);
}

/* One Gauss-Newton step of the closure for leg i at psi: adds (P d).(P e) to *num and |P d|^2 to *den;
   de = J^+ e and dd = J^+ d (NQ each) for the joint step; 0, or 3 if J is rank-deficient. *res: |e|. */
static int pkm_torsion_leg_row(int i, const double *rot, const double *pos, const double *q, const double *G,
                               double *num, double *den, double *de, double *dd, double *res)
{
    double tp[3], tr[9], err[6], jac[6 * NQ], axes[3 * NQ], origins[3 * NQ], pinv[6 * NQ], pd[6], r[3], s = 0.0;
    int k, l;
    pkm_frame_target(i, rot, pos, G, tp, tr);
    pkm_frame_linearise(i, G, tp, tr, q, err, jac, axes, origins);
    for (k = 0; k < 6; k++) s += err[k] * err[k];
    *res = sqrt(s);
    if (!pkm_frame_pinv(jac, pinv)) return 3;
    pkm_torsion_column(i, rot, G, jac, pinv, pd, dd, r);
    for (l = 0; l < NQ; l++) {
        de[l] = 0.0;
        for (k = 0; k < 6; k++) de[l] += pinv[l * 6 + k] * err[k];
    }
    for (k = 0; k < 6; k++) {       /* (P d).(P e) = (P d).e, P the symmetric projector */
        *num += pd[k] * err[k];
        *den += pd[k] * pd[k];
    }
    return 0;
}

/* The legs' loop closure (tool_axis.py close_loop): psi (start in, solution out), qq (NLEGS * NQ, in
   place), rot = R_in Rz(psi). 0, 16 (not converged: info[1] the worst leg residual), 17 (info[1] the
   sensitivity) or 3 (a leg's frame Jacobian rank-deficient). */
static int pkm_torsion_close(const double *X, const double *pos, double *psi, double *qq, const double *G,
                             const double *opts, double *rot, double *info)
{
    const double tol = opts[0], max_step = opts[3];
    const int max_iter = opts[2] > 0.0 && opts[2] < 1000.0 ? (int)opts[2] : 0;
    double de[NLEGS * NQ], dd[NLEGS * NQ], worst = HUGE_VAL;
    int it, i, l;
    for (it = 0; it < max_iter; it++) {
        double num = 0.0, den = 0.0, dpsi, scale, res;
        int singular = -1;
        pkm_torsion_rotation(X, *psi, rot);
        worst = 0.0;
        for (i = 0; i < NLEGS; i++) {
            if (pkm_torsion_leg_row(i, rot, pos, qq + i * NQ, G, &num, &den, de + i * NQ, dd + i * NQ, &res)
                && singular < 0) singular = i;
            info[4] += 1.0;
            if (!(res <= worst)) worst = res;
        }
        if (worst < tol) return 0;
        if (singular >= 0) { info[0] = singular; info[1] = HUGE_VAL; return 3; }
        if (!(den > TORSION_SENSITIVITY)) { info[1] = den; return 17; }
        dpsi = -num / den;
        scale = fabs(dpsi) > max_step ? max_step / fabs(dpsi) : 1.0;
        *psi += scale * dpsi;
        for (i = 0; i < NLEGS; i++) {
            double dq[NQ], step = 0.0, f;
            for (l = 0; l < NQ; l++) {
                dq[l] = de[i * NQ + l] + dd[i * NQ + l] * (scale * dpsi);
                step += dq[l] * dq[l];
            }
            step = sqrt(step);
            f = step > max_step ? max_step / step : 1.0;
            for (l = 0; l < NQ; l++) qq[i * NQ + l] += dq[l] * f;
        }
    }
    info[1] = worst;
    return 16;
}

/* J_dot q_dot (6, frame 0) of leg i's frame Jacobian at B (tool_axis.py frame_jdot_qd) from the frames
   (axes, origins in the leg base frame) and the chain joint rates qd. */
static void pkm_torsion_jdot_qd(int i, const double *G, const double *axes, const double *origins, const double *qd,
                                double *out)
{
    const double *ra = G + 15 * i, *point = origins + 3 * (NT - 1);
    double v_point[3] = {0.0, 0.0, 0.0}, omega[3] = {0.0, 0.0, 0.0}, acc[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    double c[3], d[3];
    int j, k, l;
    for (j = 0; j < NQ; j++) {
        for (l = 0; l < 3; l++) d[l] = point[l] - origins[3 * j + l];
        pkm_torsion_cross(axes + 3 * j, d, c);
        for (l = 0; l < 3; l++) v_point[l] += (JTYPE[j] == 0 ? c[l] : axes[3 * j + l]) * qd[j];
    }
    for (k = 0; k < NQ; k++) {
        const double *zk = axes + 3 * k, *ok = origins + 3 * k;
        double z_dot[3], o_dot[3] = {0.0, 0.0, 0.0}, e[3];
        pkm_torsion_cross(omega, zk, z_dot);
        if (JTYPE[k] != 0) {
            for (l = 0; l < 3; l++) acc[l] += z_dot[l] * qd[k];
            continue;
        }
        for (j = 0; j < k; j++) {
            for (l = 0; l < 3; l++) d[l] = ok[l] - origins[3 * j + l];
            pkm_torsion_cross(axes + 3 * j, d, c);
            for (l = 0; l < 3; l++) o_dot[l] += (JTYPE[j] == 0 ? c[l] : axes[3 * j + l]) * qd[j];
        }
        for (l = 0; l < 3; l++) { d[l] = point[l] - ok[l]; e[l] = v_point[l] - o_dot[l]; }
        pkm_torsion_cross(z_dot, d, c);
        pkm_torsion_cross(zk, e, d);
        for (l = 0; l < 3; l++) {
            acc[l] += (c[l] + d[l]) * qd[k];
            acc[3 + l] += z_dot[l] * qd[k];
            omega[l] += zk[l] * qd[k];
        }
    }
    for (k = 0; k < 3; k++) {
        out[k] = ra[3 * k] * acc[0] + ra[3 * k + 1] * acc[1] + ra[3 * k + 2] * acc[2];
        out[3 + k] = ra[3 * k] * acc[3] + ra[3 * k + 1] * acc[4] + ra[3 * k + 2] * acc[5];
    }
}

/* The dependent rates at the closed state (tool_axis.py DependentRates): x[12..14] = w = w_in + lambda z,
   x[18..20] = dw = dw_in + lambda z' + mu z, and T (6 x DOF, row-major). qq: the legs, bi: their J_B^+.
   0, or 17 (*den: the sensitivity, in either case). */
static int pkm_torsion_rates(const double *X, const double *pos, const double *qq, const double *bi, const double *G,
                             double *x, double *t, double *den_out)
{
    double pd[6 * NLEGS], r[3 * NLEGS], ell[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, den = 0.0, lambda = 0.0, num = 0.0;
    double jac[6 * NQ], axes[3 * NQ * NLEGS], origins[3 * NQ * NLEGS], tmp[NQ], w_dot[3], c[3];
    const double z[3] = {x[2], x[5], x[8]}, *v = X + 9, *w_in = X + 12, *a = X + 15;
    double *w = x + 12, *dw = x + 18, wz;
    int i, k, l;
    for (i = 0; i < NLEGS; i++) {
        double tp[3], tr[9], err[6], *p = pd + 6 * i, *ri = r + 3 * i;
        pkm_frame_target(i, x, pos, G, tp, tr);
        pkm_frame_linearise(i, G, tp, tr, qq + i * NQ, err, jac, axes + 3 * NQ * i, origins + 3 * NQ * i);
        pkm_torsion_column(i, x, G, jac, bi + 6 * NQ * i, p, tmp, ri);
        pkm_torsion_cross(ri, p, c);            /* ell -= transfer^T P d, transfer = [I -skew(r); 0 I] */
        for (k = 0; k < 3; k++) { ell[k] -= p[k]; ell[3 + k] -= c[k] + p[3 + k]; }
        for (k = 0; k < 6; k++) den += p[k] * p[k];
    }
    *den_out = den;
    if (!(den > TORSION_SENSITIVITY)) return 17;
    for (k = 0; k < 6; k++) ell[k] /= den;
    for (k = 0; k < 3; k++) lambda += ell[k] * v[k] + ell[3 + k] * w_in[k];
    for (k = 0; k < 3; k++) w[k] = w_in[k] + z[k] * lambda;
    for (k = 0; k < 6 * DOF; k++) t[k] = 0.0;        /* T: [v; w] = T s_dot */
    for (k = 0; k < 3; k++) {
        t[k * DOF + k] = 1.0;
        for (l = 0; l < 3; l++) t[(3 + k) * DOF + l] = z[k] * ell[l];
        for (l = 0; l < 2; l++)
            t[(3 + k) * DOF + 3 + l] = x[3 * k + l] + z[k] * (ell[3] * x[l] + ell[4] * x[3 + l] + ell[5] * x[6 + l]);
    }
    pkm_torsion_cross(w, z, c);                 /* dw_0 = dw_in + lambda z', z' = w x z */
    wz = w[0] * z[0] + w[1] * z[1] + w[2] * z[2];
    for (k = 0; k < 3; k++) w_dot[k] = X[18 + k] + wz * c[k];
    for (i = 0; i < NLEGS; i++) {
        double twist[6], qd[NQ], ab[6], bias[6], e[3];
        const double *ri = r + 3 * i, *pinv = bi + 6 * NQ * i;
        pkm_torsion_cross(w, ri, c);
        for (k = 0; k < 3; k++) { twist[k] = v[k] + c[k]; twist[3 + k] = w[k]; }
        for (l = 0; l < NQ; l++) {
            qd[l] = 0.0;
            for (k = 0; k < 6; k++) qd[l] += pinv[l * 6 + k] * twist[k];
        }
        pkm_torsion_cross(w_dot, ri, e);
        pkm_torsion_cross(w, c, ab);
        for (k = 0; k < 3; k++) { ab[k] += a[k] + e[k]; ab[3 + k] = w_dot[k]; }
        pkm_torsion_jdot_qd(i, G, axes + 3 * NQ * i, origins + 3 * NQ * i, qd, bias);
        for (k = 0; k < 6; k++) num += pd[6 * i + k] * (ab[k] - bias[k]);
    }
    for (k = 0; k < 3; k++) dw[k] = w_dot[k] - z[k] * (num / den);
    return 0;
}

/* Unit quaternion (x, y, z, w), w >= 0, of the rotation r (row-major): core/rotations.py matrix_to_quaternion. */
static void pkm_torsion_quaternion(const double *r, double *q)
{
    const double t = r[0] + r[4] + r[8];
    int k;
    if (t > 0.0) {
        const double s = 2.0 * sqrt(1.0 + t);
        q[0] = (r[7] - r[5]) / s; q[1] = (r[2] - r[6]) / s; q[2] = (r[3] - r[1]) / s; q[3] = 0.25 * s;
    } else {
        const int i = r[4] > r[0] ? (r[8] > r[4] ? 2 : 1) : (r[8] > r[0] ? 2 : 0), j = (i + 1) % 3, l = (i + 2) % 3;
        const double s = 2.0 * sqrt(1.0 + r[4 * i] - r[4 * j] - r[4 * l]);
        q[3] = (r[3 * l + j] - r[3 * j + l]) / s;
        q[i] = 0.25 * s;
        q[j] = (r[3 * j + i] + r[3 * i + j]) / s;
        q[l] = (r[3 * l + i] + r[3 * i + l]) / s;
    }
    if (q[3] < 0.0) for (k = 0; k < 4; k++) q[k] = -q[k];
}

/* The closed state: psi, the legs (qq, their J_B^+ in bi), the limits, x = [R, v, w, a, dw] and T. */
static int pkm_torsion_state(const double *X, const double *pos, const double *Q, const double *G, const double *opts,
                             double *qq, double *bi, double *x, double *t, double *psi, double *info)
{
    double ql[NLEGS * NT], den;
    int i, status;
    memcpy(qq, Q, sizeof(double) * NLEGS * NQ);
    *psi = pkm_torsion_start(X, Q + NLEGS * NQ);
    status = pkm_torsion_close(X, pos, psi, qq, G, opts, x, info);
    if (status) return status;
    for (i = 0; i < NLEGS; i++) {
        status = pkm_frame_leg_solve(i, x, pos, qq + i * NQ, G, opts, info, bi + i * 6 * NQ);
        if (status) return status;
    }
    info[0] = -1.0;
    status = pkm_frame_check_limits(qq, G, ql, info);
    if (status) return status;
    memcpy(x + 9, X + 9, sizeof(double) * 3);
    memcpy(x + 15, X + 15, sizeof(double) * 3);
    status = pkm_torsion_rates(X, pos, qq, bi, G, x, t, &den);
    if (status) info[1] = den;
    return status;
}

/* J_s^qa = J_a6 T (DOF x DOF) at the closed state x (t: T) and its inverse with the condition check:
   0, 5 (J_a6 not finite) or 4 (info[1] the condition); j6 gets J_a6 (DOF x 6). */
static int pkm_torsion_jacobian(const double *x, const double *qq, const double *bi, const double *t, const double *P,
                                const double *opts, double *j6, double *jac, double *jinv, double *info)
{
    double kappa;
    int i, j, k;
    inverse_jacobian(x, qq, bi, P, j6);
    for (i = 0; i < 6 * DOF; i++) if (!(fabs(j6[i]) < HUGE_VAL)) return 5;
    for (i = 0; i < DOF; i++)
        for (j = 0; j < DOF; j++) {
            double s = 0.0;
            for (k = 0; k < 6; k++) s += j6[i * 6 + k] * t[k * DOF + j];
            jac[i * DOF + j] = s;
        }
    if (!pkm_core_invert(DOF, jac, jinv)) { info[1] = HUGE_VAL; return 4; }
    kappa = pkm_core_norm1(DOF, jac) * pkm_core_norm1(DOF, jinv);
    info[1] = kappa;
    return kappa <= opts[4] ? 0 : 4;
}

/* One state (pkm_core_evaluate's contract with the Q and out of this file's header comment). */
static int pkm_torsion_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                                const double *opts, double *out, double *info)
{
    double qq[NLEGS * NQ], bi[NLEGS * 6 * NQ], x[21], t[6 * DOF], psi;
    double pw[6 + 2 * NLEGS * NT], j6[DOF * 6], jac[DOF * DOF], jinv[DOF * DOF];
    double *extra = out + 4 * DOF + 3 * NLEGS * NT + DOF * DOF;
    int i, j, k, status;
    info[0] = -1.0; info[1] = 0.0; info[2] = -1.0; info[3] = 0.0; info[4] = 0.0;
    status = pkm_torsion_state(X, pos, Q, G, opts, qq, bi, x, t, &psi, info);
    if (status) return status;
    platform_wrench(x, qq, bi, P, pw);
    for (i = 0; i < 6 + 2 * NLEGS * NT; i++) if (!(fabs(pw[i]) < HUGE_VAL)) return 5;
    status = pkm_torsion_jacobian(x, qq, bi, t, P, opts, j6, jac, jinv, info);
    if (status) return status;
    for (i = 0; i < DOF; i++) {         /* tau_s = T^T tau_s6, q_a, qd_a = J_a6 [v; w] */
        double s = 0.0, v = 0.0;
        for (k = 0; k < 6; k++) { s += t[k * DOF + i] * pw[k]; v += j6[i * 6 + k] * x[9 + k]; }
        out[3 * DOF + i] = s;
        out[DOF + i] = qq[i * NQ + ACTIVE[i]];
        out[2 * DOF + i] = v;
    }
    for (i = 0; i < DOF; i++) {         /* tau_a = J^-T tau_s */
        double s = 0.0;
        for (j = 0; j < DOF; j++) s += jinv[j * DOF + i] * out[3 * DOF + j];
        out[i] = s;
    }
    memcpy(out + 4 * DOF, pw + 6, sizeof(double) * 2 * NLEGS * NT);
    memcpy(out + 4 * DOF + 2 * NLEGS * NT, jac, sizeof jac);
    for (i = 0; i < NLEGS; i++) memcpy(out + 4 * DOF + 2 * NLEGS * NT + DOF * DOF + i * NT, qq + i * NQ, sizeof(double) * NT);
    extra[0] = remainder(psi, 6.283185307179586);
    pkm_torsion_quaternion(x, extra + 1);
    memcpy(extra + 5, x + 12, sizeof(double) * 3);
    memcpy(extra + 8, x + 18, sizeof(double) * 3);
    memcpy(extra + 11, pw, sizeof(double) * 6);
    for (i = 0; i < NOUT; i++) if (!(fabs(out[i]) < HUGE_VAL)) return 5;
    memcpy(Q, qq, sizeof qq);
    memcpy(Q + NLEGS * NQ, x, sizeof(double) * 9);
    return 0;
}

/* What follows (the artifact's ABI) calls the kernel's evaluate by name: this file's here. */
#define pkm_core_evaluate pkm_torsion_evaluate
