/* pkm_kernel.h: what the evaluator kernel (pkm_kernel.c) needs from the file it is pasted into,
   and what it gives.

   pkm_kernel.c and pkm_abi.c are not separate translation units of a model: the Python side
   (pkm_dynamics/artifact/c_kernel.py) pastes their text after their #include line into one file
   after the robot's layout and generated functions (the artifact's model_functions.c, the
   export's src/pkm_<name>.c). This header stands in for those parts when the kernel is compiled
   on its own (the tests compile it as C99 with -Wall -Wextra -Werror -pedantic): define the
   layout first (the text of c_kernel.layout_defines, e.g. with -include), then include it. */
#ifndef PKM_KERNEL_H
#define PKM_KERNEL_H

#include <math.h>
#include <string.h>

/* The layout of one robot: sizes DOF NLEGS NT NOUT NINFO N_OTHER, the offsets G_CHAIN .. G_SIZE
   into the geometry vector G, and the constant tables ROWS OTHER JTYPE ACTIVE TWIST. */
#if !defined(DOF) || !defined(NLEGS) || !defined(NT) || !defined(NOUT) || !defined(NINFO) || !defined(N_OTHER) \
    || !defined(G_CHAIN) || !defined(G_UPAIR) || !defined(G_LIMITS) || !defined(G_HOME) || !defined(G_BRANCH) \
    || !defined(G_TRIG) || !defined(G_SIZE) || !defined(EVALUATOR_VERSION)
#error "define the robot's layout (pkm_dynamics/artifact/c_kernel.py layout_defines) before pkm_kernel.h"
#endif

/* The generated straight-line functions the kernel calls (static in a model's file, where they
   precede the kernel; generator/codegen.py). leg_ik: x_K (3) and its Jacobian (3 x NT) of one leg
   at q; platform_wrench: tau_s, qd, qdd; inverse_jacobian: J_s^qa (DOF x DOF). B: the legs' B^-1. */
void leg_ik(const double *q, const double *P, double *out);
void platform_wrench(const double *X, const double *Q, const double *B, const double *P, double *out);
void inverse_jacobian(const double *X, const double *Q, const double *B, const double *P, double *out);

/* The kernel's entry points, used by the file that holds it (the artifact's ABI, pkm_abi.c, or the
   export's API); declared unused here because the kernel alone does not call all of them. */
#if defined(__GNUC__)
#define PKM_KERNEL_ENTRY __attribute__((unused))
#else
#define PKM_KERNEL_ENTRY
#endif
static int pkm_core_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                             const double *opts, double *out, double *info) PKM_KERNEL_ENTRY;
static int pkm_core_home(const double *X, const double *pos, double *qq, const double *P, double *G,
                         const double *opts, double *info) PKM_KERNEL_ENTRY;
static int pkm_core_solve_legs(const double *X, const double *pos, double *qq, const double *P, const double *G,
                               const double *opts, double *info, double *bi) PKM_KERNEL_ENTRY;
static int pkm_core_jacobian(const double *X, const double *qq, const double *bi, const double *P,
                             const double *opts, double *jac, double *jinv, double *info) PKM_KERNEL_ENTRY;

/* The entry points of pkm_frame.c (full-frame legs, layout with NQ), which a model's file calls
   through the macros at the end of that text; unused when it is compiled on its own. */
#if defined(NQ)
static int pkm_frame_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                              const double *opts, double *out, double *info) PKM_KERNEL_ENTRY;
static int pkm_frame_home(const double *X, const double *pos, double *qq, const double *P, double *G,
                          const double *opts, double *info) PKM_KERNEL_ENTRY;
static int pkm_frame_solve_legs(const double *X, const double *pos, double *qq, const double *P, const double *G,
                                const double *opts, double *info, double *bi) PKM_KERNEL_ENTRY;
#endif

/* The entry points of pkm_asym.c (asymmetric PKMs, layout with G_LEG), likewise. Its text runs the
   kernel's leg functions with two names redefined from the view of G they are used with (JTYPE
   and leg_ik, see pkm_asym.c): both rely on the kernel's name G for the geometry it reads. */
#if defined(G_LEG) && !defined(NQ)
static int pkm_asym_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                             const double *opts, double *out, double *info) PKM_KERNEL_ENTRY;
static int pkm_asym_home(const double *X, const double *pos, double *qq, const double *P, double *G,
                         const double *opts, double *info) PKM_KERNEL_ENTRY;
static int pkm_asym_solve_legs(const double *X, const double *pos, double *qq, const double *P, const double *G,
                               const double *opts, double *info, double *bi) PKM_KERNEL_ENTRY;
#endif

/* The entry points of pkm_asym_frame.c (asymmetric PKMs with full-frame legs, layout with G_LEG and
   NQ), likewise; it runs pkm_frame.c's leg functions on the legs' views of G as pkm_asym.c runs the
   kernel's. */
#if defined(G_LEG) && defined(NQ)
static int pkm_asym_frame_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                                   const double *opts, double *out, double *info) PKM_KERNEL_ENTRY;
static int pkm_asym_frame_home(const double *X, const double *pos, double *qq, const double *P, double *G,
                               const double *opts, double *info) PKM_KERNEL_ENTRY;
static int pkm_asym_frame_solve_legs(const double *X, const double *pos, double *qq, const double *P,
                                     const double *G, const double *opts, double *info, double *bi) PKM_KERNEL_ENTRY;
#endif

#endif /* PKM_KERNEL_H */
