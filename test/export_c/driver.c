/* Test driver of an exported C library (pkm_X is replaced by the test with pkm_<robot>).
   driver params                 packed parameters after default_values, then after values_update
   driver geometry               the same of the packed geometry G
   driver constants I V ...      efforts of stdin states after set_constant(I, V) ...
   driver payload M CX CY CZ I6  efforts after set_payload
   driver gravity GX GY GZ       efforts after set_gravity
   driver poison Q1 .. QN        efforts of stdin states from a warm start whose leg 1 joints are Q1 .. QN
   driver update                 efforts of stdin states after values_update (home IK solved in C)
   driver home R0 .. R8          efforts after values_update with this home_rotation (row-major)
   driver terms                  per stdin state: M c g | Y | J (three lines)
   driver torsion                3T2R: per stdin state the efforts, psi, orientation, w, dw, tau_s6 (one line)
   driver forward W1 .. WDOF     per stdin state: efforts of its accelerations | forward dynamics under them + W
   driver threads N              two pthreads (forward / reversed stream), separate workspaces, N passes, each
                                 against the same stream run alone: "identical K" or "differ K"
   driver fuzz N                 random and bad states, bad arguments: statuses only, never UB */
#include "pkm_X.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_STATES 4096

static pkm_X_state states[MAX_STATES];
static int n_states;
static pkm_X_values values;

static void read_states(void)
{
    double x[19];
    while (n_states < MAX_STATES) {
        int k;
        for (k = 0; k < 19; k++) if (scanf("%lf", &x[k]) != 1) return;
        for (k = 0; k < 3; k++) {
            states[n_states].position[k] = x[k]; states[n_states].linear_velocity[k] = x[7 + k];
            states[n_states].angular_velocity[k] = x[10 + k]; states[n_states].linear_acceleration[k] = x[13 + k];
            states[n_states].angular_acceleration[k] = x[16 + k];
        }
        for (k = 0; k < 4; k++) states[n_states].quaternion[k] = x[3 + k];
        n_states++;
    }
}

static void print_row(const double *a, int n)
{
    int k;
    for (k = 0; k < n; k++) printf(k ? " %.17g" : "%.17g", a[k]);
}

static int run_efforts_from(const double *leg1, int n_leg1)
{
    pkm_X_workspace ws;
    pkm_X_result r;
    int s, st = pkm_X_workspace_init(&ws, &values);
    if (st) { printf("init %s\n", pkm_X_status_name(st)); return 1; }
    for (s = 0; s < n_leg1 && s < PKM_X_N_LEG_JOINTS; s++) ws.q[s] = leg1[s];
    read_states();
    for (s = 0; s < n_states; s++) {
        st = pkm_X_inverse_dynamics(&values, &ws, &states[s], &r);
        if (st) printf("error %s", pkm_X_status_name(st)); else print_row(r.actuator_efforts, PKM_X_N_ACTUATORS);
        printf("\n");
    }
    return 0;
}

static int run_efforts(void)
{
    return run_efforts_from(NULL, 0);
}

static int run_terms(void)
{
    pkm_X_workspace ws;
    double m[PKM_X_DOF * PKM_X_DOF], c[PKM_X_DOF], g[PKM_X_DOF], y[PKM_X_DOF * PKM_X_N_REGRESSOR];
    double j[PKM_X_DOF * PKM_X_DOF];
    int s;
    pkm_X_workspace_init(&ws, &values);
    read_states();
    for (s = 0; s < n_states; s++) {
        if (pkm_X_dynamics_terms(&values, &ws, &states[s], m, c, g) || pkm_X_regressor(&values, &ws, &states[s], y)
            || pkm_X_inverse_jacobian(&values, &ws, &states[s], j)) { printf("error\nerror\nerror\n"); continue; }
        print_row(m, PKM_X_DOF * PKM_X_DOF); printf(" "); print_row(c, PKM_X_DOF); printf(" ");
        print_row(g, PKM_X_DOF); printf("\n");
        print_row(y, PKM_X_DOF * PKM_X_N_REGRESSOR); printf("\n");
        print_row(j, PKM_X_DOF * PKM_X_DOF); printf("\n");
    }
    return 0;
}

#ifdef PKM_X_DEPENDENT_TORSION
/* 3T2R: per state the efforts, then psi, the orientation, w, dw and tau_s6 of the result (one line) */
static int run_torsion(void)
{
    pkm_X_workspace ws;
    pkm_X_result r;
    int s, st = pkm_X_workspace_init(&ws, &values);
    if (st) { printf("init %s\n", pkm_X_status_name(st)); return 1; }
    read_states();
    for (s = 0; s < n_states; s++) {
        st = pkm_X_inverse_dynamics(&values, &ws, &states[s], &r);
        if (st) { printf("error %s\n", pkm_X_status_name(st)); continue; }
        print_row(r.actuator_efforts, PKM_X_N_ACTUATORS); printf(" %.17g ", r.torsion);
        print_row(r.orientation, 4); printf(" "); print_row(r.angular_velocity, 3); printf(" ");
        print_row(r.angular_acceleration, 3); printf(" "); print_row(r.full_wrench, 6); printf("\n");
    }
    return 0;
}
#endif

static int run_forward(int argc, char **argv)
{
    pkm_X_workspace ws;
    pkm_X_result r;
    double w[PKM_X_DOF], acc[PKM_X_DOF];
    int s, k, st;
    if (argc != 2 + PKM_X_DOF) { printf("usage: forward W1 .. W%d\n", PKM_X_DOF); return 1; }
    for (k = 0; k < PKM_X_DOF; k++) w[k] = strtod(argv[2 + k], NULL);
    pkm_X_workspace_init(&ws, &values);
    read_states();
    for (s = 0; s < n_states; s++) {
        st = pkm_X_inverse_dynamics(&values, &ws, &states[s], &r);
        if (!st) st = pkm_X_forward_dynamics(&values, &ws, &states[s], r.actuator_efforts, w, acc);
        if (st) { printf("error %s\nerror\n", pkm_X_status_name(st)); continue; }
        print_row(r.actuator_efforts, PKM_X_N_ACTUATORS); printf("\n");
        print_row(acc, PKM_X_DOF); printf("\n");
    }
    return 0;
}

typedef struct { int passes, reverse; double *out; } job;

/* one stream per thread: forward or reversed state order (different data in flight at the same time) */
static void *worker(void *arg)
{
    job *jb = (job *)arg;
    pkm_X_workspace ws;
    pkm_X_result r;
    int p, s, k;
    pkm_X_workspace_init(&ws, &values);
    for (p = 0; p < jb->passes; p++)
        for (s = 0; s < n_states; s++) {
            const int idx = jb->reverse ? n_states - 1 - s : s;
            int st = pkm_X_inverse_dynamics(&values, &ws, &states[idx], &r);
            for (k = 0; k < PKM_X_N_ACTUATORS; k++)
                jb->out[(p * n_states + s) * PKM_X_N_ACTUATORS + k] = st ? -1e300 * st : r.actuator_efforts[k];
        }
    return NULL;
}

/* each thread's results against the same stream run alone, bit for bit */
static int run_threads(int passes)
{
    pthread_t t[2];
    job jobs[2], alone[2];
    size_t n;
    int i, same = 1;
    read_states();
    n = (size_t)passes * (size_t)n_states * PKM_X_N_ACTUATORS;
    for (i = 0; i < 2; i++) {
        alone[i].passes = jobs[i].passes = passes;
        alone[i].reverse = jobs[i].reverse = i;
        alone[i].out = (double *)calloc(n, sizeof(double));
        jobs[i].out = (double *)calloc(n, sizeof(double));
        worker(&alone[i]);
    }
    for (i = 0; i < 2; i++) pthread_create(&t[i], NULL, worker, &jobs[i]);
    for (i = 0; i < 2; i++) pthread_join(t[i], NULL);
    for (i = 0; i < 2; i++) {
        same = same && memcmp(jobs[i].out, alone[i].out, n * sizeof(double)) == 0;
        free(jobs[i].out); free(alone[i].out);
    }
    printf(same ? "identical %lu\n" : "differ %lu\n", (unsigned long)n);
    return 0;
}

static double uniform(unsigned long *seed, double lo, double hi)
{
    *seed = *seed * 6364136223846793005UL + 1442695040888963407UL;
    return lo + (hi - lo) * (double)((*seed >> 11) & 0xFFFFFFFFFFFFFUL) / 4503599627370496.0;
}

static int run_fuzz(int n)
{
    static const double specials[] = {0.0, 1.0, -1.0, 1e300, -1e300, 1e-300, 5.0, 0.5};
    pkm_X_workspace ws, raw;
    pkm_X_result r;
    pkm_X_values broken;
    unsigned long seed = 12345;
    int counts[16] = {0}, i, k, st;
    double nan = strtod("nan", NULL), inf = strtod("inf", NULL);
    memset(&raw, 0, sizeof raw);
    pkm_X_workspace_init(&ws, &values);
    read_states();
    for (i = 0; i < n; i++) {
        pkm_X_state s = states[i % (n_states ? n_states : 1)];
        double *flat[6];
        flat[0] = s.position; flat[1] = s.quaternion; flat[2] = s.linear_velocity; flat[3] = s.angular_velocity;
        flat[4] = s.linear_acceleration; flat[5] = s.angular_acceleration;
        switch (i % 5) {
        case 0: break;                                                   /* as given */
        case 1: flat[(int)uniform(&seed, 0, 6)][(int)uniform(&seed, 0, 3)] = i % 2 ? nan : inf; break;
        case 2: for (k = 0; k < 3; k++) s.position[k] += uniform(&seed, -2.0, 2.0); break;   /* unreachable */
        case 3: flat[(int)uniform(&seed, 0, 6)][(int)uniform(&seed, 0, 3)] = specials[i % 8]; break;
        default: for (k = 0; k < 4; k++) s.quaternion[k] = uniform(&seed, -1.0, 1.0); break;
        }
        st = pkm_X_inverse_dynamics(&values, &ws, &s, &r);
        if (st < 0 || st > 13) { printf("bad status %d\n", st); return 1; }
        if (st == PKM_X_OK)
            for (k = 0; k < PKM_X_N_ACTUATORS; k++)
                if (!(fabs(r.actuator_efforts[k]) < HUGE_VAL)) { printf("non-finite ok result\n"); return 1; }
        counts[st]++;
    }
    /* bad arguments and states of the API itself */
    counts[pkm_X_inverse_dynamics(NULL, &ws, &states[0], &r)]++;
    counts[pkm_X_inverse_dynamics(&values, NULL, &states[0], &r)]++;
    counts[pkm_X_inverse_dynamics(&values, &ws, NULL, &r)]++;
    counts[pkm_X_inverse_dynamics(&values, &ws, &states[0], NULL)]++;
    counts[pkm_X_inverse_dynamics(&values, &raw, &states[0], &r)]++;          /* not initialised */
    broken = values;
    broken.platform.m = -1.0;
    counts[pkm_X_values_update(&broken)]++;
    counts[pkm_X_inverse_dynamics(&broken, &ws, &states[0], &r)]++;
    counts[pkm_X_set_constant(&broken, -1, 1.0)]++;
    {
        const double inertia[6] = {0.01, 0.01, 0.01, 0.0, 0.0, 0.0};
        counts[pkm_X_set_payload(&values, nan, states[0].position, inertia)]++;
    }
    counts[pkm_X_set_gravity(&values, NULL)]++;
    counts[pkm_X_workspace_init(&raw, &broken)]++;
    for (i = 0; i < 14; i++) printf("%s %d\n", pkm_X_status_name((pkm_X_status)i), counts[i]);
    printf("%s\n", pkm_X_status_string((pkm_X_status)99));
    return 0;
}

int main(int argc, char **argv)
{
    int i;
    pkm_X_default_values(&values);
    if (argc < 2) return 2;
    if (!strcmp(argv[1], "params") || !strcmp(argv[1], "geometry")) {
        const int geometry = !strcmp(argv[1], "geometry");
        const double *packed = geometry ? values.packed_geometry : values.packed_parameters;
        const int n = geometry ? PKM_X_N_GEOMETRY : PKM_X_N_PARAMETERS;
        print_row(packed, n); printf("\n");
        i = pkm_X_values_update(&values);
        print_row(packed, n); printf("\n%d\n", i);
        return 0;
    }
    if (!strcmp(argv[1], "constants")) {
        for (i = 2; i + 1 < argc; i += 2) {
            int st = pkm_X_set_constant(&values, atoi(argv[i]), strtod(argv[i + 1], NULL));
            if (st) { printf("set_constant %s\n", pkm_X_status_name(st)); return 1; }
        }
        return run_efforts();
    }
    if (!strcmp(argv[1], "payload") && argc == 12) {
        double com[3], inertia[6];
        for (i = 0; i < 3; i++) com[i] = strtod(argv[3 + i], NULL);
        for (i = 0; i < 6; i++) inertia[i] = strtod(argv[6 + i], NULL);
        if (pkm_X_set_payload(&values, strtod(argv[2], NULL), com, inertia)) { printf("set_payload failed\n"); return 1; }
        return run_efforts();
    }
    if (!strcmp(argv[1], "gravity") && argc == 5) {
        double g[3];
        for (i = 0; i < 3; i++) g[i] = strtod(argv[2 + i], NULL);
        if (pkm_X_set_gravity(&values, g)) { printf("set_gravity failed\n"); return 1; }
        return run_efforts();
    }
    if (!strcmp(argv[1], "poison") && argc == 2 + PKM_X_N_LEG_JOINTS) {
        double q[PKM_X_N_LEG_JOINTS];
        for (i = 0; i < PKM_X_N_LEG_JOINTS; i++) q[i] = strtod(argv[2 + i], NULL);
        return run_efforts_from(q, PKM_X_N_LEG_JOINTS);
    }
    if (!strcmp(argv[1], "home") && argc == 11) {
        for (i = 0; i < 9; i++) values.home_rotation[i] = strtod(argv[2 + i], NULL);
        i = pkm_X_values_update(&values);
        if (i) { printf("values_update %s\n", pkm_X_status_name(i)); return 1; }
        return run_efforts();
    }
    if (!strcmp(argv[1], "update")) {
        i = pkm_X_values_update(&values);
        if (i) { printf("values_update %s\n", pkm_X_status_name(i)); return 1; }
        return run_efforts();
    }
    if (!strcmp(argv[1], "terms")) return run_terms();
#ifdef PKM_X_DEPENDENT_TORSION
    if (!strcmp(argv[1], "torsion")) return run_torsion();
#endif
    if (!strcmp(argv[1], "forward")) return run_forward(argc, argv);
    if (!strcmp(argv[1], "threads") && argc == 3) return run_threads(atoi(argv[2]));
    if (!strcmp(argv[1], "fuzz") && argc == 3) return run_fuzz(atoi(argv[2]));
    return 2;
}
