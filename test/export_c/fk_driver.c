/* Forward-kinematics driver of an exported C library (pkm_X is replaced by the test with pkm_<robot>).
   fk_driver         per stdin line of PKM_X_N_ACTUATORS actuator positions: "OK iterations x y z qx qy qz qw"
                     or "error STATUS"; each line starts from the last solution (the first from home)
   fk_driver flip    the same with the sign of the home assembly mode flipped (every solution is then
                     in "another" mode)
   fk_driver bad     NULL arguments and non-finite input: one status name per line */
#include "pkm_X.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static int bad_arguments(const pkm_X_values *v, pkm_X_workspace *ws)
{
    pkm_X_state pose;
    double q[PKM_X_N_ACTUATORS];
    int k;
    pkm_X_home_state(v, &pose);
    for (k = 0; k < PKM_X_N_ACTUATORS; k++) q[k] = 0.0;
    printf("%s\n", pkm_X_status_name(pkm_X_forward_kinematics(NULL, ws, q, &pose, NULL)));
    printf("%s\n", pkm_X_status_name(pkm_X_forward_kinematics(v, ws, NULL, &pose, NULL)));
    printf("%s\n", pkm_X_status_name(pkm_X_forward_kinematics(v, ws, q, NULL, NULL)));
    q[0] = NAN;
    printf("%s\n", pkm_X_status_name(pkm_X_forward_kinematics(v, ws, q, &pose, NULL)));
    printf("%s\n", pkm_X_status_name(pkm_X_home_state(v, NULL)));
    return 0;
}

int main(int argc, char **argv)
{
    pkm_X_values v;
    pkm_X_workspace ws;
    pkm_X_state pose;
    double q[PKM_X_N_ACTUATORS];
    int st, k, iterations;
    pkm_X_default_values(&v);
    st = pkm_X_workspace_init(&ws, &v);
    if (st || pkm_X_home_state(&v, &pose)) { printf("init %s\n", pkm_X_status_name(st)); return 1; }
    if (argc > 1 && strcmp(argv[1], "bad") == 0) return bad_arguments(&v, &ws);
    if (argc > 1 && strcmp(argv[1], "flip") == 0) v.home_mode_sign = -v.home_mode_sign;
    for (;;) {
        pkm_X_state trial = pose;
        for (k = 0; k < PKM_X_N_ACTUATORS; k++) if (scanf("%lf", &q[k]) != 1) return 0;
        st = pkm_X_forward_kinematics(&v, &ws, q, &trial, &iterations);
        if (st) { printf("error %s\n", pkm_X_status_name(st)); continue; }
        pose = trial;
        printf("OK %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", iterations, pose.position[0], pose.position[1],
               pose.position[2], pose.quaternion[0], pose.quaternion[1], pose.quaternion[2], pose.quaternion[3]);
    }
}
