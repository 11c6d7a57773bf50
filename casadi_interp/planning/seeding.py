"""How the planner's attempts get their initial guesses (the :class:`~attempt.Seed` kinds):
stage 1 of the paper (eq. 12 at the knots, no IK), the previous answer, IK branches, seeded
random controls. Each seeder returns (guesses, build time, record of work done, why none)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..motion.trajectory import Trajectory
from ..nlp import rules
from ..nlp.spec import ProblemSpec, stage1_spec
from ..results.result import AttemptRecord
from ..robot.ik import ik_solutions, nearest_turn
from ..solvers import SolveReport
from ..task.target import Target
from . import redundancy, seed
from .attempt import SQP, Built, Candidate, Case, loss_of, rng, with_report


class Seeders:
    """The seeders, mixed into :class:`~casadi_interp.planning.planner.Planner` (they use its robot,
    spec and build cache)."""

    robot: Any
    spec: ProblemSpec

    def _build(self, spec: ProblemSpec, solver: str, history: bool | None = None,
               budget: float | None = None) -> Built:  # fmt: skip
        raise NotImplementedError  # provided by Planner

    def _paper_seed(self, case: Case, best: Candidate | None):
        """Stage 1 of the IK-free seed: solve eq. (12) at the knots (the paper's method) and
        keep its end state (q_T, q̇_T), each joint at its nearest turn to the start, as the
        joint-space goal of a minimum-jerk initial guess; on a redundant arm the guess to the
        redundancy-resolved end state (:mod:`.redundancy`) goes first; from a moving start
        whose velocity carries a joint nearer another turn (:func:`turn_reference`), the guess
        to that turn follows (the IK seeds' reference: the turn behind needs a reversal the
        limits may forbid). Computed once per plan call."""
        if case.stage1 is not None:
            guesses, _, _, why = case.stage1
            return guesses, 0.0, None, why
        s = case.spec
        end, loss, rep, build_time = self._stage1(case)
        stalled = loss > rules.STAGE1_STALLED
        stage1 = AttemptRecord("stage 1 (eq. 12 at the knots)", rep.status, not stalled,
                               rep.iterations, rep.solve_time, rep.message,
                               stage1_loss=loss, loss_history=rep.loss_history,
                               objective_history=rep.objective_history,
                               violation_history=rep.violation_history,
                               solver=SQP)  # fmt: skip
        if stalled:  # eq. (12) stalled in a local minimum: its end state is no goal
            case.stage1 = ([], 0.0, stage1, f"stage 1 stalled at loss {loss:.2e}")
        else:
            guesses = [seed.steer_controls(s.order, s.intervals, case.X0, end, case.T).ravel()]
            best_end = redundancy.optimal_end(self.robot, s, case.X0, case.T, case.target,
                                              case.via, end)  # fmt: skip
            if best_end is not None:  # first: the reach's optimum where no limit is active
                guesses.insert(0, seed.steer_controls(s.order, s.intervals, case.X0, best_end,
                                                      case.T).ravel())  # fmt: skip
            ahead = end.copy()
            ahead[0] = nearest_turn(self.robot, end[0], turn_reference(case.X0, case.T))
            if np.any(ahead[0] != end[0]):
                guesses.append(seed.steer_controls(s.order, s.intervals, case.X0, ahead,
                                                   case.T).ravel())  # fmt: skip
            case.stage1 = (guesses, 0.0, stage1, "")
        guesses, _, rec, why = case.stage1
        return guesses, build_time, rec, why

    def stage1(self, target: Target, duration: float, start: np.ndarray,
               solver: str = SQP) -> tuple[np.ndarray, float, SolveReport, float]:  # fmt: skip
        """The paper's own problem, eq. (12) at the knots, from seeded perturbed guesses:
        (end state (order, dof) as a joint-space goal — each joint at its nearest turn to the
        start, derivatives above q̇ zeroed —, the loss with angles modulo 2π, the solver's
        report, build time [s])."""
        case = Case(np.asarray(start, float), target, float(duration), self.spec)
        return self._stage1(case, solver)

    def _stage1(self, case: Case, solver: str = SQP):
        s = case.spec
        pspec = stage1_spec(s)  # the goals' residuals, limits at the knots; no workspace rows
        target, duration, start = case.target, case.T, case.X0
        # the dense SQP: Gauss–Newton on the residual with an ℓ1-merit line search (31/31
        # random and Table IV targets reached loss < 1e-12, where CasADi's sqpmethod stalled
        # on 1 of 20: benchmarks/bench_sqp.py)
        built = self._build(pspec, solver)
        X0 = np.asarray(start, float)
        p = built.problem.parameters(X0, target, duration, case.via)
        rep = self._perturbed(built, p, rules.STAGE1_TRIALS, rules.STAGE1_SCALE)
        loss = loss_of(built, rep.x, p)
        end = Trajectory(duration, X0, rep.x.reshape(s.intervals, -1)).knots[-1].copy()
        end[0] = nearest_turn(self.robot, end[0], X0[0])
        end[2:] = 0.0
        return end, loss, rep, built.build_time

    def _previous_seed(self, case: Case, best: Candidate | None):
        if best is None or not best.check.target_reached:
            return [], 0.0, None, None  # refining limits only helps a plan that reaches it
        return [best.report.x], 0.0, None, ""

    def _ik_seed(self, case: Case, best: Candidate | None):
        """The IK branches nearest the start, each revolute joint at the whole turn nearest
        where the start's own velocity carries it by T/2 (q₀ + q̇₀·T/2): from a moving start
        the turn ahead is often the reachable one, the turn behind needs a reversal the limits
        forbid (3 of 21 tight UR5 moving-start problems of benchmarks/tight_targets.py failed
        on every engine with q₀ as the reference; at rest the two are the same)."""
        robot, X0 = self.robot, case.X0
        sols = ik_solutions(robot, case.target, rng(7), q_ref=turn_reference(X0, case.T))
        if not sols:
            return [], 0.0, None, "no IK solution within limits"
        # the closest IK branches, one NLP each until success
        return [branch_guess(robot, case, q_star) for q_star in sols[:3]], 0.0, None, ""

    def _perturbed(self, built: Built, p: np.ndarray, trials: int = 3,
                   scale: float = 0.3) -> SolveReport:  # fmt: skip
        """Solve from seeded random guesses until one ends with the paper's loss at most
        :data:`~casadi_interp.nlp.rules.STAGE1_STALLED`; the best is kept."""
        best: tuple[float, SolveReport] | None = None
        iters, spent = 0, 0.0
        for trial in range(trials):
            rep = built.backend.solve(rules.perturbed_guess(trial, built.problem.n_x, scale), p)
            iters, spent = iters + rep.iterations, spent + rep.solve_time
            loss = loss_of(built, rep.x, p)
            if best is None or loss < best[0]:
                best = (loss, rep)
            if loss <= rules.STAGE1_STALLED:  # solved, or near enough (rules.STAGE1_STALLED)
                break
        if best is None:  # pragma: no cover - trials >= 1
            raise ValueError("trials must be >= 1")
        return with_report(best[1], iterations=iters, solve_time=spent)


def turn_reference(X0: np.ndarray, duration: float) -> np.ndarray:
    """Where the start's own velocity carries each joint by T/2, q₀ + q̇₀·T/2: the reference
    of the whole turn a seed ends at (stage 1's second guess, the IK branches). From a moving
    start the turn ahead is often the reachable one; at rest it is q₀."""
    return X0[0] + (0.5 * duration * X0[1] if X0.shape[0] >= 2 else 0.0)


def branch_guess(robot, case: Case, q_star: np.ndarray) -> np.ndarray:
    """vec U of the minimum-jerk motion from the case's start to the IK branch q_star, arriving
    with the q̇ that meets the goal's twist, on the case's intervals and duration."""
    s = case.spec
    end = np.zeros_like(case.X0)
    end[0] = q_star
    if s.order >= 2:
        end[1] = seed.goal_velocity(robot, q_star, case.target)
    return seed.steer_controls(s.order, s.intervals, case.X0, end, case.T).ravel()
