"""Searching over the duration T: the shortest T at which the fast attempts plan within every
limit (a failure's suggested duration, and ``duration="min"``)."""

from __future__ import annotations

import dataclasses
import time
from typing import Protocol

import numpy as np

from ..nlp import rules
from ..nlp.spec import ProblemSpec
from ..results.result import AttemptRecord, PlanResult
from ..robot.ik import ik_solutions
from ..solvers.free_time import ipopt_free_time
from .attempt import SQP, Attempt, Built, Candidate, Case, Seed, candidate, record, rng
from .outcome import ResultPlanner, make_result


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
             engine: str | None = None, every_seed: bool = False) -> Candidate | None:  # fmt: skip
    """The plan the fast attempts (paper-seeded, then dense, on the primary back-end, or on
    ``engine``; ``every_seed``: the IK-seeded ones too) find for ``case`` in ``duration`` [s],
    if it passes the dense check."""
    c = Case(case.X0, case.target, float(duration), case.spec, case.via, case.collision, case.paths)
    attempts = planner.attempts(c.spec)
    first = attempts[0].solver
    # a budget is the attempt's engine's: another engine (the dense SQP) runs without one
    quick = tuple(dataclasses.replace(a, solver=engine or first,
                                      budget=a.budget if (engine or first) == a.solver else None)
                  for a in attempts
                  if (every_seed or a.seed in (Seed.PAPER, Seed.PREVIOUS))
                  and a.solver == first)  # fmt: skip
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
    q_end = end[0] if loss <= rules.STAGE1_STALLED else None
    if q_end is None:
        sols = ik_solutions(planner.robot, case.target, rng(7), q_ref=case.X0[0])
        q_end = sols[0] if sols else None
    if q_end is None:
        return 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.abs(q_end - case.X0[0]) / planner.robot.v_max
    return float(np.max(np.where(np.isfinite(t), t, 0.0)))


#: the engines that take T as a decision variable: the free-time SQP and Ipopt on the free-time
#: form of the same NLP (:attr:`casadi_interp.nlp.problem.Problem.free_time`)
FREE_TIME_ENGINES = (SQP, "ipopt", "ipopt-lbfgs")



def bracket(planner: SearchPlanner, case: Case, max_duration: float,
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
    lower, found = bracket(planner, case, max_duration)
    if found is None:
        return no_plan(planner, case, max_duration, t_start, raise_on_failure)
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


def no_plan(planner: SearchPlanner, case: Case, max_duration: float, t_start: float,
             raise_on_failure: bool) -> PlanResult:  # fmt: skip
    """Nothing up to max_duration: the full attempts there say why (a failed result)."""
    c = Case(case.X0, case.target, max_duration, case.spec, case.via, case.collision, case.paths)
    best, records, bt = planner._attempt_all(c)
    records.insert(0, AttemptRecord("minimum-time search", "no plan found up to"
                                    f" max_duration = {max_duration:g} s", False))
    return make_result(planner, c, best, records, time.perf_counter() - t_start,
                        planner.build_time + bt, raise_on_failure)  # fmt: skip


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
        return no_plan(planner, case, max_duration, t_start, raise_on_failure)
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

