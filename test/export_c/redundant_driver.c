/* Test driver of the exported C library of a robot with actuation redundancy (pkm_X is replaced by
   the test with pkm_<robot>; NA = PKM_X_N_ACTUATORS).
   driver stream    stdin lines of 19 state numbers, NA preload numbers, NA weights; per line, with the
                    weights set (pkm_X_set_actuator_weights) and one workspace along the stream:
                    tau_a (no preload) | tau_a (preload) | tau_s | J of the result | actuator positions,
                    velocities, accelerations | J of pkm_X_inverse_jacobian | forward dynamics under
                    tau_a (preload)   (groups separated by " | "), or "error <STATUS> <step>"
   driver errors    the first stdin line (19 state numbers): "<case> <STATUS> <unchanged 0/1>" lines of
                    bad preloads, weights and efforts */
#include "pkm_X.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define NA PKM_X_N_ACTUATORS
#define DOF PKM_X_DOF

static int read_numbers(double *x, int n)
{
    int k;
    for (k = 0; k < n; k++) if (scanf("%lf", &x[k]) != 1) return 0;
    return 1;
}

static void to_state(const double *x, pkm_X_state *s)
{
    int k;
    for (k = 0; k < 3; k++) {
        s->position[k] = x[k]; s->linear_velocity[k] = x[7 + k]; s->angular_velocity[k] = x[10 + k];
        s->linear_acceleration[k] = x[13 + k]; s->angular_acceleration[k] = x[16 + k];
    }
    for (k = 0; k < 4; k++) s->quaternion[k] = x[3 + k];
}

static void group(const double *a, int n)
{
    int k;
    printf(" |");
    for (k = 0; k < n; k++) printf(" %.17g", a[k]);
}

static int fail(pkm_X_status st, const char *step)
{
    if (st == PKM_X_OK) return 0;
    printf("error %s %s\n", pkm_X_status_name(st), step);
    return 1;
}

static void stream(const pkm_X_values *defaults)
{
    double x[19 + 2 * NA], jac[NA * DOF], accel[DOF];
    pkm_X_values v;
    pkm_X_workspace ws;
    pkm_X_state s;
    pkm_X_result r0, r;
    if (fail(pkm_X_workspace_init(&ws, defaults), "init")) return;
    while (read_numbers(x, 19 + 2 * NA)) {
        to_state(x, &s);
        v = *defaults;
        if (fail(pkm_X_set_actuator_weights(&v, x + 19 + NA), "weights")) continue;
        if (fail(pkm_X_inverse_dynamics_preload(&v, &ws, &s, NULL, &r0), "inverse_dynamics")) continue;
        if (fail(pkm_X_inverse_dynamics_preload(&v, &ws, &s, x + 19, &r), "preload")) continue;
        if (fail(pkm_X_inverse_jacobian(&v, &ws, &s, jac), "inverse_jacobian")) continue;
        if (fail(pkm_X_forward_dynamics(&v, &ws, &s, r.actuator_efforts, NULL, accel), "forward_dynamics")) continue;
        printf("ok");
        group(r0.actuator_efforts, NA);
        group(r.actuator_efforts, NA);
        group(r.platform_wrench, DOF);
        group(&r.inverse_jacobian[0][0], NA * DOF);
        group(r.actuator_positions, NA);
        group(r.actuator_velocities, NA);
        group(r.actuator_accelerations, NA);
        group(jac, NA * DOF);
        group(accel, DOF);
        printf("\n");
    }
}

/* (the status is taken before the check is evaluated: C leaves the order of arguments open) */
static void report(const char *what, pkm_X_status st, int unchanged)
{
    printf("%s %s %d\n", what, pkm_X_status_name(st), unchanged);
}

/* the fields a refused setter must leave as they were (struct padding is not compared) */
static int same_values(const pkm_X_values *a, const pkm_X_values *b)
{
    return !memcmp(a->actuator_weights, b->actuator_weights, sizeof a->actuator_weights)
           && !memcmp(a->packed_geometry, b->packed_geometry, sizeof a->packed_geometry) && a->ready == b->ready;
}

static void errors(const pkm_X_values *defaults)
{
    double x[19], preload[NA], weights[NA], tau[NA], accel[DOF];
    pkm_X_values v = *defaults;
    pkm_X_workspace ws, before;
    pkm_X_state s;
    pkm_X_result r;
    pkm_X_status st;
    int k;
    if (!read_numbers(x, 19) || fail(pkm_X_workspace_init(&ws, defaults), "init")) return;
    to_state(x, &s);
    for (k = 0; k < NA; k++) { preload[k] = 1.0; weights[k] = 2.0; tau[k] = 0.0; }
    preload[NA - 1] = NAN;
    before = ws;
    st = pkm_X_inverse_dynamics_preload(&v, &ws, &s, preload, &r);
    report("nan_preload", st, !memcmp(ws.q, before.q, sizeof ws.q));
    st = pkm_X_inverse_dynamics_preload(&v, &ws, &s, NULL, NULL);
    report("null_result", st, !memcmp(ws.q, before.q, sizeof ws.q));
    weights[NA - 1] = 0.0;
    st = pkm_X_set_actuator_weights(&v, weights);
    report("zero_weight", st, same_values(&v, defaults));
    weights[NA - 1] = -1.0;
    st = pkm_X_set_actuator_weights(&v, weights);
    report("negative_weight", st, same_values(&v, defaults));
    weights[NA - 1] = NAN;
    st = pkm_X_set_actuator_weights(&v, weights);
    report("nan_weight", st, same_values(&v, defaults));
    st = pkm_X_set_actuator_weights(&v, NULL);
    report("null_weights", st, same_values(&v, defaults));
    v.actuator_weights[0] = -1.0;
    st = pkm_X_values_update(&v);
    report("edited_weight", st, v.ready == 0);
    v = *defaults;
    tau[NA - 1] = NAN;
    before = ws;
    st = pkm_X_forward_dynamics(&v, &ws, &s, tau, NULL, accel);
    report("nan_effort", st, !memcmp(ws.q, before.q, sizeof ws.q));
    weights[NA - 1] = 2.0;
    st = pkm_X_set_actuator_weights(&v, weights);
    report("good_weights", st, v.actuator_weights[NA - 1] == 2.0);
}

int main(int argc, char **argv)
{
    pkm_X_values defaults;
    pkm_X_default_values(&defaults);
    if (argc == 2 && !strcmp(argv[1], "stream")) stream(&defaults);
    else if (argc == 2 && !strcmp(argv[1], "errors")) errors(&defaults);
    else return 2;
    return 0;
}
