/* Timing driver of an exported C library (bench/bench_c.py replaces pkm_X with pkm_<robot>).
   stdin: N, then N states of 19 numbers.
   bench_c_driver single PASSES        -> efforts of pass 1, then "single <median ns> <mean ns> <leg_ik evals/call>"
   bench_c_driver batch THREADS CHUNK REPEAT -> "batch <states/s wall> <states> <states per CPU-second>":
       every thread owns one workspace and takes whole chunks, each started from the home solution
       (warm start per chunk); the CPU-time rate says what one core does when it is not shared */
#define _POSIX_C_SOURCE 200809L
#include "pkm_X.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static pkm_X_values values;
static pkm_X_state *states;
static int n_states;

static double now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return 1e9 * (double)t.tv_sec + (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int single(int passes)
{
    pkm_X_workspace ws;
    pkm_X_result r;
    double *times = (double *)malloc(sizeof(double) * (size_t)passes * (size_t)n_states), mean = 0.0, evals = 0.0;
    int p, s, k, n = 0;
    for (p = 0; p < passes; p++) {
        pkm_X_workspace_init(&ws, &values);
        for (s = 0; s < n_states; s++) {
            double t0 = now_ns();
            int st = pkm_X_inverse_dynamics(&values, &ws, &states[s], &r);
            times[n] = now_ns() - t0;
            mean += times[n++];
            evals += r.ik_evaluations;
            if (p == 0) {
                if (st) printf("error %s\n", pkm_X_status_name(st));
                else { for (k = 0; k < PKM_X_N_ACTUATORS; k++) printf(k ? " %.17g" : "%.17g", r.actuator_efforts[k]); printf("\n"); }
            }
        }
    }
    qsort(times, (size_t)n, sizeof(double), cmp);
    printf("single %.1f %.1f %.3f\n", times[n / 2], mean / n, evals / n);
    free(times);
    return 0;
}

typedef struct { int chunk, repeat, thread, threads; long done; double cpu_s; } job;

static double cpu_s(void)
{
    struct timespec t;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void *worker(void *arg)
{
    job *jb = (job *)arg;
    pkm_X_workspace ws;
    pkm_X_result r;
    int rep, c, s, n_chunks = n_states / jb->chunk;
    double t0 = cpu_s();
    pkm_X_workspace_init(&ws, &values);
    for (rep = 0; rep < jb->repeat; rep++)
        for (c = jb->thread; c < n_chunks; c += jb->threads) {
            pkm_X_workspace_reset(&ws);          /* a chunk starts warm from home, like a fresh stream */
            for (s = c * jb->chunk; s < (c + 1) * jb->chunk; s++)
                if (pkm_X_inverse_dynamics(&values, &ws, &states[s], &r) == PKM_X_OK) jb->done++;
        }
    jb->cpu_s = cpu_s() - t0;
    return NULL;
}

static int batch(int threads, int chunk, int repeat)
{
    pthread_t t[64];
    job jobs[64];
    long done = 0;
    double t0, cpu = 0.0;
    int i;
    if (threads < 1 || threads > 64 || chunk < 1) return 2;
    t0 = now_ns();
    for (i = 0; i < threads; i++) {
        jobs[i].chunk = chunk; jobs[i].repeat = repeat; jobs[i].thread = i; jobs[i].threads = threads; jobs[i].done = 0;
        pthread_create(&t[i], NULL, worker, &jobs[i]);
    }
    for (i = 0; i < threads; i++) { pthread_join(t[i], NULL); done += jobs[i].done; cpu += jobs[i].cpu_s; }
    printf("batch %.1f %ld %.1f\n", (double)done / ((now_ns() - t0) * 1e-9), done, (double)done / cpu);
    return 0;
}

int main(int argc, char **argv)
{
    int s, k;
    if (argc < 3 || scanf("%d", &n_states) != 1 || n_states < 1) return 2;
    states = (pkm_X_state *)calloc((size_t)n_states, sizeof *states);
    for (s = 0; s < n_states; s++) {
        double x[19];
        for (k = 0; k < 19; k++) if (scanf("%lf", &x[k]) != 1) return 2;
        memcpy(states[s].position, x, sizeof(double) * 3);
        memcpy(states[s].quaternion, x + 3, sizeof(double) * 4);
        memcpy(states[s].linear_velocity, x + 7, sizeof(double) * 3);
        memcpy(states[s].angular_velocity, x + 10, sizeof(double) * 3);
        memcpy(states[s].linear_acceleration, x + 13, sizeof(double) * 3);
        memcpy(states[s].angular_acceleration, x + 16, sizeof(double) * 3);
    }
    pkm_X_default_values(&values);
    if (!strcmp(argv[1], "single")) return single(atoi(argv[2]));
    if (!strcmp(argv[1], "batch") && argc == 5) return batch(atoi(argv[2]), atoi(argv[3]), atoi(argv[4]));
    return 2;
}
