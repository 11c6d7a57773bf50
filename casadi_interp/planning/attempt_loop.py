"""The planner's attempt loop: its attempts tried in order with their seeds, each from every
guess until one passes the dense check (effort "fast") or all ran (effort "best"), the compiled
C planner first with ``codegen=True``, the fallbacks skipped where the SQP proved locally
infeasible, the nearest-turn re-plan of a plan that ends a whole turn away, and the re-plan on a
finer grid where the default grid failed."""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Callable

import numpy as np

from ..nlp.spec import ProblemSpec
from ..results.result import AttemptRecord
from ..robot.ik import nearest_turn
from ..solvers import CPU_BUDGET_STATUS
from ..task.task import MIN_TIME_INTERVALS
from . import seed
from .attempt import (
    AUTO,
    SQP,
    Attempt,
    C,
    Candidate,
    Case,
    Seed,
    budget_note,
    candidate,
    compiled_candidate,
    record,
    with_report,
)
from .seeding import Seeders

#: the planner's logger: the CLI shows progress from its "attempt …: starting" lines
log = logging.getLogger("casadi_interp.planning.planner")
#: the control grid of the last attempts where the default one failed (:meth:`AttemptLoop.
#: finer_case`): the grid duration="min" plans on. Table IV in 1 s plans there (its minimum
#: time on it is 0.96 s), not on 6 intervals (1.125 s at the least). A start mid-motion carries
#: q̈ and q⃛ that the first intervals must unwind within a_max, with one constant jounce per
#: interval: a UR5 re-plan from a plan's state at 0.9 s plans on 6 intervals down to T ≈ 1.43 s
#: only (continuation in T from 1.5 s; Ipopt from the 24-interval plan projected on 6 intervals:
#: infeasible), on 12 or 24 intervals at 1.2 s from the usual seeds, and its minimum time on 24
#: is 1.17 s; with the same start's q̈ and q⃛ zeroed, 6 intervals plan at 1.2 s
FINER_INTERVALS = MIN_TIME_INTERVALS
#: ... its solves as probes (max_iter, max_elastic; as duration="min"'s fresh plans): of 12
#: moving-start UR5/IRB-120 re-plans that got there, the 6 plans took 1-3 iterations, the 6
#: failures 15-84 with 5-19 elastic steps (up to 7 s over three IK branches; now 0.2-1.9 s)
FINER_PROBE = (20, 1)


class AttemptLoop(Seeders):
    """The attempt loop, mixed into :class:`~casadi_interp.planning.planner.Planner` (it uses
    its options, its attempts and its build cache)."""

    solver: str
    effort: str
    codegen: bool
    _intervals_given: bool

    def attempts(self, spec: ProblemSpec | None = None) -> tuple[Attempt, ...]:
        raise NotImplementedError  # provided by Planner

    def _run(self, attempt: Attempt, case: Case, guesses: list[np.ndarray]) -> Candidate:
        """Solve ``attempt`` from each guess in turn; the first that passes the dense check
        wins (with effort "best": the lowest objective that passes), else the best scoring."""
        built = self._build(attempt.spec, attempt.solver, budget=attempt.budget)
        p = case.params(built)
        best: Candidate | None = None
        iters, spent, capped, tried = 0, 0.0, 0, 0
        starts: list[np.ndarray | None] = [*guesses] if guesses else [None]  # None: perturbed
        for x0 in starts:
            if x0 is None:
                rep = self._perturbed(built, p)
            elif attempt.probe is not None:  # the dense SQP's own limits, for this solve
                rep = built.backend.solve(x0, p, max_iter=attempt.probe[0],
                                          max_elastic=attempt.probe[1])  # type: ignore[call-arg]
            else:
                rep = built.backend.solve(x0, p)
            if x0 is not None:
                case.solved.append((attempt.spec, attempt.solver, x0))
            iters, spent = iters + rep.iterations, spent + rep.solve_time
            tried += 1
            capped += rep.status == CPU_BUDGET_STATUS
            cand = candidate(self.robot, built, attempt, case, p, rep)
            if best is None or cand.score > best.score:
                best = cand
            if cand.check.ok and self.effort == "fast":
                break
            if attempt.spend_once and attempt.budget is not None and spent >= attempt.budget:
                break  # auto's fallback: its budget spent, the other guesses not tried
        if best is None:  # pragma: no cover - at least one guess is run
            raise ValueError("no guess")
        rep = with_report(best.report, iterations=iters, solve_time=spent)
        if attempt.budget is not None and not best.check.ok and (capped or tried < len(starts)):
            rep = with_report(rep, message=budget_note(rep.message, attempt, capped, tried,
                                                       len(starts)))  # fmt: skip
        return dataclasses.replace(best, report=rep)

    def _untwist(self, case: Case, best: Candidate) -> Candidate | None:
        """Where the plan ends a joint a whole turn away from an equivalent angle within limits
        that is ≥ 0.5 rad of travel nearer its start, re-plan to the nearer turn."""
        s, robot = case.spec, self.robot
        end = best.trajectory.state(case.T)
        q_near = nearest_turn(robot, end[0], case.X0[0])
        if np.all(np.abs(q_near - end[0]) < 0.5):
            return None
        goal = end.copy()
        goal[0] = q_near
        goal[2:] = 0.0
        x0 = seed.steer_controls(s.order, s.intervals, case.X0, goal, case.T).ravel()
        # the re-plan runs in Python: a C plan's (codegen=True) on the same SQP
        solver = SQP if best.attempt.solver == C else best.attempt.solver
        if case.seen(s, solver, x0):  # that very solve already ran for this call, and lost
            return None
        att = dataclasses.replace(best.attempt, name=best.attempt.name + "/nearest-turn",
                                  spec=s, solver=solver)  # fmt: skip
        cand = self._run(att, case, [x0])
        return cand if cand.check.ok else None

    def _attempt_all(self, case: Case, attempts: tuple[Attempt, ...] | None = None):
        """Try ``attempts`` (default: all) in order: (best candidate, records, build time)."""
        records: list[AttemptRecord] = []
        best: Candidate | None = None
        build_time = 0.0
        seeders: dict[Seed, Callable] = {Seed.PAPER: self._paper_seed,
                                          Seed.PREVIOUS: self._previous_seed,
                                          Seed.IK: self._ik_seed,
                                          Seed.PERTURBED: lambda c, b: ([], 0.0, None, "")}
        skip_ipopt = False
        for attempt in attempts or self.attempts(case.spec):
            if skip_ipopt and attempt.solver != SQP:
                continue
            log.info("attempt %s: starting", attempt.name)  # the CLI shows progress from it
            t0 = time.perf_counter()
            guesses, bt, pre, why = seeders[attempt.seed](case, best)
            build_time += bt
            if pre is not None:
                records.append(pre)
            if why is None:
                continue  # nothing to do, nothing to report
            if why:
                records.append(AttemptRecord(attempt.name, why, False, solver=attempt.solver))
                continue
            build_time += self._build(attempt.spec, attempt.solver,
                                      budget=attempt.budget).build_time  # fmt: skip
            cand = self._run(attempt, case, guesses)
            records.append(record(cand, time.perf_counter() - t0))
            log.debug("attempt %s", records[-1])
            if best is None or cand.score > best.score:
                best = cand
            if cand.check.ok and self.effort == "fast":
                break
            if self._locally_infeasible(cand):
                if cand.attempt.seed is Seed.IK:  # from the IK branches too: stop here
                    records.append(AttemptRecord(
                        "fallbacks skipped", "the SQP found no feasible linearisation near its"
                        " iterates from stage 1 nor from the IK branches (local"
                        " infeasibility, not a proof): Ipopt is skipped for speed, effort=\"best\""
                        " runs it; a longer duration or another start may help",
                        False))  # fmt: skip
                    break
                skip_ipopt = True  # Ipopt ends the same way there, 10× slower: IK seeds next
        return best, records, build_time

    def finer_case(self, case: Case) -> Case | None:
        """``case`` on :data:`FINER_INTERVALS` intervals, where the default grid may be what
        failed (a tight duration, a start mid-motion): the intervals not given, the reach
        formulation without via-points, on the dense SQP (Ipopt's exact Hessian on k = 24
        costs ~40 s to build); else None."""
        s = case.spec
        if (self._intervals_given or s.formulation != "reach" or case.via
                or s.intervals >= FINER_INTERVALS
                or self.attempts(s)[0].solver != SQP):  # fmt: skip
            return None
        spec = dataclasses.replace(s, intervals=FINER_INTERVALS)
        return Case(case.X0, case.target, case.T, spec, case.via, case.collision, case.paths)

    def _attempt_finer(self, case: Case, best: Candidate | None,
                       records: list[AttemptRecord]) -> tuple[Case, Candidate | None, float]:
        """After every attempt on the default grid failed (so a plan found there is the same
        as before): the dense SQP's attempts on :meth:`finer_case`, their records appended to
        ``records`` (named with the grid). (case, best candidate, build time): the finer
        case and its plan where that passes the dense check, else ``case`` and ``best``."""
        finer = self.finer_case(case)
        if finer is None:
            return case, best, 0.0
        tag = f" ({finer.spec.intervals} intervals)"
        sqp = tuple(dataclasses.replace(a, name=a.name + tag, probe=FINER_PROBE)
                    for a in self.attempts(finer.spec) if a.solver == SQP)  # fmt: skip
        fine, more, build_time = self._attempt_all(finer, sqp)
        records += [r if r.name.endswith(tag) else dataclasses.replace(r, name=r.name + tag)
                    for r in more if r.name != "fallbacks skipped"]  # none follow here
        if fine is not None and fine.check.ok:
            return finer, fine, build_time
        return case, best, build_time

    def _attempt_all_c(self, case: Case):
        """:meth:`_attempt_all`, after the compiled C planner with ``codegen=True`` (solver
        "auto" or "sqp", the classic full-pose reach task): its plan, if it passes the dense
        check, is the answer; otherwise the Python attempts run after it."""
        if not (self.codegen and self.solver in (AUTO, SQP)):
            return self._attempt_all(case)
        t0 = time.perf_counter()
        cand = compiled_candidate(self.robot, self._build(case.spec, SQP), case)
        if cand is None:
            return self._attempt_all(case)
        rec = record(cand, time.perf_counter() - t0)
        if cand.check.ok and self.effort == "fast":
            return cand, [rec], 0.0
        best, records, build_time = self._attempt_all(case)
        if best is None or cand.score > best.score:
            best = cand
        return best, [rec, *records], build_time

    def _locally_infeasible(self, cand: Candidate) -> bool:
        """With solver "auto" and effort "fast": the dense SQP ended in elastic mode without a
        feasible point, on a paper- or IK-seeded attempt. On Table IV at T = 1 s the fallbacks
        then end the same way after 13 s, so they are skipped and the duration search answers
        instead (0.5 s). ``effort="best"`` always runs every attempt."""
        rep = cand.report
        return (self.solver == AUTO and self.effort == "fast" and not rep.solved
                and cand.attempt.seed in (Seed.PAPER, Seed.IK) and cand.attempt.solver == SQP
                and rep.extras.get("elastic_steps", 0) >= 3
                and not cand.check.ok)  # fmt: skip
