"""The generated C planner (ci_plan) against the Python planner with solver "sqp" and the same
stopping rule (stage 1, its steered seed, the first reach attempt, verify.check): the same
success or failure and the same controls; strict C99; clean under ASan/UBSan; bad inputs;
reentrancy (two threads, two work buffers)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp import codegen
from casadi_interp.codegen.cplan import plan_sources, reference_plan
from casadi_interp.errors import CodegenError
from casadi_interp.solvers.cplan_ctypes import CPlanner

STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]
PLAN_C = ["casadi_interp_plan.c", "casadi_interp_plan_fns.c"]
T = 2.0
N_RANDOM = 120  # seeds 0-119: 80, 102 and 115 once disagreed (issue #19)
TOL = 1e-8  # controls, relative to 1 + max |U|


def random_target(robot: ci.Robot, seed: int) -> ci.Target:
    """FK of a random in-limit q, with the twist of a random q̇ (|q̇_j| ≤ 0.3 rad/s)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.q_min, robot.q_max)
    tw = robot.twist(q, rng.uniform(-0.3, 0.3, robot.dof))
    return ci.Target.from_pose(robot.fk(q), tw[:3], tw[3:])


@pytest.fixture(scope="module")
def gen(irb120, tmp_path_factory) -> Path:
    """The C planner of Table IV's structure, written by generate(planner=True), compiled."""
    out = tmp_path_factory.mktemp("cplan")
    res = ci.plan(irb120, ci.paper_target(), T, q0=np.zeros(6), solver="sqp")
    codegen.generate(res, out, planner=True)
    subprocess.run(["gcc", *STRICT, "-fPIC", "-shared", *PLAN_C, "-o", "libplan.so", "-lm"],
                   cwd=out, check=True, capture_output=True)  # fmt: skip
    return out


@pytest.fixture(scope="module")
def cplanner(gen) -> CPlanner:
    return CPlanner(gen / "libplan.so", 6, 4, 6)


@pytest.fixture(scope="module")
def pyplanner(irb120) -> ci.Planner:
    return ci.Planner(irb120, solver="sqp")


def _agree(cplanner, pyplanner, target, start):
    code, U, info = cplanner.plan(target, start, T)
    ok, Up = reference_plan(pyplanner, target, T, start)
    assert (code == 0) == ok, (code, info)
    if ok:
        err = np.abs(U - Up).max() / (1 + np.abs(Up).max())
        assert err <= TOL, err
    return code, info


def test_table4_agrees_with_python(cplanner, pyplanner):
    """Table IV from rest: C and Python both succeed with the same controls."""
    code, info = _agree(cplanner, pyplanner, ci.paper_target(), np.zeros((4, 6)))
    assert code == 0
    assert max(info["position_error"], info["rotation_error"], info["twist_error"]) <= 1e-8
    assert info["max_ratio_torque"] <= 1 + 1e-6 and info["dense_samples"] == 2005


def test_random_targets_agree_with_python(cplanner, pyplanner, irb120):
    """On seeded random FK targets the C and Python planners succeed or fail alike, and agree
    on the controls where both succeed."""
    codes = [_agree(cplanner, pyplanner, random_target(irb120, s), np.zeros((4, 6)))[0]
             for s in range(N_RANDOM)]  # fmt: skip
    assert codes.count(0) >= N_RANDOM // 2, codes


def test_a_start_at_joint_limits_agrees_with_python(cplanner, pyplanner, irb120):
    """Joints 1 and 3 resting at a limit: on the first interval the margin never tightens a
    bound past the start's own value (the points there would be infeasible otherwise), in C
    as in Python (same controls). The target keeps the wrist off its singularity (q5 ≠ 0):
    there, with a zero twist, the reach optimum is degenerate (Newton's curvature nearly
    singular along the valley of equivalent wrist angles: the C SQP's QP once stepped 2.7e-3
    along it where Python's stopped, the objective 2e-8 apart)."""
    start = np.zeros((4, 6))
    start[0, 0], start[0, 2] = irb120.q_min[0], irb120.q_max[2]
    q = start[0] + np.array([1.0, 0.3, -0.8, 0.2, 0.5, 0.4])
    code, _ = _agree(cplanner, pyplanner, ci.Target.from_pose(irb120.fk(q)), start)
    assert code == 0


def test_generated_files_and_refusals(gen, irb120):
    """generate(planner=True) writes the planner files (ci_plan for the classic task); another
    formulation or order < 3 is refused."""
    for name in ("casadi_interp_plan.h", "casadi_interp_plan.c", "casadi_interp_traj.c"):
        assert (gen / name).exists()
    assert "#define CI_PLAN_CLASSIC 1 " in (gen / "casadi_interp_plan.h").read_text()
    res = ci.plan(irb120, ci.paper_target(), T, q0=np.zeros(6), solver="sqp")
    with pytest.raises(CodegenError, match="formulation 'paper'"):
        plan_sources(_Replaced(res, problem={**res.problem, "formulation": "paper"}))
    with pytest.raises(CodegenError, match="order 2"):
        plan_sources(_Replaced(res, problem={**res.problem, "order": 2}))


class _Replaced:
    def __init__(self, res, **changes):
        self.__dict__.update({k: getattr(res, k) for k in ("robot", "target", "problem",
                                                           "extras", "trajectory")})  # fmt: skip
        self.__dict__.update(changes)


DRIVER = r"""
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "casadi_interp_plan.h"
#define NU (CI_PLAN_INTERVALS * CI_PLAN_DOF)
static ci_target tg = {{-0.0813, 0.2866, 0.1322},
    {-0.35721576260, 0.88177497685, -0.30800940380, -0.92174176105, -0.38609839017,
     -0.03633399983, -0.15096035185, 0.27092605044, 0.95068925224},
    {-0.1532, 0.1648, 0.1582}, {0.1769, 0.0309, 0.0487}};
static double start[CI_PLAN_ORDER * CI_PLAN_DOF];
typedef struct { double U[NU]; int code; } job;
static void *run(void *arg) {
    job *j = arg; void *w = malloc(ci_plan_work_size()); int i;
    for (i = 0; i < 3; i++) j->code = ci_plan(&tg, start, 2.0, j->U, 0, w);
    free(w); return 0;
}
static int bad(const ci_target *t, const double *s, double T, int nullwork) {
    double U[NU]; int i, code; void *w = malloc(ci_plan_work_size()); ci_plan_info info;
    for (i = 0; i < NU; i++) U[i] = 12345.0;
    code = ci_plan(t, s, T, U, &info, nullwork ? 0 : w);
    for (i = 0; i < NU; i++) if (U[i] != 12345.0) code = -1;  /* controls untouched */
    free(w); return code;
}
int main(void) {
    pthread_t a, b; job ja, jb; ci_target t; double s[CI_PLAN_ORDER * CI_PLAN_DOF];
    memset(start, 0, sizeof start);
    pthread_create(&a, 0, run, &ja); pthread_create(&b, 0, run, &jb);
    pthread_join(a, 0); pthread_join(b, 0);
    printf("threads %d %d %d\n", ja.code, jb.code, memcmp(ja.U, jb.U, sizeof ja.U) == 0);
    t = tg; t.position[1] = NAN; printf("nan_target %d\n", bad(&t, start, 2.0, 0));
    t = tg; t.rotation[0] += 1e-3; printf("not_orthonormal %d\n", bad(&t, start, 2.0, 0));
    printf("duration_zero %d\n", bad(&tg, start, 0.0, 0));
    printf("duration_negative %d\n", bad(&tg, start, -1.0, 0));
    memcpy(s, start, sizeof s); s[2] = NAN; printf("nan_start %d\n", bad(&tg, s, 2.0, 0));
    memcpy(s, start, sizeof s); s[1] = 3.0; printf("start_outside %d\n", bad(&tg, s, 2.0, 0));
    printf("null_work %d\n", bad(&tg, start, 2.0, 1));
    {  /* the dense check's own dynamics at a moving state; the check alone refuses NULL */
        double q[CI_PLAN_DOF], tau[CI_PLAN_DOF]; int j, fin = 1;
        void *w = malloc(ci_plan_work_size());
        for (j = 0; j < CI_PLAN_DOF; j++) q[j] = 0.3 * (j + 1);
        ci_plan_torques(q, q, q, tau);
        for (j = 0; j < CI_PLAN_DOF; j++) fin &= isfinite(tau[j]) && tau[j] != 0.0;
        printf("torques_finite %d\n", fin);
        printf("check_null %d %d\n", ci_plan_check_p(0, ja.U, 0, w),
               ci_plan_check_p(start, 0, 0, w));
        free(w);
    }
    return 0;
}
"""


def _driver(gen: Path, flags: list[str], name: str) -> dict[str, list[int]]:
    (gen / "driver.c").write_text(DRIVER)
    subprocess.run(["gcc", *flags, "-I.", "driver.c", *PLAN_C, "-o", name, "-lm", "-lpthread"],
                   cwd=gen, check=True, capture_output=True, text=True)  # fmt: skip
    r = subprocess.run([f"./{name}"], cwd=gen, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and not r.stderr, r.stderr[-3000:]
    return {ln.split()[0]: [int(v) for v in ln.split()[1:]] for ln in r.stdout.splitlines()}


def test_strict_c99_threads_and_bad_inputs(gen):
    """-std=c99 -Wall -Wextra -Werror -pedantic: warning-free; two threads with two work
    buffers give identical controls; every bad input returns CI_PLAN_BAD_INPUT (1) and leaves
    the controls untouched."""
    out = _driver(gen, [*STRICT, "-pthread"], "driver")
    assert out["threads"] == [0, 0, 1]
    for key in ("nan_target", "not_orthonormal", "duration_zero", "duration_negative",
                "nan_start", "start_outside", "null_work"):  # fmt: skip
        assert out[key] == [1], key


def test_sanitizers_clean(gen):
    """The same driver under -fsanitize=address,undefined: no report, same answers."""
    flags = ["-std=c99", "-O1", "-g", "-fsanitize=address,undefined",
             "-fno-sanitize-recover=all", "-pthread"]  # fmt: skip
    out = _driver(gen, flags, "driver_san")
    assert out["threads"] == [0, 0, 1]
    assert out["null_work"] == [1]
    assert out["torques_finite"] == [1] and out["check_null"] == [1, 1]
