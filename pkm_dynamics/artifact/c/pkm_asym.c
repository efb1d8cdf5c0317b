/* pkm_asym.c: the evaluator of asymmetric PKMs (docs/robot-definition.md, "Per-leg structure": a
   leg's own chain, coupling_joint and links), pasted into a model's C file around the kernel
   (pkm_kernel.c): the text from the first "---- asymmetric PKMs" line up to the #include of the
   kernel goes before it, the text after that #include behind it (pkm_dynamics/artifact/c_kernel.py
   kernel_text).

   The kernel's leg functions (Newton, the branch signature, the leg solve with its checks) run
   unchanged on a *view* of G per leg: G holds NLEGS views of G_STRIDE numbers, leg i's at
   G + i * G_STRIDE, each a whole G of the kernel's layout with leg i's own MDH rows, universal-pair
   flags, joint limits and cos/sin (G_CHAIN .. G_TRIG), leg i's home and branch signature at its
   place (G_HOME + i * NT, G_BRANCH + i), and the leg's number at G_LEG. The two names of the
   kernel's leg functions that depend on the leg's structure take it from the view G they are used
   with: JTYPE (its joint types, LEG_JTYPE of the layout) and leg_ik (the generated coupling-point
   kinematics of its structure, pkm_asym_leg_ik, which c_kernel.py generates before this text).
   The functions after the kernel walk the legs' views and take over the kernel's entry points.

   The include below and the declaration after it are there to compile this file on its own (see
   pkm_kernel.h); a model's file holds the generated pkm_asym_leg_ik instead. */
#include "pkm_kernel.h"

void pkm_asym_leg_ik(const double *G, const double *q, const double *P, double *out);

/* ---- asymmetric PKMs (pkm_dynamics/artifact/c/pkm_asym.c): the kernel on each leg's view of G ---- */
#if !defined(G_LEG) || !defined(G_STRIDE)
#error "define the asymmetric layout (pkm_dynamics/artifact/c_kernel.py layout_defines) before pkm_asym.c"
#endif
#define JTYPE (LEG_JTYPE[(int)G[G_LEG]])
#define leg_ik(q, P, out) pkm_asym_leg_ik(G, q, P, out)
#include "pkm_kernel.c"

/* ---- asymmetric PKMs (pkm_dynamics/artifact/c/pkm_asym.c): the legs' views ---- */
#undef leg_ik
#undef JTYPE

/* Status 7 if a leg joint of qq is outside [lo, hi] of its leg's view (pkm_core_check_limits' info). */
static int pkm_asym_check_limits(const double *qq, const double *G, double *info)
{
    int i, j;
    for (i = 0; i < NLEGS; i++) {
        const double *limits = G + i * G_STRIDE + G_LIMITS;
        for (j = 0; j < NT; j++) {
            const double lo = limits[2 * j], hi = limits[2 * j + 1], v = qq[i * NT + j];
            if (!(v >= lo && v <= hi)) { info[0] = i; info[1] = v; info[2] = j; info[3] = v > hi ? hi : lo; return 7; }
        }
    }
    return 0;
}

/* The home assembly mode (pkm_core_home's contract) leg by leg on the legs' views: fills each view's
   G_TRIG, writes leg i's solution and branch signature into its view, then checks the limits. */
static int pkm_asym_home(const double *X, const double *pos, double *qq, const double *P, double *G,
                         const double *opts, double *info)
{
    double target[3], fk[3 + 3 * NT], b[NT * NT], binv[NT * NT], e0[3], res;
    int i, ok, status;
    for (i = 0; i < NLEGS; i++) {
        double *view = G + i * G_STRIDE, *q = qq + i * NT;
        pkm_core_pack_trig(view);
        pkm_core_target(i, X, pos, view, target);
        info[0] = i;
        ok = pkm_core_leg_newton(i, target, q, P, view, opts, e0, b, fk, &res, info);   /* sets res: call first */
        status = pkm_core_leg_checks(ok, res, e0, b, HUGE_VAL, opts[1], info, binv);
        if (status) return status;
        memcpy(view + G_HOME + i * NT, q, sizeof(double) * NT);
        view[G_BRANCH + i] = pkm_core_branch_signature(view, q, fk, b);
    }
    info[0] = -1.0;
    return pkm_asym_check_limits(qq, G, info);
}

/* Every leg on its view, without the limits: 0 or the status; bi as pkm_core_solve_legs'. */
static int pkm_asym_legs(const double *X, const double *pos, double *qq, const double *P, const double *G,
                         const double *opts, double *info, double *bi)
{
    int i, status;
    for (i = 0; i < NLEGS; i++) {
        status = pkm_core_leg_solve(i, X, pos, qq + i * NT, P, G + i * G_STRIDE, opts, info, bi + i * NT * NT);
        if (status) return status;
    }
    info[0] = -1.0;
    return 0;
}

/* pkm_core_solve_legs' contract: every leg from the warm start qq (overwritten), then the limits. */
static int pkm_asym_solve_legs(const double *X, const double *pos, double *qq, const double *P, const double *G,
                               const double *opts, double *info, double *bi)
{
    const int status = pkm_asym_legs(X, pos, qq, P, G, opts, info, bi);
    return status ? status : pkm_asym_check_limits(qq, G, info);
}

/* One state (pkm_core_evaluate's contract and order of checks: the legs, tau_s, J_s^qa with its
   condition, the limits, tau_a = J^-T tau_s). */
static int pkm_asym_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                             const double *opts, double *out, double *info)
{
    double qq[NLEGS * NT], bi[NLEGS * NT * NT], pw[DOF + 2 * NLEGS * NT], jac[DOF * DOF], jinv[DOF * DOF];
    int i, j, status;
    memcpy(qq, Q, sizeof qq);
    info[0] = -1.0; info[1] = 0.0; info[2] = -1.0; info[3] = 0.0; info[4] = 0.0;
    status = pkm_asym_legs(X, pos, qq, P, G, opts, info, bi);
    if (status) return status;
    platform_wrench(X, qq, bi, P, pw);
    status = pkm_core_jacobian(X, qq, bi, P, opts, jac, jinv, info);
    if (status) return status;
    status = pkm_asym_check_limits(qq, G, info);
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

/* What follows (the artifact's ABI, the export's API) calls the kernel's entry points by name:
   these are theirs here. */
#define pkm_core_evaluate pkm_asym_evaluate
#define pkm_core_home pkm_asym_home
#define pkm_core_solve_legs pkm_asym_solve_legs
