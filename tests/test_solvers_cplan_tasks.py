"""The generated C planner for every task family the Python SQP plans (issue #19, items 3-4):
partial goals (position, axis, tolerances, free twist), a JointTarget, via-points (pose,
position, q), end="smooth", the workspace (obstacle, floor, self-collision) and path
constraints (LinePath, KeepAxis, MaxTcpSpeed, MaxTcpAcceleration, TcpBox).

Each family appears once in a combined task (benchmarks/random_tasks.py GROUPS: one structure,
one compile each). Per structure: ci_plan_p (through ctypes, the library codegen=True loads)
against the Python SQP under the same rule (stage 1, the steered reach SQP, verify.check) —
the same success, the same controls to 1e-8 (also in structure A's flat valley: the SQP's
Newton steps near a solution, sqp_core.Options.newton_feas) and
objectives to 1e-9 —, the C plan passing verify.check (the
independent numpy oracle: dense grid, goals, distances, path rows), and codegen=True's plan
against the in-memory one. The seeds were picked (from the first 12) so that each structure has
two plans that succeed and, for A, C, D and F, one whose first attempt fails in both; agreement
over 200 seeds per family, and where 1e-8 still does not hold (partial goals whose exact
curvature the convexification cannot make definite: the projected curvature's linear crawl),
is benchmarks/bench_cplan.py --families. Then strict C99
and ASan/UBSan on a task build with bad parameter vectors."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.codegen.cplan import reference_case, task_case
from casadi_interp.compiled import cache
from casadi_interp.motion.trajectory import Trajectory
from casadi_interp.solvers import native

from .test_solvers_cplan import PLAN_C

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
if str(BENCH) not in sys.path:
    sys.path.insert(0, str(BENCH))

from random_tasks import GROUPS, combined  # noqa: E402

T, TOL = 2.0, 1e-8
X0 = np.zeros((4, 6))
#: per structure: seeds where the Python SQP's first attempt plans, and one where it fails
SEEDS = {"A": (0, 1, 7), "B": (0, 1, 2), "C": (2, 6, 0), "D": (2, 5, 0), "E": (0, 1, 2),
         "F": (1, 2, 0)}  # fmt: skip


@pytest.fixture(scope="module")
def fast_cache(tmp_path_factory):
    """A fresh cache, and the C compiled at -O0 (IEEE order is kept at every level: no
    -ffast-math, no -march; the arithmetic is the -O3 build's, the compile 5x shorter)."""
    mp = pytest.MonkeyPatch()
    mp.setenv(cache.CACHE_ENV, str(tmp_path_factory.mktemp("cache") / "ci"))
    flags = {name: ("-std=c99", "-O0") for name in native.SOURCE_FLAGS}
    mp.setattr(native, "SOURCE_FLAGS", flags)
    mp.setattr(native, "PLAN_CFLAGS", tuple(f for fl in flags.values() for f in fl))
    native.forget()
    yield
    mp.undo()
    native.forget()


@pytest.fixture(scope="module")
def py(irb120):
    return ci.Planner(irb120, solver="sqp")


def _agree(U, Up):
    return np.abs(U - Up).max() / (1 + np.abs(Up).max())


@pytest.mark.parametrize("group", sorted(GROUPS))
def test_c_planner_agrees_with_the_python_sqp(group, irb120, py, fast_cache):
    """ci_plan_p on the NLP's p (Problem.parameters) and the Python SQP under the same rule:
    the same success, controls to 1e-8; each C plan passes verify.check on its own; the
    parameter layout in the header is Problem.parameters'; a task build has no ci_plan."""
    cases = [_case(py, irb120, group, s) for s in SEEDS[group]]
    cp = native.compiled_planner(irb120, cases[0].spec)
    assert cp is not None
    header = (cp.path.parent / "casadi_interp_plan.h").read_text()
    built = py._build(cases[0].spec, "sqp")
    assert f"#define CI_PLAN_NP {built.problem.n_p} " in header
    assert f"#define CI_PLAN_GOALS {len(built.problem.goals)} " in header
    assert "#define CI_PLAN_CLASSIC 0 " in header  # ci_plan_p only: no ci_target entry
    with pytest.raises(ci.CodegenError, match="ci_plan_p"):
        cp.plan(ci.paper_target(), X0, T)
    oks = []
    for case in cases:
        code, U, info = cp.plan_p(case.params(built))
        ok, Up = reference_case(py, case)
        assert (code == 0) == ok, (group, code, info)
        oks.append(ok)
        if ok:
            assert _agree(U, Up) <= TOL, (group, _agree(U, Up))
            p = case.params(built)
            fc, fp = built.backend.objective(U.ravel(), p), built.backend.objective(Up.ravel(), p)
            assert abs(fc - fp) <= 1e-9 * (1 + abs(fp)), (group, fc, fp)
            chk = case.check(Trajectory(case.T, case.X0, U, robot=irb120), irb120)
            assert chk.ok and chk.target_reached, chk.violations[:3]
            assert info["goal_violation"] <= 1e-8
            assert info["dense_samples"] > 0
        # without its dense check (codegen=True: verify.check decides) the C plans the same
        code2, U2, info2 = cp.plan_p(case.params(built), dense_check=False)
        assert info2["dense_samples"] == 0
        if code in (0, 7):  # CI_PLAN_OK, CI_PLAN_LIMITS_BETWEEN: the SQP's result is final
            assert np.array_equal(U2, U) and code2 in ((0,) if code == 0 else (0, 7))
    assert sum(oks) >= 2


def _case(py, robot, group, seed):
    goal, kw = combined(robot, group, seed)
    return task_case(py, goal, T, X0, **kw)


@pytest.mark.parametrize("group", sorted(GROUPS))
def test_codegen_true_plans_the_task_in_c(group, irb120, fast_cache):
    """Planner(codegen=True): the first attempt is the C planner (solver "c") for the task, it
    passes the dense check and is the result, with the in-memory planner's controls to 1e-8."""
    goal, kw = combined(irb120, group, SEEDS[group][0])
    res = ci.plan(irb120, goal, T, start=X0, codegen=True, **kw)
    mem = ci.plan(irb120, goal, T, start=X0, solver="sqp", **kw)
    assert res.success and res.attempts[0].solver == "c" and res.attempts[0].success
    assert mem.attempts[0].solver == "sqp"
    assert _agree(res.controls, mem.controls) <= TOL


DRIVER = r"""
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "casadi_interp_plan.h"
#define NU (CI_PLAN_INTERVALS * CI_PLAN_DOF)
static const double P0[CI_PLAN_NP] = {@P@};
static int bad(const double *p, int nullwork) {
    double U[NU]; int i, code; void *w = malloc(ci_plan_work_size()); ci_plan_info info;
    for (i = 0; i < NU; i++) U[i] = 12345.0;
    code = ci_plan_p(p, U, &info, nullwork ? 0 : w);
    for (i = 0; i < NU; i++) if (U[i] != 12345.0) code = -1;  /* controls untouched */
    free(w); return code;
}
int main(void) {
    double p[CI_PLAN_NP], U[NU]; int i; void *w = malloc(ci_plan_work_size());
    double E[CI_PLAN_ORDER * CI_PLAN_DOF], V[NU];
    int code = ci_plan_p(P0, U, 0, w);
    printf("plan %d\n", code);
    for (i = 0; i < NU; i++) printf("u %.17g\n", U[i]);
    /* the same plan in two halves: stage 1's end state, then the reach steered to it */
    printf("stage1 %d\n", ci_plan_p_stage1(P0, E, V, 0, w));
    printf("from_end %d\n", ci_plan_p_from_end(P0, E, V, 0, w, 0));
    for (i = 0; i < NU; i++) printf("v %.17g\n", V[i]);
    E[1] = NAN; printf("end_nan %d\n", ci_plan_p_from_end(P0, E, V, 0, w, 0));
    printf("end_null %d\n", ci_plan_p_from_end(P0, 0, V, 0, w, 0));
    memcpy(p, P0, sizeof p); p[CI_PLAN_P_GOAL + 1] = NAN; printf("nan_goal %d\n", bad(p, 0));
    memcpy(p, P0, sizeof p); p[CI_PLAN_NP - 2] = NAN; printf("nan_late %d\n", bad(p, 0));
    memcpy(p, P0, sizeof p); p[CI_PLAN_P_T] = 0.0; printf("t_zero %d\n", bad(p, 0));
    memcpy(p, P0, sizeof p); p[CI_PLAN_P_T] = -1.0; printf("t_negative %d\n", bad(p, 0));
    memcpy(p, P0, sizeof p); p[CI_PLAN_P_T] = INFINITY; printf("t_inf %d\n", bad(p, 0));
    memcpy(p, P0, sizeof p); p[CI_PLAN_P_VIA] = p[CI_PLAN_P_T]; printf("via_late %d\n", bad(p, 0));
    memcpy(p, P0, sizeof p); p[0] = 10.0; printf("start_outside %d\n", bad(p, 0));
    printf("null_work %d\n", bad(P0, 1));
    printf("null_p %d\n", ci_plan_p(0, U, 0, w));
    free(w);
    return 0;
}
"""


def test_strict_c99_sanitizers_and_bad_parameters(irb120, py, fast_cache, tmp_path):
    """A task build (via-point, obstacle, path rows: group F): -std=c99 -Wall -Wextra -Werror
    -pedantic under -fsanitize=address,undefined, no report; ci_plan_p's plan equals the
    ctypes one; NaN anywhere in p, T <= 0 or infinite, a via time at T, a start outside the
    limits and NULL pointers return CI_PLAN_BAD_INPUT (1) with the controls untouched;
    ci_plan_p_stage1 then ci_plan_p_from_end (stage 1's end state) make ci_plan_p's plan bit
    for bit, and a NaN or NULL end state is bad input too."""
    case = _case(py, irb120, "F", SEEDS["F"][0])
    cp = native.compiled_planner(irb120, case.spec)
    p = case.params(py._build(case.spec, "sqp"))
    code, U, _ = cp.plan_p(p)
    src = cp.path.parent
    for name in [*PLAN_C, "casadi_interp_plan.h", "casadi_interp_plan_fns.h"]:
        (tmp_path / name).write_text((src / name).read_text())
    (tmp_path / "driver.c").write_text(DRIVER.replace("@P@", ", ".join(float(v).hex()
                                                                        for v in p)))
    strict = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic"]
    san = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all"]
    # the planner and the driver instrumented; CasADi's functions strict but not (a minute
    # under the sanitizers: its own code, not the planner's indexing)
    for cmd in (["gcc", *strict, "-O0", "-c", PLAN_C[1], "-o", "fns.o"],
                ["gcc", *strict, "-O1", "-g", *san, "-I.", "driver.c", PLAN_C[0], "fns.o",
                 "-o", "drv", "-lm"]):  # fmt: skip
        subprocess.run(cmd, cwd=tmp_path, check=True, capture_output=True, text=True)
    r = subprocess.run(["./drv"], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0 and not r.stderr, r.stderr[-3000:]
    lines = [ln.split() for ln in r.stdout.splitlines()]
    out = {ln[0]: int(ln[1]) for ln in lines if ln[0] not in ("u", "v")}
    Uc = np.array([float(ln[1]) for ln in lines if ln[0] == "u"]).reshape(U.shape)
    Vc = np.array([float(ln[1]) for ln in lines if ln[0] == "v"]).reshape(U.shape)
    assert out["plan"] == code
    np.testing.assert_array_equal(Uc, U)
    assert out["stage1"] == 0 and out["from_end"] == code  # the split: the same plan
    np.testing.assert_array_equal(Vc, U)
    for key in ("nan_goal", "nan_late", "t_zero", "t_negative", "t_inf", "via_late",
                "start_outside", "null_work", "null_p", "end_nan", "end_null"):  # fmt: skip
        assert out[key] == 1, key


def test_the_c_dense_check_catches_a_distance_dip_between_points(irb120, py, fast_cache):
    """An obstacle task (random_tasks "obstacle", seed 109) whose reach SQP keeps the distance
    rows at the constraint points while link 6 dips below the 10 mm clearance between them: the
    C planner's dense check says so (CI_PLAN_LIMITS_BETWEEN, quantity 5 = distance, at the
    time verify.check finds), as the Python rule does."""
    case = _case(py, irb120, "obstacle", 109)
    cp = native.compiled_planner(irb120, case.spec)
    code, U, info = cp.plan_p(case.params(py._build(case.spec, "sqp")))
    ok, _ = reference_case(py, case)
    chk = case.check(Trajectory(case.T, case.X0, U, robot=irb120), irb120)
    assert not ok and not chk.ok and code == 7 and info["violated_quantity"] == 5
    hit = chk.violations[0]
    assert hit.distance < hit.clearance and abs(info["violated_time"] - hit.time) <= 0.01
