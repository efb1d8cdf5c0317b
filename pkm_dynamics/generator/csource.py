"""C form of a generated model: the same CSE'd functions plus a small fixed evaluator.

The evaluator runs the whole single-state pipeline in C — leg IK (Newton with the generated
coupling-point Jacobian), the platform wrench, J_s^qa, its inverse with a condition check and
τ_a = J⁻ᵀ τ_s — so one state costs one foreign call. ``pkm_evaluate_batch`` walks N states,
warm-starting each from the previous solution (a trajectory). The NumPy module stays the
portable form; this library is an accelerator, built with the system C compiler when present.
"""

import hashlib
import os
import shutil
import subprocess

C_FILE = "model_functions.c"
SO_FILE = "model_functions.so"
COMPILE_FLAGS = ["-O2", "-fPIC", "-shared", "-fno-math-errno"]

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

/* out = [tau_a (DOF), tau_s (DOF), qd, qdd (NLEGS*NT each), J_s^qa (DOF*DOF), q (NLEGS*NT)].
   status: 0 ok, 1 IK did not converge, 2 coupling point off the motion plane, 3 leg singular,
   4 J_s^qa singular, 5 non-finite result; info = {leg or -1, residual or condition}. */
int pkm_evaluate(const double *X, const double *pos, double *Q, const double *P, const double *G,
                 const double *opts, double *out, double *info)
{
    const double tol = opts[0], plane_tol = opts[1], max_step = opts[3], max_cond = opts[4];
    const int max_iter = (int)opts[2];
    double qq[NLEGS * NT], pw[DOF + 2 * NLEGS * NT], jac[DOF * DOF], jinv[DOF * DOF];
    memcpy(qq, Q, sizeof qq);
    info[0] = -1.0; info[1] = 0.0;
    for (int i = 0; i < NLEGS; i++) {
        const double *ra = G + 15 * i, *a = G + 15 * i + 9, *p = G + 15 * i + 12;
        double *q = qq + i * NT;
        double target[3], fk[3 + 3 * NT], b[NT * NT], binv[NT * NT], err[NT], e0[3], res = INFINITY;
        int ok = 0;
        for (int k = 0; k < 3; k++) target[k] = pos[k] + X[3 * k] * p[0] + X[3 * k + 1] * p[1] + X[3 * k + 2] * p[2];
        for (int it = 0; it < max_iter; it++) {
            leg_ik(q, P, fk);
            for (int k = 0; k < 3; k++) e0[k] = target[k] - a[k] - (ra[3 * k] * fk[0] + ra[3 * k + 1] * fk[1] + ra[3 * k + 2] * fk[2]);
            res = 0.0;
            for (int r = 0; r < NT; r++) {
                int row = ROWS[r];
                err[r] = e0[row];
                res += err[r] * err[r];
                for (int c = 0; c < NT; c++)
                    b[r * NT + c] = ra[3 * row] * fk[3 + c] + ra[3 * row + 1] * fk[3 + NT + c] + ra[3 * row + 2] * fk[3 + 2 * NT + c];
            }
            res = sqrt(res);
            if (res < tol) { ok = 1; break; }
            if (!invert(NT, b, binv)) break;
            double dq[NT], step = 0.0;
            for (int r = 0; r < NT; r++) {
                dq[r] = 0.0;
                for (int c = 0; c < NT; c++) dq[r] += binv[r * NT + c] * err[c];
                step += dq[r] * dq[r];
            }
            step = sqrt(step);
            if (!isfinite(step)) break;
            double scale = step > max_step ? max_step / step : 1.0;
            for (int r = 0; r < NT; r++) q[r] += scale * dq[r];
        }
        info[0] = i;
        if (!ok) { info[1] = res; return 1; }
        for (int r = 0; r < 3 - NT; r++) if (fabs(e0[OTHER[r]]) > plane_tol) { info[1] = fabs(e0[OTHER[r]]); return 2; }
        if (!invert(NT, b, binv)) { info[1] = INFINITY; return 3; }
        double kappa = norm1(NT, b) * norm1(NT, binv);
        if (!(kappa <= max_cond)) { info[1] = kappa; return 3; }
    }
    info[0] = -1.0;
    platform_wrench(X, qq, P, pw);
    inverse_jacobian(X, qq, P, jac);
    if (!invert(DOF, jac, jinv)) { info[1] = INFINITY; return 4; }
    double kappa = norm1(DOF, jac) * norm1(DOF, jinv);
    info[1] = kappa;
    if (!(kappa <= max_cond)) return 4;
    for (int i = 0; i < DOF; i++) {          /* tau_a = J^-T tau_s */
        double s = 0.0;
        for (int j = 0; j < DOF; j++) s += jinv[j * DOF + i] * pw[j];
        out[i] = s;
    }
    memcpy(out + DOF, pw, sizeof pw);
    memcpy(out + 2 * DOF + 2 * NLEGS * NT, jac, sizeof jac);
    memcpy(out + 2 * DOF + 2 * NLEGS * NT + DOF * DOF, qq, sizeof qq);
    for (int i = 0; i < NOUT; i++) if (!isfinite(out[i])) return 5;
    memcpy(Q, qq, sizeof qq);
    return 0;
}

int pkm_evaluate_batch(int n, const double *X, const double *pos, double *Q, const double *P, const double *G,
                       const double *opts, double *out, int *status, double *info)
{
    int failures = 0;
    for (int s = 0; s < n; s++) {
        status[s] = pkm_evaluate(X + 21 * s, pos + 3 * s, Q, P, G, opts, out + NOUT * s, info + 2 * s);
        if (status[s]) failures++;
    }
    return failures;
}

int pkm_layout(int *dims)
{
    dims[0] = DOF; dims[1] = NLEGS; dims[2] = NT; dims[3] = NOUT;
    return 0;
}
"""


def c_module(definition, functions):
    n, n_legs, n_t = definition.dof, len(definition.legs), definition.n_leg_joints
    rows = [i for i, c in enumerate("xyz") if c in definition.platform_dof]
    other = [i for i in range(3) if i not in rows] or [-1]
    head = [
        f"/* Generated by pkm_dynamics for robot {definition.name} "
        f"(structure {definition.structure_sha256()[:16]}). Do not edit. */",
        "#include <math.h>", "#include <string.h>", "",
        f"#define DOF {n}", f"#define NLEGS {n_legs}", f"#define NT {n_t}",
        "#define NOUT (2 * DOF + 3 * NLEGS * NT + DOF * DOF)",
        f"static const int ROWS[{len(rows)}] = {{{', '.join(map(str, rows))}}};",
        f"static const int OTHER[{len(other)}] = {{{', '.join(map(str, other))}}};", "",
    ]
    return "\n".join(head) + "\n" + "\n".join(functions) + _RUNTIME


def compile_library(folder):
    """Compile ``folder/C_FILE`` into ``SO_FILE``; returns the info dict for model.json."""
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc:
        return {"available": False, "reason": "no C compiler (gcc/cc) on PATH"}
    cmd = [cc, *COMPILE_FLAGS, "-o", str(folder / SO_FILE), str(folder / C_FILE), "-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return {"available": False, "reason": f"compiler failed to run: {exc}"}
    if proc.returncode != 0:
        return {"available": False, "reason": "compile error: " + proc.stderr.strip()[-500:]}
    digest = hashlib.sha256((folder / SO_FILE).read_bytes()).hexdigest()
    return {"available": True, "file": SO_FILE, "source": C_FILE, "sha256": digest,
            "compiler": " ".join([os.path.basename(cc), *COMPILE_FLAGS])}
