/* pkm_asym_frame.c: the evaluator of asymmetric PKMs with full-frame legs (docs/robot-definition.md:
   a leg's own chain, coupling_joint and links, and coupling_euler on every leg), pasted into a
   model's C file around the kernel and the full-frame evaluator (pkm_kernel.c, pkm_frame.c): the
   text from the first "---- asymmetric full-frame legs" line up to the #include of pkm_frame.c goes
   before them, the text after that #include behind them (pkm_dynamics/artifact/c_kernel.py
   kernel_text).

   pkm_frame.c's leg functions (Gauss-Newton on the leg frame, the branch signature, the leg solve
   with its checks) run unchanged on a *view* of G per leg, as pkm_asym.c runs the kernel's: G holds
   NLEGS views of G_STRIDE numbers, leg i's at G + i * G_STRIDE, each a whole G of pkm_frame.c's
   layout with leg i's own MDH rows, universal-pair, elbow and spherical-triple flags, joint limits
   and cos/sin, leg i's home and branch signature at their place (G_HOME + i * NQ, G_BRANCH + i),
   and the leg's number at G_LEG. JTYPE and leg_ik are taken from the view (as in pkm_asym.c). A
   passive leg (active_joint: []) has no row in J_s^qa, so the actuators' legs are ACTLEG's.

   The include below and the declaration after it are there to compile this file on its own (see
   pkm_kernel.h); a model's file holds the generated pkm_asym_leg_ik instead. */
#include "pkm_kernel.h"

void pkm_asym_leg_ik(const double *G, const double *q, const double *P, double *out);

/* ---- asymmetric full-frame legs (pkm_dynamics/artifact/c/pkm_asym_frame.c): the evaluators on each leg's view ---- */
#if !defined(G_LEG) || !defined(G_STRIDE) || !defined(NQ)
#error "define the asymmetric full-frame layout (pkm_dynamics/artifact/c_kernel.py layout_defines) first"
#endif
#define JTYPE (LEG_JTYPE[(int)G[G_LEG]])
#define leg_ik(q, P, out) pkm_asym_leg_ik(G, q, P, out)
#include "pkm_frame.c"

/* ---- asymmetric full-frame legs (pkm_dynamics/artifact/c/pkm_asym_frame.c): the legs' views ---- */
#undef leg_ik
#undef JTYPE
#undef pkm_core_evaluate
#undef pkm_core_home
#undef pkm_core_solve_legs

/* The leg joints 1..NT of every leg of qq (NLEGS * NQ) into ql (NLEGS * NT); status 7 if one is
   outside [lo, hi] of its leg's view (pkm_core_check_limits' info). */
static int pkm_asym_frame_check_limits(const double *qq, const double *G, double *ql, double *info)
{
    int i, j;
    for (i = 0; i < NLEGS; i++) {
        const double *limits = G + i * G_STRIDE + G_LIMITS;
        for (j = 0; j < NT; j++) {
            const double lo = limits[2 * j], hi = limits[2 * j + 1], v = qq[i * NQ + j];
            ql[i * NT + j] = v;
            if (!(v >= lo && v <= hi)) { info[0] = i; info[1] = v; info[2] = j; info[3] = v > hi ? hi : lo; return 7; }
        }
    }
    return 0;
}

/* pkm_frame_home's contract leg by leg on the legs' views: fills each view's G_TRIG, writes leg i's
   solution and branch signature into its view, then checks the limits. */
static int pkm_asym_frame_home(const double *X, const double *pos, double *qq, const double *P, double *G,
                               const double *opts, double *info)
{
    double tp[3], tr[9], err[6], jac[6 * NQ], axes[3 * NQ], origins[3 * NQ], pinv[6 * NQ], ql[NLEGS * NT], res;
    int i, status;
    (void)P;
    for (i = 0; i < NLEGS; i++) {
        double *view = G + i * G_STRIDE, *q = qq + i * NQ;
        pkm_frame_pack_trig(view);
        pkm_frame_target(i, X, pos, view, tp, tr);
        info[0] = i;
        status = pkm_frame_newton(i, tp, tr, q, view, opts, err, jac, axes, origins, &res, info);
        status = pkm_frame_checks(status, res, jac, HUGE_VAL, info, pinv);
        if (status) return status;
        memcpy(view + G_HOME + i * NQ, q, sizeof(double) * NQ);
        view[G_BRANCH + i] = pkm_frame_signature(view, axes, origins);
    }
    info[0] = -1.0;
    return pkm_asym_frame_check_limits(qq, G, ql, info);
}

/* Every leg on its view from the warm start qq (overwritten), without the limits: 0 or the status;
   bi (NLEGS * 6 * NQ) gets the legs' J_B^+. */
static int pkm_asym_frame_legs(const double *X, const double *pos, double *qq, const double *G, const double *opts,
                               double *info, double *bi)
{
    int i, status;
    for (i = 0; i < NLEGS; i++) {
        status = pkm_frame_leg_solve(i, X, pos, qq + i * NQ, G + i * G_STRIDE, opts, info, bi + i * 6 * NQ);
        if (status) return status;
    }
    info[0] = -1.0;
    return 0;
}

/* pkm_frame_solve_legs' contract: every leg on its view, then the limits. */
static int pkm_asym_frame_solve_legs(const double *X, const double *pos, double *qq, const double *P, const double *G,
                                     const double *opts, double *info, double *bi)
{
    double ql[NLEGS * NT];
    const int status = pkm_asym_frame_legs(X, pos, qq, G, opts, info, bi);
    (void)P;
    return status ? status : pkm_asym_frame_check_limits(qq, G, ql, info);
}

/* One state (pkm_frame_evaluate's contract and order of checks), the actuators in the legs ACTLEG. */
static int pkm_asym_frame_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                                   const double *opts, double *out, double *info)
{
    double qq[NLEGS * NQ], bi[NLEGS * 6 * NQ], pw[DOF + 2 * NLEGS * NT], jac[DOF * DOF], jinv[DOF * DOF];
    double *ql = out + 4 * DOF + 2 * NLEGS * NT + DOF * DOF;
    int i, j, status;
    memcpy(qq, Q, sizeof qq);
    info[0] = -1.0; info[1] = 0.0; info[2] = -1.0; info[3] = 0.0; info[4] = 0.0;
    status = pkm_asym_frame_legs(X, pos, qq, G, opts, info, bi);
    if (status) return status;
    platform_wrench(X, qq, bi, P, pw);
    status = pkm_core_jacobian(X, qq, bi, P, opts, jac, jinv, info);
    if (status) return status;
    status = pkm_asym_frame_check_limits(qq, G, ql, info);
    if (status) return status;
    for (i = 0; i < DOF; i++) {          /* tau_a = J^-T tau_s, q_a, qd_a = J s_dot */
        double s = 0.0, v = 0.0;
        for (j = 0; j < DOF; j++) {
            s += jinv[j * DOF + i] * pw[j];
            v += jac[i * DOF + j] * X[TWIST[j]];
        }
        out[i] = s;
        out[DOF + i] = qq[ACTLEG[i] * NQ + ACTIVE[i]];
        out[2 * DOF + i] = v;
    }
    memcpy(out + 3 * DOF, pw, sizeof pw);
    memcpy(out + 4 * DOF + 2 * NLEGS * NT, jac, sizeof jac);
    for (i = 0; i < NOUT; i++) if (!(fabs(out[i]) < HUGE_VAL)) return 5;
    memcpy(Q, qq, sizeof qq);
    return 0;
}

/* What follows (the artifact's ABI) calls the kernel's entry points by name: these are theirs here. */
#define pkm_core_evaluate pkm_asym_frame_evaluate
#define pkm_core_home pkm_asym_frame_home
#define pkm_core_solve_legs pkm_asym_frame_solve_legs
