/* pkm_X_eval: the library's line protocol on stdin/stdout (the reference consumer of the API and
   a test tool). The IK warm-starts along the stream.

   Input: one state per line, 19 numbers separated by blanks:
       x y z qx qy qz qw vx vy vz wx wy wz ax ay az dwx dwy dwz
   A line is the bytes up to a newline, or up to the end of the input if the last line has none
   (a carriage return before the newline is accepted).

   Output: exactly one line per input line, whatever it holds, flushed at once (a coprocess that
   writes one line and waits gets its answer):
       the efforts    PKM_X_N_ACTUATORS numbers (%.17g) separated by one space, or
       an error line  "error <STATUS> <reason>"
   STATUS is the pkm_X_status_name() of the status, a word of A-Z and _; reason is text on the
   same line, and never quotes the input. A line that is not a state is INVALID_ARGUMENT, with the
   first of these reasons that applies: "line longer than <N> bytes" (N = LINE_MAX_BYTES; the rest
   of the line is read and dropped, so the next line is the next state), "NUL byte in the line"
   (bytes after a NUL are not ignored: the whole line is refused), "expected 19 numbers: x y z ..."
   (an empty line too). A state the library refuses gives its status, "leg <i>: " for a leg error,
   the status text and a detail number.

   Exit status: 0 at the end of the input, 1 on a read or write error, 2 if the default values
   have no IK solution at home (nothing is read then). */
#include "pkm_X.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define LINE_MAX_BYTES 4094    /* longest accepted line, without its newline */
#define LINE_OVERLONG 1
#define LINE_HAS_NUL 2

/* The next line of stdin into line (LINE_MAX_BYTES + 1 bytes, NUL-terminated, without the
   newline); *flags gets LINE_OVERLONG / LINE_HAS_NUL. Returns 0 at the end of the input (no byte
   left), else 1. Every byte up to the newline is consumed, however many there are. */
static int read_line(char *line, int *flags)
{
    size_t n = 0, length = 0;
    int ch, any = 0;
    *flags = 0;
    while ((ch = getchar()) != EOF) {
        any = 1;
        if (ch == '\n') break;
        if (ch == '\0') *flags |= LINE_HAS_NUL;
        if (length < LINE_MAX_BYTES) line[n++] = (char)ch;
        else *flags |= LINE_OVERLONG;
        length++;
    }
    line[n] = '\0';
    return any;
}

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
    while (*p == ' ' || *p == '\t' || *p == '\r') p++;
    if (n != 19 || *p != '\0') return 0;
    for (k = 0; k < 3; k++) {
        s->position[k] = x[k]; s->linear_velocity[k] = x[7 + k]; s->angular_velocity[k] = x[10 + k];
        s->linear_acceleration[k] = x[13 + k]; s->angular_acceleration[k] = x[16 + k];
    }
    for (k = 0; k < 4; k++) s->quaternion[k] = x[3 + k];
    return 1;
}

/* The one output line of an input line (without the newline). */
static void answer(const char *line, int flags, const pkm_X_values *values, pkm_X_workspace *ws)
{
    const char *invalid = pkm_X_status_name(PKM_X_INVALID_ARGUMENT);
    pkm_X_state state;
    pkm_X_result r;
    pkm_X_status st;
    int k;
    if (flags & LINE_OVERLONG) {
        printf("error %s line longer than %d bytes", invalid, LINE_MAX_BYTES);
        return;
    }
    if (flags & LINE_HAS_NUL) {
        printf("error %s NUL byte in the line", invalid);
        return;
    }
    if (!parse_state(line, &state)) {
        printf("error %s expected 19 numbers: x y z qx qy qz qw vx vy vz wx wy wz ax ay az dwx dwy dwz", invalid);
        return;
    }
    st = pkm_X_inverse_dynamics(values, ws, &state, &r);
    if (st != PKM_X_OK) {
        printf("error %s ", pkm_X_status_name(st));
        if (r.failed_leg >= 0) printf("leg %d: ", r.failed_leg + 1);
        printf("%s", pkm_X_status_string(st));
        if (st >= PKM_X_IK_NOT_CONVERGED && st <= PKM_X_PARALLEL_SINGULAR) printf(" (%.3g)", r.detail);
        return;
    }
    for (k = 0; k < PKM_X_N_ACTUATORS; k++) printf(k ? " %.17g" : "%.17g", r.actuator_efforts[k]);
}

int main(void)
{
    static char line[LINE_MAX_BYTES + 1];
    pkm_X_values values;
    pkm_X_workspace ws;
    pkm_X_status st;
    int flags;
    pkm_X_default_values(&values);
    st = pkm_X_workspace_init(&ws, &values);
    if (st != PKM_X_OK) {
        fprintf(stderr, "pkm_X_eval: no IK solution at home from ik_seed: %s\n", pkm_X_status_string(st));
        return 2;
    }
    while (read_line(line, &flags)) {
        answer(line, flags, &values, &ws);
        putchar('\n');
        if (fflush(stdout) != 0) return 1;
    }
    return ferror(stdin) ? 1 : 0;
}
