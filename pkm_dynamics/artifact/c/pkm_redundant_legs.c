/* pkm_redundant_legs.c: the evaluate of a model with actuation redundancy (NA actuators > DOF) whose
   legs are full-frame (pkm_frame.c, layout with NQ) or asymmetric (pkm_asym.c, layout with G_LEG).
   A model's C file holds, after those legs' evaluator, the weighted efforts of pkm_redundant.c
   (pkm_red_norm1, pkm_red_efforts: the text of that file up to its square-leg evaluate) and then the
   text of this file from its marker on (pkm_dynamics/artifact/c_kernel.py kernel_text), which takes
   over the entry point pkm_core_evaluate; home and the legs' solve stay those of the legs' evaluator.

   The legs are solved as that evaluator solves them (full-frame legs: all NQ chain joints per leg in
   the warm start Q, B the legs' J_B^+, 6 * NQ each; asymmetric legs: each on its view of G), the
   efforts as pkm_redundant.c's: tau_a = W^-1 J (J^T W^-1 J)^-1 tau_s with J = J_s^qa (NA x DOF) and
   W = diag(G_WEIGHTS), the weights after the legs' G. The order of the checks and the layout of out
   are pkm_redundant.c's: the legs, tau_s, J_s^qa with kappa_1 = |J|_1 |J+|_1 (status 4), the limits;
   out = [tau_a, q_a, qd_a (NA each), tau_s (DOF), qd, qdd (NLEGS*NT each), J (NA*DOF), q (NLEGS*NT:
   the leg joints 1..NT of each leg)].

   The includes below are there to compile this file on its own (see pkm_kernel.h): define the
   layout first, full-frame or asymmetric, with NA, ACTLEG and G_WEIGHTS. */
#if defined(NQ)
#include "pkm_frame.c"
#else
#include "pkm_asym.c"
#endif
#undef pkm_core_evaluate
#define PKM_REDUNDANT_AFTER_LEGS
#define pkm_core_evaluate pkm_red_square_evaluate
/* pkm_redundant.c's evaluate of square legs, which a model's file does not hold */
static int pkm_core_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                             const double *opts, double *out, double *info) PKM_KERNEL_ENTRY;
#include "pkm_redundant.c"
#undef pkm_core_evaluate
/* compiled on its own, no ABI calls it (a model's file holds the text from the marker below) */
static int pkm_red_legs_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                                 const double *opts, double *out, double *info) PKM_KERNEL_ENTRY;

/* ---- actuation redundancy with full-frame or asymmetric legs (pkm_dynamics/artifact/c/pkm_redundant_legs.c) ---- */
#if !defined(NA) || !defined(G_WEIGHTS) || !(defined(NQ) || defined(G_LEG))
#error "define the layout of full-frame or asymmetric legs with actuation redundancy before pkm_redundant_legs.c"
#endif
#if defined(NQ)
#define PKM_RED_LEG_Q NQ                /* warm-start joints per leg: all chain joints */
#define PKM_RED_LEG_B (6 * NQ)          /* J_B^+ per leg */
#else
#define PKM_RED_LEG_Q NT
#define PKM_RED_LEG_B (NT * NT)         /* B^-1 per leg */
#endif

/* Every leg from the warm start qq (overwritten), without the limits: 0 or the status; bi as the
   legs' evaluator's. */
static int pkm_red_legs_solve(const double *X, const double *pos, double *qq, const double *P, const double *G,
                              const double *opts, double *info, double *bi)
{
#if defined(NQ)
    int i, status;
    (void)P;
    for (i = 0; i < NLEGS; i++) {
        status = pkm_frame_leg_solve(i, X, pos, qq + i * NQ, G, opts, info, bi + i * 6 * NQ);
        if (status) return status;
    }
    info[0] = -1.0;
    return 0;
#else
    return pkm_asym_legs(X, pos, qq, P, G, opts, info, bi);
#endif
}

/* The leg joints 1..NT of every leg of qq into ql (NLEGS * NT), then the joint limits of the legs. */
static int pkm_red_legs_limits(const double *qq, const double *G, double *ql, double *info)
{
#if defined(NQ)
    return pkm_frame_check_limits(qq, G, ql, info);
#else
    memcpy(ql, qq, sizeof(double) * NLEGS * NT);
    return pkm_asym_check_limits(qq, G, info);
#endif
}

/* One state (pkm_core_evaluate's contract) with NA actuators on full-frame or asymmetric legs. */
static int pkm_red_legs_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                                 const double *opts, double *out, double *info)
{
    double qq[NLEGS * PKM_RED_LEG_Q], bi[NLEGS * PKM_RED_LEG_B], pw[DOF + 2 * NLEGS * NT], jac[NA * DOF], tau[NA];
    double *ql = out + 3 * NA + DOF + 2 * NLEGS * NT + NA * DOF;
    int i, j, status;
    memcpy(qq, Q, sizeof qq);
    info[0] = -1.0; info[1] = 0.0; info[2] = -1.0; info[3] = 0.0; info[4] = 0.0;
    status = pkm_red_legs_solve(X, pos, qq, P, G, opts, info, bi);
    if (status) return status;
    platform_wrench(X, qq, bi, P, pw);
    inverse_jacobian(X, qq, bi, P, jac);
    status = pkm_red_efforts(jac, pw, G + G_WEIGHTS, opts[4], tau, info);
    if (status) return status;
    status = pkm_red_legs_limits(qq, G, ql, info);
    if (status) return status;
    for (i = 0; i < NA; i++) {          /* tau_a, q_a, qd_a = J s_dot */
        double v = 0.0;
        for (j = 0; j < DOF; j++) v += jac[i * DOF + j] * X[TWIST[j]];
        out[i] = tau[i];
        out[NA + i] = qq[ACTLEG[i] * PKM_RED_LEG_Q + ACTIVE[i]];
        out[2 * NA + i] = v;
    }
    memcpy(out + 3 * NA, pw, sizeof pw);
    memcpy(out + 3 * NA + DOF + 2 * NLEGS * NT, jac, sizeof jac);
    for (i = 0; i < NOUT; i++) if (!(fabs(out[i]) < HUGE_VAL)) return 5;
    memcpy(Q, qq, sizeof qq);
    return 0;
}

/* What follows (the artifact's ABI, the export's API) calls the kernel's entry points by name. */
#define pkm_core_evaluate pkm_red_legs_evaluate
