"""Dense SQP back-end (solver="sqp") against Ipopt, in one process.

    python benchmarks/bench_sqp.py [--runs 20] [--targets 20]

1. Table IV plan, median over --runs for each solver, and the ratio.
2. A per-part breakdown of one "sqp" plan (medians over the runs): stage 1 (eq. 12 at the
   knots), the reach solve, the dense check, and inside the SQP the nonlinear function
   evaluations and the DAQP QPs (timed by wrapping them here; the library is not changed).
3. --targets random witness-feasible IRB-120 targets (random_targets.py): successes and
   median / p95 plan time per solver, and stage 1 with "sqp" vs CasADi's "sqp-gn".
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from random_targets import witnessed_targets  # noqa: E402

import casadi_interp as ci  # noqa: E402
from casadi_interp.check import verify  # noqa: E402
from casadi_interp.solvers import sqp, sqp_core, sqp_function  # noqa: E402

TIMERS: dict[str, list[float]] = {}


def _timed(name, fn):
    def wrapper(*a, **kw):
        t0 = time.perf_counter()
        try:
            return fn(*a, **kw)
        finally:
            TIMERS.setdefault(name, []).append(time.perf_counter() - t0)

    return wrapper


def _instrument():
    sqp_core._qp = _timed("QP (DAQP)", sqp_core._qp)
    sqp_core._elastic_qp = _timed("QP (DAQP)", sqp_core._elastic_qp)
    sqp_function.SqpFunction.evaluate = _timed("nonlinear function",
                                               sqp_function.SqpFunction.evaluate)
    sqp.SqpBackend.solve = _timed("SQP solve (all)", sqp.SqpBackend.solve)
    verify.check = _timed("dense check", verify.check)  # planning.attempt calls verify.check
    ci.Planner._stage1 = _timed("stage 1", ci.Planner._stage1)  # what plan() calls


def _plan_times(robot, target, solver, runs):
    ci.plan(robot, target, 2.0, solver=solver)  # build once
    out = []
    for _ in range(runs):
        t0 = time.perf_counter()
        res = ci.plan(robot, target, 2.0, solver=solver)
        out.append(time.perf_counter() - t0)
    return out, res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--targets", type=int, default=20)
    a = ap.parse_args()
    robot = ci.load_robot("irb120")
    target = ci.paper_target()

    med = {}
    for solver in ("sqp", "ipopt"):
        ts, res = _plan_times(robot, target, solver, a.runs)
        med[solver] = statistics.median(ts)
        print(f"Table IV, {solver:6s}: median {med[solver] * 1e3:7.2f} ms over {a.runs} runs,"
              f" min {min(ts) * 1e3:.2f} ms, status {res.status}, iterations {res.iterations},"
              f" attempt {res.attempts[-1].name}")  # fmt: skip
    print(f"ratio ipopt / sqp: {med['ipopt'] / med['sqp']:.1f}x")

    _instrument()
    ci.plan(robot, target, 2.0, solver="sqp")
    per_plan: dict[str, list[float]] = {}
    counts: dict[str, int] = {}
    totals = []
    for _ in range(a.runs):
        TIMERS.clear()
        t0 = time.perf_counter()
        ci.plan(robot, target, 2.0, solver="sqp")
        totals.append(time.perf_counter() - t0)
        for k, v in TIMERS.items():
            per_plan.setdefault(k, []).append(sum(v))
            counts[k] = len(v)
    total = statistics.median(totals) * 1e3
    print(f"\nbreakdown of one 'sqp' plan (median of {a.runs}; {total:.2f} ms instrumented):")
    for k in ("stage 1", "SQP solve (all)", "nonlinear function", "QP (DAQP)", "dense check"):
        if k in per_plan:
            print(f"  {k:20s} {statistics.median(per_plan[k]) * 1e3:7.2f} ms  ({counts[k]} calls)")
    print("  (SQP solve (all) covers stage 1's SQP runs and the reach solve)")

    print(f"\n{a.targets} random witness-feasible IRB-120 targets (seed 5), T = 2 s:")
    targets = [t for t, _, _ in witnessed_targets(robot, a.targets, seed=5)]
    for solver in ("sqp", "ipopt"):
        ts, ok = [], 0
        for t in targets:
            t0 = time.perf_counter()
            res = ci.plan(robot, t, 2.0, solver=solver, raise_on_failure=False)
            ts.append(time.perf_counter() - t0)
            ok += res.success
        print(f"  {solver:6s}: {ok}/{len(targets)} solved, median {np.median(ts) * 1e3:7.2f} ms,"
              f" p95 {np.percentile(ts, 95) * 1e3:7.2f} ms")  # fmt: skip
    print("  stage 1 (eq. 12 at the knots, up to 3 seeded starts) reaching loss < 1e-12:")
    X0 = np.zeros((4, robot.dof))
    for s1 in ("sqp", "sqp-gn"):
        p = ci.Planner(robot, solver="sqp")
        ok, ts = 0, []
        for t in targets:
            t0 = time.perf_counter()
            _, loss, _, _ = p.stage1(t, 2.0, X0, solver=s1)
            ts.append(time.perf_counter() - t0)
            ok += loss < 1e-12
        print(f"    {s1:7s}: {ok}/{len(targets)}, median {np.median(ts) * 1e3:.2f} ms,"
              f" p95 {np.percentile(ts, 95) * 1e3:.2f} ms")  # fmt: skip


if __name__ == "__main__":
    main()
