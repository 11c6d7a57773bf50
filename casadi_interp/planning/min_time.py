"""duration="min" with T a decision variable: the free-time SQP's descent from a minimum-jerk
start, then fresh fixed-T plans just below each T found, each descended again."""

from __future__ import annotations

import dataclasses
import time
from typing import cast

import numpy as np

from ..nlp import rules
from ..nlp.spec import ProblemSpec
from ..results.result import AttemptRecord, PlanResult
from ..robot.ik import ik_solutions
from ..solvers.free_time import descend
from ..solvers.sqp import SqpBackend
from ..task.task import MIN_TIME_INTERVALS
from . import seed
from .attempt import SQP, Attempt, Candidate, Case, Seed, candidate, record, rng
from .duration import (
    FREE_TIME_ENGINES,
    SearchPlanner,
    bisect_min_time,
    bracket,
    ipopt_min_time,
    no_plan,
)
from .outcome import make_result

#: the limits' margin at the constraint points in the first descent: 0.5 % instead of the fixed-T
#: default 2 % (k = 24 short intervals overshoot little between points); a descent whose plan
#: fails the dense check is descended again from that plan with the next margin
FINE_MARGINS = (0.005, 0.02)
#: ... and after a fresh fixed-T plan (from it the descent goes further, and overshoots more:
#: 0.4–0.8 % at 0.5 % on Table IV); where 1 % fails too, the fresh plan is kept (a re-descent
#: at 2 % from there ended within 0.01 % of its T on the random targets, for ~0.25 s)
HOP_MARGINS = (0.01,)
#: the fresh fixed-T plan at TIGHT·T*: where it plans (the dense check), T* moves there and the
#: descent runs again from it
TIGHT = 0.99
HOPS = 3
#: the fresh plan is a probe: a plan that passes the dense check is often found in 10–20
#: iterations without the SQP's convergence; where none exists the SQP's linearisation is
#: infeasible at once and elastic steps (each a large soft QP) follow, so it stops at the second
HOP_ITERATIONS, HOP_ELASTIC = 20, 1
#: every descent starts at this factor times the velocity bound, from a minimum-jerk guess (not
#: a plan: the free-time SQP restores feasibility by raising T; 4–6 iterations on Table IV from
#: anywhere in 0.55–1.2 s). Where it ends depends on the start (a degenerate vertex): from
#: 0.9 times the ranking's T (~T*) the QPs were cheaper, but Table IV ended at 0.967 s, from
#: here at 0.960 s
START = 1.5
#: the IK branches whose descents are ranked on RANK_INTERVALS intervals (the descent cannot
#: change the arm's end configuration)
BRANCHES, RANK_INTERVALS = 4, 6
#: the IK's damped least-squares iterations for the branches (its default 150 is for seeds that
#: must converge; the starts that do so here within 60, the others only cost time: 0.2 -> 0.08 s)
IK_ITERATIONS = 60
#: a descent gives up at its second elastic step (from a guess T rises instead; on a UR5 wrist
#: at q5 = 0 the linearisation stayed infeasible and the descent ran 40 of them, ~3 s)
DESCENT_ELASTIC = 1
#: the stage-1 duration for the end state: short enough that eq. (12) converges (on Table IV it
#: stalls at 10 s), else max_duration
STAGE1_T = 2.0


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


def free_time_min(planner: SearchPlanner, case: Case, max_duration: float, t_start: float,
                  raise_on_failure: bool, engine: str = SQP) -> PlanResult:  # fmt: skip
    """T as a decision variable. The end state: stage 1 (eq. 12) at a comfortable duration
    (else the nearest IK branch). The free-time SQP (:mod:`casadi_interp.solvers.free_time`)
    descends from a minimum-jerk guess steered there at 1.5× the velocity bound; the descent
    stops on a degenerate vertex short of the minimum, so a fresh fixed-T plan at 0.99·T*
    (the smooth objective) is tried, and where it passes the dense check T* moves there and
    the descent runs again from it, until that plan fails. The descent cannot change the arm's
    end configuration: each other IK branch that the fast SQP plans at 1.25·T* (on the
    default intervals) is descended too, and the shortest kept. What is guaranteed: the T
    returned works (dense check); it is a local minimum up to the early stops, not a global
    one (the benchmark counts how often a plain plan at 0.98·T* still succeeds). Where this
    finds nothing the bracketing search runs (:func:`bracketed_min`).

    On an ``engine`` without T as a variable (sqp-gn, slsqp) the search runs on the dense
    SQP — the same NLP — on the planner's intervals, and the engine then plans at T* from
    the SQP's plan: its own plan is the answer when it passes the dense check (else the
    bisection on the engine). Bisecting on SLSQP alone took 70 s on Table IV; SLSQP on the 24
    intervals of the SQP's search, 400 s."""
    given = planner._intervals_given or engine != SQP
    k = case.spec.intervals if given else max(case.spec.intervals, MIN_TIME_INTERVALS)
    spec = dataclasses.replace(case.spec, intervals=k)
    found = None
    for _, end in _ranked(planner, case, _end_states(planner, case, max_duration))[:2]:
        found = _descend_from(planner, case, spec, end, max_duration)
        if found is not None:
            break
    if found is None:
        return bracketed_min(planner, case, max_duration, t_start, raise_on_failure, engine)
    best, how = found
    best, more = _hops(planner, case, spec, best)
    return _finish(planner, case, best, how + more, engine, max_duration, t_start,
                   raise_on_failure)  # fmt: skip


def _finish(planner: SearchPlanner, case: Case, best: tuple[float, Candidate], how: str,
            engine: str, max_duration: float, t_start: float,
            raise_on_failure: bool) -> PlanResult:  # fmt: skip
    """The result at T* (on ``engine``, the engine's own plan from the SQP's)."""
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


def _end_states(planner: SearchPlanner, case: Case, max_duration: float) -> list[np.ndarray]:
    """End states (order, dof) a descent can be steered to: the nearest :data:`BRANCHES` IK
    branches of the target (q̇ meeting its twist), else stage 1's (eq. 12 at the knots, no IK)
    at STAGE1_T or at max_duration; [] if none."""
    sols = ik_solutions(planner.robot, case.target, rng(7), q_ref=case.X0[0],
                        iters=IK_ITERATIONS)  # fmt: skip
    out = []
    for q in sols[:BRANCHES]:
        end = np.zeros_like(case.X0)
        end[0] = q
        if end.shape[0] >= 2:
            end[1] = seed.goal_velocity(planner.robot, q, case.target)
        out.append(end)
    if out:
        return out
    for T in dict.fromkeys((min(STAGE1_T, max_duration), max_duration)):
        c = Case(case.X0, case.target, T, case.spec, (), case.collision, case.paths)
        end, loss, _, _ = planner._stage1(c)
        if loss <= rules.STAGE1_STALLED:
            return [end]
    return []


def _lower(planner: SearchPlanner, case: Case, end: np.ndarray) -> float:
    """The velocity bound on T to ``end`` [s]: no joint covers its travel faster."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.abs(end[0] - case.X0[0]) / planner.robot.v_max
    return float(np.max(np.where(np.isfinite(t), t, 0.0)))


def _ranked(planner: SearchPlanner, case: Case,
            ends: list[np.ndarray]) -> list[tuple[float, np.ndarray]]:  # fmt: skip
    """(T, end state), shortest first: each end state's T from the free-time SQP on
    :data:`RANK_INTERVALS` intervals (~20 ms each; no dense check: only the order counts).
    On 10 random IRB-120 and UR5 targets the shortest there was the branch whose descent on 24
    intervals was shortest, or within 0.1 % of it, except where that descent failed (a wrist
    at q5 = 0): the caller then takes the next."""
    if len(ends) <= 1:
        return [(0.0, e) for e in ends]
    s = dataclasses.replace(case.spec, intervals=max(case.spec.order, RANK_INTERVALS),
                            margin=FINE_MARGINS[0])  # fmt: skip
    built = planner._build(s, SQP)
    out = []
    for end in ends:
        lower = _lower(planner, case, end)
        T0 = max(START * lower, 0.1)
        p = Case(case.X0, case.target, T0, s, (), case.collision, case.paths).params(built)
        U = seed.steer_controls(s.order, s.intervals, case.X0, end, T0)
        sol = descend(cast(SqpBackend, built.backend), p, T0, U, lower=lower, max_iter=20,
                      max_elastic=2)  # fmt: skip
        hist = sol.report.violation_history
        if hist and hist[-1] <= 1e-6:
            out.append((sol.T, end))
    return sorted(out, key=lambda e: e[0])


def _descend_from(planner: SearchPlanner, case: Case, spec: ProblemSpec, end: np.ndarray,
                  max_duration: float) -> tuple[tuple[float, Candidate], str] | None:  # fmt: skip
    """((T, plan), how): the descent from the minimum-jerk guess to ``end`` at START times
    the velocity bound, if its plan passes the dense check within max_duration."""
    lower = _lower(planner, case, end)
    T0 = min(max(START * lower, 0.1), max_duration)
    U = seed.steer_controls(spec.order, spec.intervals, case.X0, end, T0)
    hit = _descend(planner, case, spec, FINE_MARGINS, T0, U, lower)
    if hit is None or hit[0] > max_duration:
        return None
    how = (f"free-time SQP from a minimum-jerk guess at {T0:.4g} s on {spec.intervals}"
           f" intervals, {hit[1].report.iterations} iterations, margin"
           f" {hit[1].attempt.spec.margin:g}")  # fmt: skip
    return hit, how


def _hops(planner: SearchPlanner, case: Case, spec: ProblemSpec,
          best: tuple[float, Candidate]) -> tuple[tuple[float, Candidate], str]:  # fmt: skip
    """From (T*, plan): while a fresh fixed-T plan at TIGHT·T* passes the dense check, T* moves
    there and the descent runs again from that plan (see :data:`TIGHT`)."""
    how = ""
    for _ in range(HOPS):
        T_try = TIGHT * best[0]
        fresh = _steered(planner, case, best[1], T_try, spec)
        if fresh is None:
            how += f"; a fresh plan at {TIGHT:g}·T* failed"
            break
        hit = _descend(planner, case, spec, HOP_MARGINS, T_try, fresh.trajectory.controls)
        best = hit if hit is not None and hit[0] < T_try else (T_try, fresh)
        how += f"; re-descended from a fresh plan at {T_try:.4g} s"
    return best, how


def _steered(planner: SearchPlanner, case: Case, best: Candidate, T: float,
             spec: ProblemSpec) -> Candidate | None:  # fmt: skip
    """The fixed-T SQP at T [s] on ``spec`` (the case's margin), from a minimum-jerk guess
    steered to ``best``'s end state: its plan if it passes the dense check."""
    s = dataclasses.replace(spec, margin=case.spec.margin)
    end = best.trajectory.state(best.trajectory.duration)
    end[2:] = 0.0
    guess = seed.steer_controls(s.order, s.intervals, case.X0, end, T).ravel()
    c = Case(case.X0, case.target, T, s, (), case.collision, case.paths)
    built = planner._build(s, SQP)
    p = c.params(built)
    rep = built.backend.solve(guess, p, max_iter=HOP_ITERATIONS,
                              max_elastic=HOP_ELASTIC)  # type: ignore[call-arg]
    attempt = Attempt("reach/steered (minimum time)", s, Seed.IK, SQP)
    cand = candidate(planner.robot, built, attempt, c, p, rep)
    return cand if cand.check.ok else None


def _descend(planner: SearchPlanner, case: Case, spec: ProblemSpec, margins, T0: float,
             U0: np.ndarray, lower: float = 0.0) -> tuple[float, Candidate] | None:  # fmt: skip
    """The free-time SQP on ``spec``'s rows from U0 (k, m) at T0 [s], with each of
    ``margins`` in turn (the next from the last plan) until a plan passes the dense check:
    (T, that plan), else None."""
    for margin in margins:
        s = dataclasses.replace(spec, margin=margin)
        built = planner._build(s, SQP)
        p = Case(case.X0, case.target, T0, s, (), case.collision, case.paths).params(built)
        sol = descend(cast(SqpBackend, built.backend), p, T0, U0, lower=lower, max_iter=40,
                      max_elastic=DESCENT_ELASTIC)  # fmt: skip
        c = Case(case.X0, case.target, sol.T, s, (), case.collision, case.paths)
        attempt = Attempt("reach/minimum-time", s, Seed.PREVIOUS, SQP)
        cand = candidate(planner.robot, built, attempt, c, c.params(built), sol.report)
        if cand.check.ok:
            return sol.T, cand
        T0, U0 = sol.T, sol.report.x.reshape(spec.intervals, -1)
    return None


def bracketed_min(planner: SearchPlanner, case: Case, max_duration: float, t_start: float,
                  raise_on_failure: bool, engine: str = SQP) -> PlanResult:  # fmt: skip
    """Where the descent from a minimum-jerk guess found nothing: bracket a duration T_b the
    fast attempts plan (on the default intervals, growing 1.25× from the velocity bound),
    descend from that plan, then the fresh plans of :func:`_hops`; else the bisection."""
    _, found = bracket(planner, case, max_duration, SQP)
    if found is None:
        return no_plan(planner, case, max_duration, t_start, raise_on_failure)
    T_b, cand_b = found
    s0 = cand_b.attempt.spec
    given = planner._intervals_given or engine != SQP
    k = s0.intervals * (1 if given else -(-MIN_TIME_INTERVALS // s0.intervals))
    spec = dataclasses.replace(case.spec, intervals=k)
    U = np.repeat(cand_b.report.x.reshape(s0.intervals, -1), k // s0.intervals, axis=0)
    hit = _descend(planner, case, spec, FINE_MARGINS, T_b, U)
    if hit is None or hit[0] >= T_b:
        return bisect_min_time(planner, case, max_duration, t_start, raise_on_failure)
    best, how = _hops(planner, case, spec, hit)
    how = f"free-time SQP from the plan at {T_b:.4g} s on {k} intervals" + how
    return _finish(planner, case, best, how, engine, max_duration, t_start, raise_on_failure)
