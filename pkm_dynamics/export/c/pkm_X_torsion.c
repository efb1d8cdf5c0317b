
/* ---- 3T2R platforms in the exported API (the evaluator: artifact/c/pkm_torsion.c) ----
   The API's leg and J_s^qa steps on the legs' loop closure: the warm start holds the legs' chain
   joints and then the last closed orientation (9), B the legs' J_B^+ and then the closed state
   x = [R, v, w, a, dw] (21) and T (6 x DOF) of the call; J_s^qa = J_a6 T, M = T^T M6 T,
   c = T^T (c6 + M6 [0; z mu_v]), g = T^T g6, Y = T^T Y6 (runtime/dependent_torsion.py). */
#define PKM_X_TORSION_X (NLEGS * 6 * NQ)

/* The closed state from the warm start qq (its legs and closed orientation, updated on success). */
static int pkm_X_torsion_solve_legs(const double *X, const double *pos, double *qq, const double *P, const double *G,
                                    const double *opts, double *info, double *bi)
{
    double q[NLEGS * NQ], psi;
    int st;
    (void)P;
    st = pkm_torsion_state(X, pos, qq, G, opts, q, bi, bi + PKM_X_TORSION_X, bi + PKM_X_TORSION_X + 21, &psi, info);
    if (st) return st;
    memcpy(qq, q, sizeof q);
    memcpy(qq + NLEGS * NQ, bi + PKM_X_TORSION_X, sizeof(double) * 9);
    return 0;
}

/* J_s^qa (DOF x DOF) and its inverse at the closed state in bi (pkm_X_torsion_solve_legs). */
static int pkm_X_torsion_jacobian(const double *X, const double *qq, const double *bi, const double *P,
                                  const double *opts, double *jac, double *jinv, double *info)
{
    double j6[DOF * 6];
    (void)X;
    return pkm_torsion_jacobian(bi + PKM_X_TORSION_X, qq, bi, bi + PKM_X_TORSION_X + 21, P, opts, j6, jac, jinv, info);
}

/* M, c, g (out: DOF * DOF + 2 * DOF) of the free coordinates at the closed state in bi, for the
   state X's v and w_in (its accelerations are 0 here): the generated 6-row terms at a = dw_in = 0,
   c with M6 [0; z mu_v], the dependent acceleration at zero free accelerations. 0 or the status. */
static int pkm_X_torsion_terms(const double *X, const double *qq, const double *bi, const double *P, const double *G,
                               double *out)
{
    static const double zero[3] = {0.0, 0.0, 0.0};
    double x[21], xb[21], xv[21], t[6 * DOF], m6[48], c6[6], den, wz, c[3];
    int i, j, k, l, st;
    memcpy(x, bi + PKM_X_TORSION_X, sizeof x);
    memcpy(xv, X, sizeof xv);
    for (k = 15; k < 21; k++) { x[k] = 0.0; xv[k] = 0.0; }
    st = pkm_torsion_rates(xv, zero, qq, bi, G, x, t, &den);
    if (st) return st;
    dynamics_terms(x, qq, bi, P, m6);
    memcpy(xb, x, sizeof xb);
    wz = x[12] * x[2] + x[13] * x[5] + x[14] * x[8];       /* dw_in = -lambda z': w_dot of the rates 0 */
    c[0] = x[13] * x[8] - x[14] * x[5]; c[1] = x[14] * x[2] - x[12] * x[8]; c[2] = x[12] * x[5] - x[13] * x[2];
    for (k = 0; k < 3; k++) xv[18 + k] = -wz * c[k];
    st = pkm_torsion_rates(xv, zero, qq, bi, G, xb, t, &den);
    if (st) return st;
    for (i = 0; i < 6; i++) {
        c6[i] = m6[36 + i];
        for (k = 0; k < 3; k++) c6[i] += m6[6 * i + 3 + k] * xb[18 + k];
    }
    for (i = 0; i < DOF; i++) {
        for (j = 0; j < DOF; j++) {
            double s = 0.0;
            for (k = 0; k < 6; k++) for (l = 0; l < 6; l++) s += t[k * DOF + i] * m6[6 * k + l] * t[l * DOF + j];
            out[i * DOF + j] = s;
        }
        out[DOF * DOF + i] = 0.0;
        out[DOF * DOF + DOF + i] = 0.0;
        for (k = 0; k < 6; k++) {
            out[DOF * DOF + i] += t[k * DOF + i] * c6[k];
            out[DOF * DOF + DOF + i] += t[k * DOF + i] * m6[42 + k];
        }
    }
    return 0;
}

/* Y (DOF x PKM_X_N_REGRESSOR) = T^T Y6 at the closed state in bi. */
static void pkm_X_torsion_regressor(const double *qq, const double *bi, const double *P, double *y)
{
    double y6[6 * PKM_X_N_REGRESSOR];
    const double *t = bi + PKM_X_TORSION_X + 21;
    int i, k, r;
    regressor(bi + PKM_X_TORSION_X, qq, bi, P, y6);
    for (i = 0; i < DOF; i++)
        for (k = 0; k < PKM_X_N_REGRESSOR; k++) {
            double s = 0.0;
            for (r = 0; r < 6; r++) s += t[r * DOF + i] * y6[r * PKM_X_N_REGRESSOR + k];
            y[i * PKM_X_N_REGRESSOR + k] = s;
        }
}

/* Home (model.py _closed_home): the legs' loop closure from the seeds qq at the home tool axis X
   (psi from 0); X's rotation, qq's tail and v->closed_home_rotation become the closed orientation. */
static int pkm_X_torsion_home(pkm_X_values *v, double *X, double *qq, double *G, const double *opts, double *info)
{
    double q[NLEGS * NQ], rot[9], psi = 0.0;
    int st;
    pkm_frame_pack_trig(G);
    memcpy(q, qq, sizeof q);
    st = pkm_torsion_close(X, v->home_position, &psi, q, G, opts, rot, info);
    if (st) return st;
    memcpy(X, rot, sizeof rot);
    memcpy(qq + NLEGS * NQ, rot, sizeof rot);
    memcpy(v->closed_home_rotation, rot, sizeof rot);
    return 0;
}

/* the API's steps (pkm_X_solve, forward kinematics, the home mode sign) on the closure */
#undef pkm_core_solve_legs
#define pkm_core_solve_legs pkm_X_torsion_solve_legs
#define pkm_core_jacobian pkm_X_torsion_jacobian
