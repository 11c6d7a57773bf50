/* Plans with the generated C planner (ci_plan) to a target given on the command line, prints
 * the result and the time per plan over R repetitions, and writes the plan as CSV sampled by
 * ci_traj_sample (t, q, qd, qdd; SI units).
 *
 *     ./plan_example x y z  r00 r01 r02 r10 r11 r12 r20 r21 r22  vx vy vz  wx wy wz
 *                    [T [CSV [R]]]
 *
 * position [m], rotation row-major, linear [m/s] and angular [rad/s] velocity, base frame;
 * T duration [s] (default 2), CSV output file (default plan.csv), R repetitions (default
 * 1000). Starts from rest at q = 0. Exit status: 0 planned, 1 planning failed, 2 usage.
 */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "casadi_interp_plan.h"
#include "casadi_interp_traj.h"

#if CI_PLAN_DOF != CI_DOF || CI_PLAN_ORDER != CI_ORDER || CI_PLAN_INTERVALS != CI_INTERVALS
#error "casadi_interp_plan.h and casadi_interp_traj.h are of different structures"
#endif
#if !CI_PLAN_CLASSIC
#error "this example plans full pose-and-twist targets (ci_plan); a task's planner takes the NLP's parameter vector: ci_plan_p (see casadi_interp_plan.h)"
#endif

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv) {
    ci_target tg;
    ci_plan_info info;
    double v[18], T = 2.0, start[CI_ORDER * CI_DOF] = {0}, U[CI_INTERVALS * CI_DOF];
    double out[(CI_ORDER + 1) * CI_DOF], t0, per;
    const char *csv = "plan.csv";
    long reps = 1000, r;
    int i, j, code = 0;
    void *work;
    FILE *f;
    if (argc < 19 || argc > 22) {
        fprintf(stderr, "usage: %s x y z r00..r22 vx vy vz wx wy wz [T [CSV [R]]]\n", argv[0]);
        return 2;
    }
    for (i = 0; i < 18; i++) v[i] = strtod(argv[1 + i], 0);
    if (argc > 19) T = strtod(argv[19], 0);
    if (argc > 20) csv = argv[20];
    if (argc > 21) reps = strtol(argv[21], 0, 10);
    if (reps < 1) reps = 1;
    for (i = 0; i < 3; i++) {
        tg.position[i] = v[i];
        tg.linear_velocity[i] = v[12 + i];
        tg.angular_velocity[i] = v[15 + i];
    }
    for (i = 0; i < 9; i++) tg.rotation[i] = v[3 + i];
    work = malloc(ci_plan_work_size());
    if (!work) return 2;
    t0 = now();
    for (r = 0; r < reps; r++) code = ci_plan(&tg, start, T, U, &info, work);
    per = (now() - t0) / reps;
    free(work);
    printf("status %d (%s), %d SQP iterations (stage 1: %d in %d trial(s), loss %.3g)\n", code,
           ci_plan_status(code), info.iterations, info.stage1_iterations, info.stage1_trials,
           info.stage1_loss);
    printf("errors: position %.3g m, rotation %.3g, twist %.3g\n", info.position_error,
           info.rotation_error, info.twist_error);
    printf("largest |value|/limit (dense, %d samples): position %.3f, velocity %.3f, torque "
           "%.3f\n", info.dense_samples, info.max_ratio_position, info.max_ratio_velocity,
           info.max_ratio_torque);
    printf("time per plan: %.3f ms (%ld repetitions)\n", 1e3 * per, reps);
    if (code == CI_PLAN_BAD_INPUT) return 1;
    f = fopen(csv, "w");
    if (!f) {
        perror(csv);
        return 2;
    }
    fprintf(f, "t");
    for (i = 0; i < 3; i++)
        for (j = 0; j < CI_DOF; j++) fprintf(f, ",%s%d", i == 0 ? "q" : i == 1 ? "qd" : "qdd", j + 1);
    fprintf(f, "\n");
    /* the sampler has CI_DURATION baked in; from rest, a plan of duration T is that of
     * CI_DURATION in time scaled by c = CI_DURATION / T: q^(d)(t) = c^d q0^(d)(c t), with
     * the controls scaled by c^-CI_ORDER */
    {
        double c = CI_DURATION / T, sc = 1.0;
        for (i = 0; i < CI_ORDER; i++) sc /= c;
        for (i = 0; i < CI_INTERVALS * CI_DOF; i++) U[i] *= sc;
    }
    for (r = 0; r <= 1000; r++) { /* ci_traj_sample on the planned controls, 1001 times */
        double t = T * r / 1000.0, c = CI_DURATION / T, p = 1.0;
        ci_traj_sample(U, start, t * c, out);
        fprintf(f, "%.6f", t);
        for (i = 0; i < 3; i++, p *= c)
            for (j = 0; j < CI_DOF; j++) fprintf(f, ",%.17g", p * out[i * CI_DOF + j]);
        fprintf(f, "\n");
    }
    fclose(f);
    printf("wrote %s\n", csv);
    return code == CI_PLAN_OK ? 0 : 1;
}
