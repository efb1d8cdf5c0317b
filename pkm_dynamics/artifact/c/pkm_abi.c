/* pkm_abi.c: the exported symbols of the artifact's library (model_functions.so), which
   pkm_dynamics/runtime/native.py binds with ctypes. Each is a thin wrapper of a kernel entry point.

   The text after the #include line below follows the kernel in model_functions.c; the include
   is there to compile this file on its own, with the kernel it wraps (see pkm_kernel.h). */
#include "pkm_kernel.c"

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
