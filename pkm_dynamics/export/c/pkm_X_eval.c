/* pkm_X_eval: one state per stdin line (19 numbers: x y z qx qy qz qw vx vy vz wx wy wz ax ay az
   dwx dwy dwz), one line per state on stdout: the actuator efforts (%.17g, space-separated) or
   "error <STATUS> <reason>". Warm-starts the IK along the stream (the reference consumer of the API). */
#include "pkm_X.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define LINE_MAX_CHARS 4096

static int parse_state(const char *line, pkm_X_state *s)
{
    double x[19];
    const char *p = line;
    char *end;
    int n = 0, k;
    while (n < 19) {
        x[n] = strtod(p, &end);
        if (end == p) break;
        p = end;
        n++;
    }
    while (*p == ' ' || *p == '\t' || *p == '\r' || *p == '\n') p++;
    if (n != 19 || *p != '\0') return 0;
    for (k = 0; k < 3; k++) {
        s->position[k] = x[k]; s->linear_velocity[k] = x[7 + k]; s->angular_velocity[k] = x[10 + k];
        s->linear_acceleration[k] = x[13 + k]; s->angular_acceleration[k] = x[16 + k];
    }
    for (k = 0; k < 4; k++) s->quaternion[k] = x[3 + k];
    return 1;
}

int main(void)
{
    static char line[LINE_MAX_CHARS];
    pkm_X_values values;
    pkm_X_workspace ws;
    pkm_X_state state;
    pkm_X_result r;
    pkm_X_status st;
    int k;
    pkm_X_default_values(&values);
    st = pkm_X_workspace_init(&ws, &values);
    if (st != PKM_X_OK) {
        fprintf(stderr, "pkm_X_eval: no IK solution at home from ik_seed: %s\n", pkm_X_status_string(st));
        return 2;
    }
    while (fgets(line, sizeof line, stdin)) {
        size_t len = strlen(line);
        if (len == sizeof line - 1 && line[len - 1] != '\n') {     /* overlong: skip the rest */
            int ch;
            while ((ch = getchar()) != EOF && ch != '\n') {}
            printf("error %s line longer than %d characters\n", pkm_X_status_name(PKM_X_INVALID_ARGUMENT),
                   LINE_MAX_CHARS - 2);
            continue;
        }
        if (!parse_state(line, &state)) {
            printf("error %s expected 19 numbers: x y z qx qy qz qw vx vy vz wx wy wz ax ay az dwx dwy dwz\n",
                   pkm_X_status_name(PKM_X_INVALID_ARGUMENT));
            continue;
        }
        st = pkm_X_inverse_dynamics(&values, &ws, &state, &r);
        if (st != PKM_X_OK) {
            printf("error %s ", pkm_X_status_name(st));
            if (r.failed_leg >= 0) printf("leg %d: ", r.failed_leg + 1);
            printf("%s", pkm_X_status_string(st));
            if (st >= PKM_X_IK_NOT_CONVERGED && st <= PKM_X_PARALLEL_SINGULAR) printf(" (%.3g)", r.detail);
            printf("\n");
            continue;
        }
        for (k = 0; k < PKM_X_N_ACTUATORS; k++) printf(k ? " %.17g" : "%.17g", r.actuator_efforts[k]);
        printf("\n");
    }
    return 0;
}
