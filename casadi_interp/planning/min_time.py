"""duration="min" with T a decision variable: the free-time SQP's descent from a minimum-jerk
start, then fresh fixed-T plans just below each T found, each descended again."""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..nlp.spec import ProblemSpec
from ..results.result import AttemptRecord, PlanResult
from ..robot.ik import ik_solutions
from ..solvers.free_time import descend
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
from .seeding import branch_guess

#: the limits' margin at the constraint points in the first descent: 0.5 % instead of the fixed-T
#: default 2 % (k = 24 short intervals overshoot little between points); a descent whose plan
#: fails the dense check is descended again from that plan with the next margin
FINE_MARGINS = (0.005, 0.02)
#: ... and after a fresh fixed-T plan (from it the descent goes further, and overshoots more:
#: 0.4–0.8 % at 0.5 % on Table IV)
HOP_MARGINS = (0.01, 0.02)
#: the fresh fixed-T plan at TIGHT·T*: where it plans (the dense check), T* moves there and the
#: descent runs again from it
TIGHT = 0.99
HOPS = 3
#: the fresh plan is a probe: a plan that passes the dense check is often found in 10–20
#: iterations without the SQP's convergence; where none exists the SQP's linearisation is
#: infeasible at once and elastic steps (each a large soft QP) follow, so it stops at the second
HOP_ITERATIONS, HOP_ELASTIC = 20, 1
#: the descent starts at this factor times the velocity bound, from a minimum-jerk guess (not
#: a plan: the free-time SQP restores feasibility by raising T, 4–6 iterations on Table IV from
#: anywhere in 0.55–1.2 s)
START = 1.5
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
    start = _end_state(planner, case, max_duration)
    found = None if start is None else _descend_from(planner, case, spec, start, max_duration)
    if found is None:
        return bracketed_min(planner, case, max_duration, t_start, raise_on_failure, engine)
    best, how = found
    best, more = _hops(planner, case, spec, best)
    how += more
    for T0, cand in _branch_plans(planner, case, best[1], best[0] * 1.25, max_duration):
        U = np.repeat(cand.report.x.reshape(cand.attempt.spec.intervals, -1),
                      k // cand.attempt.spec.intervals, axis=0)  # fmt: skip
        hit = _descend(planner, case, spec, FINE_MARGINS, T0, U)
        if hit is not None and hit[0] < best[0]:
            best = hit
            how = f"free-time SQP from an IK branch's plan at {T0:.4g} s on {k} intervals"
    return _finish(planner, case, best, how, engine, max_duration, t_start, raise_on_failure)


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


def _end_state(planner: SearchPlanner, case: Case, max_duration: float) -> np.ndarray | None:
    """The end state (order, dof) a descent is steered to: stage 1's (eq. 12 at the knots) at
    STAGE1_T, else at max_duration, else the nearest IK branch's; None if none."""
    for T in dict.fromkeys((min(STAGE1_T, max_duration), max_duration)):
        c = Case(case.X0, case.target, T, case.spec, (), case.collision, case.paths)
        end, loss, _, _ = planner._stage1(c)
        if loss <= 1e-4:
            return end
    sols = ik_solutions(planner.robot, case.target, rng(7), q_ref=case.X0[0])
    if not sols:
        return None
    end = np.zeros_like(case.X0)
    end[0] = sols[0]
    if end.shape[0] >= 2:
        end[1] = seed.goal_velocity(planner.robot, sols[0], case.target)
    return end


def _descend_from(planner: SearchPlanner, case: Case, spec: ProblemSpec, end: np.ndarray,
                  max_duration: float) -> tuple[tuple[float, Candidate], str] | None:  # fmt: skip
    """((T, plan), how): the descent from the minimum-jerk guess to ``end`` at START times
    the velocity bound, if its plan passes the dense check within max_duration."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.abs(end[0] - case.X0[0]) / planner.robot.v_max
    lower = float(np.max(np.where(np.isfinite(t), t, 0.0)))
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


def _branch_plans(planner: SearchPlanner, case: Case, best: Candidate, T: float,
                  max_duration: float,
                  branches: int = 3) -> list[tuple[float, Candidate]]:  # fmt: skip
    """Plans at T [s] (the fast SQP attempt on the case's intervals, steered to each of the
    nearest ``branches`` IK solutions whose configuration differs from ``best``'s end) that
    pass the dense check."""
    if T > max_duration:
        return []
    robot, s = planner.robot, case.spec
    q_end = best.trajectory.state(best.trajectory.duration)[0]
    sols = ik_solutions(robot, case.target, rng(7), q_ref=case.X0[0]) or []
    c = Case(case.X0, case.target, T, s, case.via, case.collision, case.paths)
    attempt = Attempt("reach/ik-seeded (minimum time)", s, Seed.IK, SQP)
    out = []
    for q_star in sols[:branches]:
        if np.max(np.abs(q_star - q_end)) < 1e-3:
            continue  # the descent's own branch
        cand = planner._run(attempt, c, [branch_guess(robot, c, q_star)])
        if cand.check.ok:
            out.append((T, cand))
    return out


def _descend(planner: SearchPlanner, case: Case, spec: ProblemSpec, margins, T0: float,
             U0: np.ndarray, lower: float = 0.0) -> tuple[float, Candidate] | None:  # fmt: skip
    """The free-time SQP on ``spec``'s rows from U0 (k, m) at T0 [s], with each of
    ``margins`` in turn (the next from the last plan) until a plan passes the dense check:
    (T, that plan), else None."""
    for margin in margins:
        s = dataclasses.replace(spec, margin=margin)
        built = planner._build(s, SQP)
        p = Case(case.X0, case.target, T0, s, (), case.collision, case.paths).params(built)
        sol = descend(built.backend, p, T0, U0, lower=lower, max_iter=40)  # type: ignore[arg-type]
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
