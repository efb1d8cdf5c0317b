/* pkm_redundant.c: the evaluator of a model with actuation redundancy (NA actuators > DOF), pasted
   into a model's C file after the kernel (pkm_kernel.c) in place of the kernel's one-actuator-per-DOF
   pkm_core_evaluate (pkm_dynamics/generator/csource.py renames that one; the square models' files
   stay as they are).

   J = J_s^qa is NA x DOF (the generated inverse_jacobian, one row per actuator). The efforts are the
   solution of J^T tau_a = tau_s of least tau_a^T W tau_a, W = diag(G_WEIGHTS) (the Moore-Penrose
   minimum-norm solution for W = I; Job 2018, Studienarbeit, Leibniz Universitaet Hannover, 5.5.2):
       tau_a = W^-1 J (J^T W^-1 J)^-1 tau_s,
   as pkm_dynamics/runtime/inverse_dynamics.py solve_efforts. J must have full column rank:
   kappa_1 = |J|_1 |J+|_1 with J+ = (J^T J)^-1 J^T above max_cond is status 4 (parallel singularity).
   The layout of out is the kernel's with NA actuators: [tau_a, q_a, qd_a (NA each), tau_s (DOF),
   qd, qdd (NLEGS*NT each), J (NA*DOF), q (NLEGS*NT)]. ACTLEG[k] and ACTIVE[k] are the leg and the
   joint of actuator k.
   pkm_redundant_legs.c (full-frame or asymmetric legs) compiles this file after its legs'
   evaluator, which holds the kernel already (PKM_REDUNDANT_AFTER_LEGS). */
#if !defined(PKM_REDUNDANT_AFTER_LEGS)
#define pkm_core_evaluate pkm_core_evaluate_square
#include "pkm_kernel.c"

#undef pkm_core_evaluate
/* compiled on its own, the ABI does not call it (a model's file holds the text from the marker below) */
static int pkm_core_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                             const double *opts, double *out, double *info) PKM_KERNEL_ENTRY;
#endif

/* ---- actuation redundancy (pkm_dynamics/artifact/c/pkm_redundant.c) ---- */
static double pkm_red_norm1(int rows, int cols, const double *a)
{
    double best = 0.0;
    int r, c;
    for (c = 0; c < cols; c++) {
        double s = 0.0;
        for (r = 0; r < rows; r++) s += fabs(a[r * cols + c]);
        if (!(s <= best)) best = s;
    }
    return best;
}

/* tau_a (NA) of tau_s (DOF) for J (NA x DOF) and the weights w (NA); 0 or status 4 (info[1]: kappa). */
static int pkm_red_efforts(const double *jac, const double *tau_s, const double *w, double max_cond,
                           double *tau_a, double *info)
{
    double a[DOF * DOF], ainv[DOF * DOF], b[DOF * DOF], binv[DOF * DOF], pinv[DOF * NA], y[DOF], kappa;
    int i, j, k;
    for (i = 0; i < DOF; i++)
        for (j = 0; j < DOF; j++) {
            double s = 0.0, sw = 0.0;
            for (k = 0; k < NA; k++) {
                s += jac[k * DOF + i] * jac[k * DOF + j];
                sw += jac[k * DOF + i] * jac[k * DOF + j] / w[k];
            }
            a[i * DOF + j] = s;
            b[i * DOF + j] = sw;
        }
    if (!pkm_core_invert(DOF, a, ainv)) { info[1] = HUGE_VAL; return 4; }
    for (i = 0; i < DOF; i++)
        for (k = 0; k < NA; k++) {
            double s = 0.0;
            for (j = 0; j < DOF; j++) s += ainv[i * DOF + j] * jac[k * DOF + j];
            pinv[i * NA + k] = s;
        }
    kappa = pkm_red_norm1(NA, DOF, jac) * pkm_red_norm1(DOF, NA, pinv);
    info[1] = kappa;
    if (!(kappa <= max_cond)) return 4;
    if (!pkm_core_invert(DOF, b, binv)) { info[1] = HUGE_VAL; return 4; }
    for (i = 0; i < DOF; i++) {
        double s = 0.0;
        for (j = 0; j < DOF; j++) s += binv[i * DOF + j] * tau_s[j];
        y[i] = s;
    }
    for (k = 0; k < NA; k++) {
        double s = 0.0;
        for (i = 0; i < DOF; i++) s += jac[k * DOF + i] * y[i];
        tau_a[k] = s / w[k];
    }
    return 0;
}

/* pkm_core_evaluate of the kernel (same arguments, checks in the same order, status codes and info)
   with NA actuators. */
static int pkm_core_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                             const double *opts, double *out, double *info)
{
    double qq[NLEGS * NT], bi[NLEGS * NT * NT], pw[DOF + 2 * NLEGS * NT], jac[NA * DOF], tau[NA];
    int i, j, status;
    memcpy(qq, Q, sizeof qq);
    info[0] = -1.0; info[1] = 0.0; info[2] = -1.0; info[3] = 0.0; info[4] = 0.0;
    for (i = 0; i < NLEGS; i++) {
        status = pkm_core_leg_solve(i, X, pos, qq + i * NT, P, G, opts, info, bi + i * NT * NT);
        if (status) return status;
    }
    info[0] = -1.0;
    platform_wrench(X, qq, bi, P, pw);
    inverse_jacobian(X, qq, bi, P, jac);
    status = pkm_red_efforts(jac, pw, G + G_WEIGHTS, opts[4], tau, info);
    if (status) return status;
    status = pkm_core_check_limits(qq, G, info);
    if (status) return status;
    for (i = 0; i < NA; i++) {          /* tau_a, q_a, qd_a = J s_dot */
        double v = 0.0;
        for (j = 0; j < DOF; j++) v += jac[i * DOF + j] * X[TWIST[j]];
        out[i] = tau[i];
        out[NA + i] = qq[ACTLEG[i] * NT + ACTIVE[i]];
        out[2 * NA + i] = v;
    }
    memcpy(out + 3 * NA, pw, sizeof pw);
    memcpy(out + 3 * NA + DOF + 2 * NLEGS * NT, jac, sizeof jac);
    memcpy(out + 3 * NA + DOF + 2 * NLEGS * NT + NA * DOF, qq, sizeof qq);
    for (i = 0; i < NOUT; i++) if (!(fabs(out[i]) < HUGE_VAL)) return 5;
    memcpy(Q, qq, sizeof qq);
    return 0;
}
