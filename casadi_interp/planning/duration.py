"""Searching over the duration T: the shortest T at which the fast attempts plan within every
limit (a failure's suggested duration, and ``duration="min"``)."""

from __future__ import annotations

import dataclasses
import time
from typing import Protocol

import numpy as np

from ..nlp.spec import ProblemSpec
from ..results.result import AttemptRecord, PlanResult
from ..robot.ik import ik_solutions
from ..solvers.free_time import descend, ipopt_free_time
from ..task.task import MIN_TIME_INTERVALS
from . import seed
from .attempt import SQP, Attempt, Built, Candidate, Case, Seed, candidate, record, rng
from .outcome import ResultPlanner, make_result
from .seeding import branch_guess


class SearchPlanner(ResultPlanner, Protocol):
    """What the duration search uses of the :class:`~casadi_interp.planning.planner.Planner` (which
    calls this module, so the type is stated here, not imported)."""

    @property
    def build_time(self) -> float: ...
    @property
    def _intervals_given(self) -> bool: ...
    def attempts(self, spec: ProblemSpec | None = None) -> tuple[Attempt, ...]: ...
    def _attempt_all(self, case: Case, attempts: tuple[Attempt, ...] | None = None
                     ) -> tuple[Candidate | None, list[AttemptRecord], float]: ...  # fmt: skip
    def _build(self, spec: ProblemSpec, solver: str, history: bool | None = None) -> Built: ...
    def _run(self, attempt: Attempt, case: Case, guesses: list[np.ndarray]) -> Candidate: ...
    def _stage1(self, case: Case, solver: str = SQP) -> tuple: ...


def feasible(planner: SearchPlanner, case: Case, duration: float,
             engine: str | None = None) -> Candidate | None:  # fmt: skip
    """The plan the fast attempts (paper-seeded, then dense, on the primary back-end, or on
    ``engine``) find for ``case`` in ``duration`` [s], if it passes the dense check."""
    c = Case(case.X0, case.target, float(duration), case.spec, case.via, case.collision, case.paths)
    attempts = planner.attempts(c.spec)
    first = attempts[0].solver
    quick = tuple(dataclasses.replace(a, solver=engine or first) for a in attempts
                  if a.seed in (Seed.PAPER, Seed.PREVIOUS) and a.solver == first)  # fmt: skip
    best, _, _ = planner._attempt_all(c, quick)
    return best if best is not None and best.check.ok else None


def shortest_duration(planner: SearchPlanner, case: Case, *, lower: float, upper: float,
                      rel_tol: float = 0.1, abs_tol: float = 0.0, budget: float = 1.0,
                      engine: str | None = None) -> tuple[float, Candidate] | None:  # fmt: skip
    """(T, plan): a duration in (lower, upper] known to work (planned here, dense-checked),
    within ``rel_tol`` (or ``abs_tol`` [s]) of the shortest that works found by bracketing
    and bisection: grow T by 1.25× from ``lower`` until a plan passes, then bisect
    [last failure, first success]. Feasibility need not be monotone in T (a non-zero end
    twist can make it not): what holds is that the T returned works and the bisection's
    lower end did not. None if nothing up to ``upper`` works within ``budget`` seconds."""
    t0 = time.perf_counter()
    lo, T = lower, lower
    hit: tuple[float, Candidate] | None = None
    while T < upper and time.perf_counter() - t0 < budget:
        T = min(upper, T * 1.25)
        cand = feasible(planner, case, T, engine)
        if cand is not None:
            hit = (T, cand)
            break
        lo = T
    if hit is None:
        return None
    while (hit[0] - lo > max(rel_tol * lo, abs_tol)
           and time.perf_counter() - t0 < budget):  # fmt: skip
        mid = 0.5 * (lo + hit[0])
        cand = feasible(planner, case, mid, engine)
        if cand is not None:
            hit = (mid, cand)
        else:
            lo = mid
    return hit


def velocity_bound(planner: SearchPlanner, case: Case, T: float) -> float:
    """A lower bound on T: no joint can cover its travel to an end state (stage 1 at T,
    else the nearest IK branch) faster than at its velocity limit all the way [s]."""
    c = Case(case.X0, case.target, T, case.spec, case.via, case.collision, case.paths)
    end, loss, _, _ = planner._stage1(c)
    q_end = end[0] if loss <= 1e-4 else None
    if q_end is None:
        sols = ik_solutions(planner.robot, case.target, rng(7), q_ref=case.X0[0])
        q_end = sols[0] if sols else None
    if q_end is None:
        return 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.abs(q_end - case.X0[0]) / planner.robot.v_max
    return float(np.max(np.where(np.isfinite(t), t, 0.0)))


def plan_min_time(planner: SearchPlanner, case: Case, max_duration: float, t_start: float,
                   raise_on_failure: bool) -> PlanResult:  # fmt: skip
    """duration="min": the shortest T at which a plan meets every limit on the dense grid.
    Without via-points, T is a decision variable (:func:`free_time_min`); with them (their
    times are absolute), bracketing and bisection (:func:`bisect_min_time`)."""
    primary = planner.attempts(case.spec)[0].solver
    if case.via or case.spec.formulation != "reach":
        return bisect_min_time(planner, case, max_duration, t_start, raise_on_failure)
    if primary in FREE_TIME_ENGINES and primary != SQP:
        return ipopt_min_time(planner, case, max_duration, t_start, raise_on_failure, primary)
    return free_time_min(planner, case, max_duration, t_start, raise_on_failure, primary)


#: the engines that take T as a decision variable: the free-time SQP and Ipopt on the free-time
#: form of the same NLP (:attr:`casadi_interp.nlp.problem.Problem.free_time`)
FREE_TIME_ENGINES = (SQP, "ipopt", "ipopt-lbfgs")



def _bracket(planner: SearchPlanner, case: Case, max_duration: float,
             engine: str | None = None):  # fmt: skip
    """(lower, found): the velocity bound on T, and a duration the engine (default: the
    primary) plans within a factor 2 above it (``shortest_duration``'s (T, candidate), or
    None): where a free-time descent starts."""
    lower = max(0.05, velocity_bound(planner, case, max_duration))
    return lower, shortest_duration(planner, case, lower=lower / 1.25, upper=max_duration,
                                    rel_tol=1.0, budget=60.0, engine=engine)  # fmt: skip

def ipopt_min_time(planner: SearchPlanner, case: Case, max_duration: float, t_start: float,
                   raise_on_failure: bool, engine: str) -> PlanResult:  # fmt: skip
    """T as a decision variable on Ipopt: bracket a duration the engine plans (as
    :func:`free_time_min`), minimise T over the free-time NLP from its plan, on the plan's own
    intervals (Ipopt's exact Hessian on k = 24 costs ~40 s to build and ~45 s to solve on
    Table IV, for T* 0.962 s; on k = 6 1.4 s and 0.3 s, T* 1.099 s); the plan at T* must pass
    the dense check (else the bisection)."""
    lower, found = _bracket(planner, case, max_duration)
    if found is None:
        return _no_plan(planner, case, max_duration, t_start, raise_on_failure)
    T_b, cand_b = found
    spec = cand_b.attempt.spec
    U = cand_b.report.x.reshape(spec.intervals, -1)
    built = planner._build(spec, engine)
    c0 = Case(case.X0, case.target, T_b, spec, (), case.collision, case.paths)
    sol = ipopt_free_time(built.problem, engine).solve(c0.params(built), T_b, U, lower / 1.25,
                                                       T_b)  # fmt: skip
    c = Case(case.X0, case.target, sol.T, spec, (), case.collision, case.paths)
    attempt = Attempt("reach/minimum-time (ipopt, T a variable)", spec, Seed.PREVIOUS, engine)
    cand = candidate(planner.robot, built, attempt, c, c.params(built), sol.report)
    if not cand.check.ok or sol.T >= T_b:
        return bisect_min_time(planner, case, max_duration, t_start, raise_on_failure)
    records = [AttemptRecord("minimum-time search", f"T* = {sol.T:.6g} s ({engine} with T a"
                             f" decision variable from the plan at {T_b:.4g} s on"
                             f" {spec.intervals} intervals; a local minimum)", True),
               record(cand, time.perf_counter() - t_start)]  # fmt: skip
    return make_result(planner, c, cand, records, time.perf_counter() - t_start,
                       planner.build_time, raise_on_failure)  # fmt: skip


def _no_plan(planner: SearchPlanner, case: Case, max_duration: float, t_start: float,
             raise_on_failure: bool) -> PlanResult:  # fmt: skip
    """Nothing up to max_duration: the full attempts there say why (a failed result)."""
    c = Case(case.X0, case.target, max_duration, case.spec, case.via, case.collision, case.paths)
    best, records, bt = planner._attempt_all(c)
    records.insert(0, AttemptRecord("minimum-time search", "no plan found up to"
                                    f" max_duration = {max_duration:g} s", False))
    return make_result(planner, c, best, records, time.perf_counter() - t_start,
                        planner.build_time + bt, raise_on_failure)  # fmt: skip


#: the limits' margin at the constraint points while descending in T: 0.5 % instead of the
#: fixed-T default 2 % (k = 24 short intervals overshoot little between points); a plan that
#: fails the dense check is descended again with the default margin
FINE_MARGIN = 0.005
#: the tightness check of duration="min": a fresh fixed-T plan at TIGHT·T* must fail
TIGHT = 0.99
CHECK_ITERATIONS = 40
#: ... and gives up after this many elastic steps (an infeasible linearisation each: where the
#: check failed on Table IV it ran its 40 iterations in elastic mode, 0.9 s on 24 intervals)
CHECK_ELASTIC = 3


def free_time_min(planner: SearchPlanner, case: Case, max_duration: float, t_start: float,
                  raise_on_failure: bool, engine: str = SQP) -> PlanResult:  # fmt: skip
    """T as a decision variable: bracket a first duration T_b that the fast attempts plan
    (growing 1.25× from the velocity bound); plan each other IK branch of the target at
    1.25·T_b; descend from every one of these plans with the free-time SQP
    (:mod:`casadi_interp.solvers.free_time`; on the limits with a 0.5 % margin, else the
    default one) and keep the shortest. The descent cannot change the arm's end configuration,
    hence the branches. What is guaranteed: the T returned works (dense check) and is a local
    minimum of the free-time NLP up to the early stop; it is not a global minimum (the
    benchmark counts how often a plain plan at 0.98·T* still succeeds).

    On an ``engine`` without T as a variable (sqp-gn, slsqp) the search runs on the dense
    SQP — the same NLP — on the plan's own intervals, and the engine then plans at T* from
    the SQP's plan: its own plan is the answer when it passes the dense check (else the
    bisection on the engine). Bisecting on SLSQP alone took 70 s on Table IV; SLSQP on the 24
    intervals of the SQP's search, 400 s."""
    lower, found = _bracket(planner, case, max_duration, SQP)
    if found is None:
        return _no_plan(planner, case, max_duration, t_start, raise_on_failure)
    T_b, cand_b = found
    spec = cand_b.attempt.spec
    # another engine confirms T* on the plan's own intervals: SLSQP needed 400 s on 24
    split = 1 if planner._intervals_given or engine != SQP else (
        -(-MIN_TIME_INTERVALS // spec.intervals))  # fmt: skip
    k = spec.intervals * split
    # first the case's own constraint points with the fine margin (cheap), then the points
    # of the attempt that planned T_b (maybe the dense one) with the default margin
    tries = [dataclasses.replace(case.spec, intervals=k, margin=FINE_MARGIN),
             dataclasses.replace(spec, intervals=k)]  # fmt: skip
    best: tuple[float, Candidate] | None = None
    how = ""
    for T0, cand in [(T_b, cand_b), *_branch_plans(planner, case, cand_b, T_b * 1.25,
                                                    max_duration)]:  # fmt: skip
        s0 = cand.attempt.spec
        # the plan on k intervals: the same trajectory, each interval split
        U = np.repeat(cand.report.x.reshape(s0.intervals, -1), k // s0.intervals, axis=0)
        for fine in tries:
            hit = _descend(planner, case, fine, T0, U)
            if hit is not None and hit[0] < T0:
                if best is None or hit[0] < best[0]:
                    best = hit
                    how = (f"free-time SQP from the plan at {T0:.4g} s on {k} intervals,"
                           f" {hit[1].report.iterations} iterations, margin {fine.margin:g},"
                           f" {fine.constraint_points} points per interval")  # fmt: skip
                break
    if best is None:  # the descent found nothing shorter that passes: the bisection instead
        return bisect_min_time(planner, case, max_duration, t_start, raise_on_failure)
    # the descent stops on a degenerate vertex short of the minimum: a fresh fixed-T solve at
    # 0.99·T* (steered to the same end state, the smooth objective) often still plans; then
    # descend again from there, until that solve fails (T* within 1 % of what it finds)
    for _ in range(4):
        T_try = TIGHT * best[0]
        fresh = _steered(planner, case, best[1], T_try, tries[0])
        if fresh is None:
            how += f"; a fresh plan at {TIGHT:g}·T* failed"
            break
        hit = _descend(planner, case, tries[0], T_try, fresh.trajectory.controls)
        best = hit if hit is not None and hit[0] < T_try else (T_try, fresh)
        how += f"; re-descended from a fresh plan at {T_try:.4g} s"
    T, cand = best
    spec = dataclasses.replace(case.spec, intervals=cand.attempt.spec.intervals)
    c = Case(case.X0, case.target, T, spec, case.via, case.collision, case.paths)
    if engine != SQP:  # the named engine plans at T* itself, from the SQP's plan
        att = Attempt(f"reach/minimum-time ({engine} at T*)", cand.attempt.spec, Seed.PREVIOUS,
                      engine)  # fmt: skip
        own = planner._run(att, c, [cand.report.x])
        if not own.check.ok:
            return bisect_min_time(planner, case, max_duration, t_start, raise_on_failure)
        how += f"; {engine} planned at T* from the SQP's plan"
        cand = own
    records = [AttemptRecord("minimum-time search", f"T* = {T:.6g} s ({how}; a local minimum:"
                             " feasibility is not monotone in T)", True),
               record(cand, time.perf_counter() - t_start)]  # fmt: skip
    return make_result(planner, c, cand, records, time.perf_counter() - t_start,
                       planner.build_time, raise_on_failure)  # fmt: skip


def _steered(planner: SearchPlanner, case: Case, best: Candidate, T: float,
             spec) -> Candidate | None:  # fmt: skip
    """The fixed-T SQP at T [s] on ``spec`` (the default margin), from a minimum-jerk guess
    steered to ``best``'s end state: its plan if it passes the dense check."""
    s = dataclasses.replace(spec, margin=case.spec.margin)
    end = best.trajectory.state(best.trajectory.duration)
    end[2:] = 0.0
    guess = seed.steer_controls(s.order, s.intervals, case.X0, end, T).ravel()
    c = Case(case.X0, case.target, T, s, (), case.collision, case.paths)
    built = planner._build(s, SQP)
    p = c.params(built)
    # a check, not the plan: 40 iterations (where it plans it converges in ~10–30; a failure
    # otherwise runs the SQP's 100 in elastic mode, ~1 s on 24 intervals)
    rep = built.backend.solve(guess, p, max_iter=CHECK_ITERATIONS,
                              max_elastic=CHECK_ELASTIC)  # type: ignore[call-arg]
    attempt = Attempt("reach/steered (minimum time)", s, Seed.IK, SQP)
    cand = candidate(planner.robot, built, attempt, c, p, rep)
    return cand if cand.check.ok else None


def _branch_plans(planner: SearchPlanner, case: Case, cand_b: Candidate, T: float,
                  max_duration: float,
                  branches: int = 3) -> list[tuple[float, Candidate]]:  # fmt: skip
    """Plans at T [s] (the fast SQP attempt, steered to each of the nearest ``branches`` IK
    solutions whose configuration differs from ``cand_b``'s end) that pass the dense check."""
    if T > max_duration:
        return []
    robot, s = planner.robot, cand_b.attempt.spec
    q_end = cand_b.trajectory.state(cand_b.trajectory.duration)[0]
    sols = ik_solutions(robot, case.target, rng(7), q_ref=case.X0[0]) or []
    c = Case(case.X0, case.target, T, s, case.via, case.collision, case.paths)
    attempt = Attempt("reach/ik-seeded (minimum time)", s, Seed.IK, SQP)
    out = []
    for q_star in sols[:branches]:
        if np.max(np.abs(q_star - q_end)) < 1e-3:
            continue  # the bracketing plan's own branch
        cand = planner._run(attempt, c, [branch_guess(robot, c, q_star)])
        if cand.check.ok:
            out.append((T, cand))
    return out


def _descend(planner: SearchPlanner, case: Case, spec, T0: float,
             U0: np.ndarray) -> tuple[float, Candidate] | None:  # fmt: skip
    """The free-time SQP on ``spec``'s rows from the plan U0 (k, m) at T0 [s]: (T, its plan)
    if the plan passes the dense check."""
    built = planner._build(spec, SQP)
    p = Case(case.X0, case.target, T0, spec, (), case.collision, case.paths).params(built)
    sol = descend(built.backend, p, T0, U0, max_iter=40)  # type: ignore[arg-type]
    c = Case(case.X0, case.target, sol.T, spec, (), case.collision, case.paths)
    attempt = Attempt("reach/minimum-time", spec, Seed.PREVIOUS, SQP)
    cand = candidate(planner.robot, built, attempt, c, c.params(built), sol.report)
    return (sol.T, cand) if cand.check.ok else None


def bisect_min_time(planner: SearchPlanner, case: Case, max_duration: float, t_start: float,
                    raise_on_failure: bool) -> PlanResult:  # fmt: skip
    """duration="min" with via-points: the shortest T (to 1 % or 5 ms) at which a plan meets
    every limit on the dense grid — bracketing and bisection with the fast attempts, then 2 %
    steps down with every attempt until the full planner fails; via-point times stay
    absolute."""
    lower = max(0.05, case.via[-1].time * 1.0001 if case.via else 0.05,
                velocity_bound(planner, case, max_duration))
    found = shortest_duration(planner, case, lower=lower / 1.25, upper=max_duration,
                                   rel_tol=0.01, abs_tol=0.005, budget=60.0)  # fmt: skip
    if found is None:
        return _no_plan(planner, case, max_duration, t_start, raise_on_failure)
    T, cand = found
    # the search's feasibility test runs the fast attempts only; every attempt (IK seeds, Ipopt)
    # may still plan a little shorter: step down by 2 % while the full plan succeeds, so that
    # the T returned is feasible and the full planner fails at 0.98·T (what is guaranteed:
    # feasibility need not be monotone in T)
    for _ in range(25):
        if time.perf_counter() - t_start > 60.0:
            break
        c = Case(case.X0, case.target, 0.98 * T, case.spec, case.via, case.collision, case.paths)
        if c.via and c.T <= c.via[-1].time:
            break
        best, _, _ = planner._attempt_all(c)
        if best is None or not best.check.ok:
            break
        T, cand = c.T, best
    c = Case(case.X0, case.target, T, case.spec, case.via, case.collision, case.paths)
    rec = record(cand, time.perf_counter() - t_start)
    records = [AttemptRecord("minimum-time search", f"T* = {T:.6g} s (the full planner fails"
                             f" at 0.98 T* = {0.98 * T:.6g} s)", True), rec]
    return make_result(planner, c, cand, records, time.perf_counter() - t_start, planner.build_time,
                        raise_on_failure)  # fmt: skip

