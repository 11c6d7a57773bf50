/* Replays the plan baked into casadi_interp_traj.c: prints t, q, qd, qdd as CSV on N + 1
 * evenly spaced times over [0, CI_DURATION] (SI units: s, rad, rad/s, rad/s^2).
 *
 *     ./example [N]        (N >= 1 steps, default 10)
 */
#include <stdio.h>
#include <stdlib.h>

#include "casadi_interp_traj.h"

int main(int argc, char **argv) {
    double out[(CI_ORDER + 1) * CI_DOF];
    long steps = 10, i;
    int d, j;
    if (argc > 2) {
        fprintf(stderr, "usage: %s [steps >= 1]\n", argv[0]);
        return 2;
    }
    if (argc == 2) {
        char *end;
        steps = strtol(argv[1], &end, 10);
        if (*argv[1] == '\0' || *end != '\0' || steps < 1) {
            fprintf(stderr, "%s: steps must be an integer >= 1, got '%s'\n", argv[0], argv[1]);
            return 2;
        }
    }
    printf("t");
    for (d = 0; d < 3; ++d)
        for (j = 0; j < CI_DOF; ++j) printf(",%s%d", d == 0 ? "q" : d == 1 ? "qd" : "qdd", j + 1);
    printf("\n");
    for (i = 0; i <= steps; ++i) {
        const double t = CI_DURATION * (double)i / (double)steps;
        if (ci_traj_sample(ci_traj_controls, ci_traj_start, t, out) != 0) {
            fprintf(stderr, "%s: cannot sample t = %g\n", argv[0], t);
            return 1;
        }
        printf("%.17g", t);
        for (d = 0; d < 3; ++d) /* derivatives above the chain order are zero */
            for (j = 0; j < CI_DOF; ++j) printf(",%.17g", d <= CI_ORDER ? out[d * CI_DOF + j] : 0.0);
        printf("\n");
    }
    return 0;
}
