"""The outcome of one plan call: the :class:`PlanResult` of the best candidate (or of none),
with its diagnosis, the duration that works, the clearance report and the error to raise."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any, Protocol

import numpy as np

from ..check import verify
from ..check.paths import PathViolation
from ..check.workspace import dense_check, report
from ..errors import InfeasibleError, PlanningError, UnreachableError
from ..motion.segments import SegmentedTrajectory
from ..motion.trajectory import Trajectory
from ..results.result import AttemptRecord, LazyMapping, PlanResult
from ..robot.ik import ik_solutions
from ..robot.model import Robot
from ..task.path_rows import pinned
from .attempt import AUTO, BUDGET_NOTE, SQP, Candidate, Case, errors, rng
from .diagnose import Diagnosis, diagnose, evidence, explain, failure_status


class ResultPlanner(Protocol):
    """What :func:`make_result` reads of the :class:`~casadi_interp.planning.planner.Planner` (which
    calls this module, so the type is stated here, not imported)."""

    @property
    def robot(self) -> Robot: ...
    @property
    def solver(self) -> str: ...
    def shortest_duration(self, case: Case, **kw) -> tuple[float, Candidate] | None: ...
    def feasible(self, case: Case, duration: float, engine: str | None = None,
                 every_seed: bool = False) -> Candidate | None: ...  # fmt: skip


def make_result(planner: ResultPlanner, case: Case, best: Candidate | None,
                records: list[AttemptRecord],
            solve_time: float, build_time: float, raise_on_failure: bool,
            status: str = "no_initial_guess", message: str = "") -> PlanResult:  # fmt: skip
    robot, s = planner.robot, case.spec
    problem_info = {"order": s.order, "intervals": s.intervals, "formulation": s.formulation,
                    "constraint_points": s.constraint_points, "smoothness": s.smoothness,
                    "solver": planner.solver, "duration": case.T,
                    "start": case.X0.tolist()}  # fmt: skip
    cons = case.paths.constraints if case.paths is not None else ()
    planned: dict[str, Any] = {"via": case.via,
               "workspace": case.collision.as_kwargs() if case.collision is not None else {}}
    if best is None:  # no attempt could start: a failed result, not a crash
        U = np.zeros((s.intervals, robot.dof))
        traj = Trajectory(case.T, case.X0, U, robot=robot)
        chk = case.check(traj, robot)
        reasons = "; ".join(f"{r.name}: {r.status}" for r in records)
        no_ik = any("no IK solution" in r.status for r in records)
        lead = ("no IK solution of this pose within the joint limits, and no attempt reached it"
                " from another start: the pose is probably unreachable within the limits"
                if no_ik else "no attempt found a start that reaches the target (no plan)")
        message = message or f"{lead} (tried: {reasons})"
        res = PlanResult(
            success=False, status=status, violations=chk.violations,
            loss=math.nan, iterations=sum(r.iterations for r in records),
            solve_time=solve_time, build_time=build_time, loss_history=np.zeros(0),
            controls=U, trajectory=traj, target=case.target, robot=robot,
            problem=problem_info, errors=errors(chk), max_ratio=chk.max_ratio,
            attempts=tuple(records), dense_samples=chk.n_samples,
            message=message, constraints=cons, constraint_report=chk.paths,
            **planned)  # fmt: skip
        return raise_or_return(res, raise_on_failure)
    chk, rep = best.check, best.report
    ok = chk.ok
    diag: Diagnosis | None = None
    elsewhere = ""  # a named engine that failed where the dense SQP plans this very duration
    if not ok:
        diag = diagnose(robot, s.order, s.intervals, case.X0, case.target, case.T)
        if (planner.solver not in (AUTO, SQP)
                and planner.feasible(case, case.T, SQP, every_seed=True) is not None):
            elsewhere = planner.solver  # no longer duration to suggest: this one works
        elif diag.ik and not case.via and s.formulation == "reach":
            # a duration that is known to work, found by the planner itself (on the dense SQP:
            # a second or two, where a search on Ipopt or SLSQP takes a minute)
            upper = max(case.T * 16, diag.duration or 0.0)
            found = planner.shortest_duration(case, lower=case.T, upper=upper, engine=SQP)
            if found is not None:
                diag = dataclasses.replace(diag, duration=found[0], planned=True)
    # never "infeasible" from the SQP's local verdict (elastic mode, fallbacks skipped): it is
    # no proof (Table IV at T = 1 s stalls so, yet its minimum time is 0.96 s); the status
    # says what the best attempt missed, the message what was tried and what works
    status = "solved" if ok else failure_status(chk, rep.status)
    res = PlanResult(
        success=bool(ok), status=status,
        violations=chk.violations, loss=best.loss,
        iterations=sum(r.iterations for r in records), solve_time=solve_time,
        build_time=build_time,
        loss_history=np.array([v for r in records if not r.name.startswith("stage 1")
                               for v in r.loss_history]),
        controls=best.trajectory.controls, trajectory=best.trajectory, target=case.target,
        robot=robot, problem=problem_info, errors=errors(chk), max_ratio=chk.max_ratio,
        attempts=tuple(records), winner=best.attempt.name, dense_samples=chk.n_samples,
        clearance=lazy_clearance_report(robot, best.trajectory, chk),
        extras={"solver_status": rep.status, "final_spec": best.attempt.spec.__dict__,
                **({"path_points": pinned(robot, case.X0[0], case.target, case.via,
                                          case.T).positions.tolist()} if cons else {}),
                **({"diagnosis": diag.to_dict()} if diag else {}),
                # each via-point's worst goal error (time [s], error): a miss says where
                **({"waypoint_errors": [[float(t), float(e.worst)] for t, e in
                                        chk.waypoint_errors]} if chk.waypoint_errors else {})},
        constraints=cons, constraint_report=chk.paths, **planned,
    )  # fmt: skip
    if not ok and case.collision is not None:
        end = goal_collision(robot, case, best.trajectory.state(case.T)[0]
                             if chk.target_reached else None)  # fmt: skip
        if end:
            res = replace(res, status="collision",
                          extras={**res.extras, "goal_collision": end})
    if not ok:
        cls, msg = explain(res, diag, elsewhere)
        cut = [r.name for r in records if BUDGET_NOTE in r.message]
        if cut:  # say so: the budget may have stopped a solve that was still going somewhere
            msg += (f" The CPU budget of effort=\"fast\" cut {', '.join(cut)} (see"
                    " .attempts): effort=\"best\" runs every guess to the engine's own cap.")
        # the diagnosis estimates from the joint limits alone: with a path constraint broken
        # only a duration the search planned (paths included) is worth suggesting
        path = any(isinstance(v, PathViolation) for v in res.violations)
        sure = (diag is not None and diag.duration and (diag.planned or not path)
                and not elsewhere)  # fmt: skip
        res = replace(res, message=msg, violations=evidence(res, diag),
                       suggested_duration=diag.duration if sure and diag is not None else None)
        if raise_on_failure:
            raise cls(msg, res)
    return res



def goal_collision(robot: Robot, case: Case, q_end: np.ndarray | None = None) -> str:
    """When every IK branch of the goal (up to 4) and ``q_end`` (the best plan's final
    configuration, where it meets the goal) is itself too close: what the goal is ("in
    collision" where the best of them penetrates, "within the clearance" where it does not)
    and its closest pair, as text; else "" (the goal is free, the motion is the problem)."""
    sols = ik_solutions(robot, case.target, rng(7), q_ref=case.X0[0])[:4]
    if q_end is not None:
        sols = [*sols, np.asarray(q_end, float)]
    if not sols:
        return ""
    worst = []
    for q in sols:
        hits, _ = dense_check(robot, case.collision, np.zeros(1), np.atleast_2d(q))
        if not hits:
            return ""
        worst.append(min(hits, key=lambda v: v.distance))
    v = max(worst, key=lambda v: v.distance)
    what = "in collision" if v.distance < 0 else "within the clearance"
    n_ik = len(sols) - (q_end is not None)
    where = f"{n_ik} IK configuration(s) within the limits" + (
        " and the plan's final one" if q_end is not None else "")
    return (f"{what}: in its {where}, at best {v.body_a} and {v.body_b} are {v.distance:.4g} m"
            f" apart (clearance {v.clearance:g} m)")


def clearance_report(robot: Robot, traj: Trajectory | SegmentedTrajectory,
                     exact: Mapping[str, float]) -> dict[str, float]:  # fmt: skip
    """The result's clearance report: the link axes on a 100 Hz grid (~1 ms), and ``exact``,
    the exact capsule distances of the dense check where a workspace was given."""
    t, D = traj.dense_samples(5, 100.0, top=0)
    out = report(robot, t, D[0].T)
    out.update(exact)
    return out


def lazy_clearance_report(robot: Robot, traj: Trajectory, chk: verify.Check) -> LazyMapping:
    """:func:`clearance_report`, computed when the result's ``clearance`` is first read (the
    workspace's exact distances are already in ``chk``; the link axes' report costs about as
    much as the dense check itself, and most callers never look at it). Its recipe is those
    distances: :func:`remade_clearance_report` makes the same report from it."""
    return remade_clearance_report(robot, traj, chk.clearance)


def remade_clearance_report(robot: Robot, traj: Trajectory | SegmentedTrajectory,
                            exact: Mapping[str, float]) -> LazyMapping:  # fmt: skip
    """The lazy :func:`clearance_report` of ``traj`` with the dense check's exact distances
    ``exact`` (its recipe: a batch's caller remakes a worker's report from it)."""
    exact = dict(exact)
    return LazyMapping(lambda: clearance_report(robot, traj, exact), recipe=exact)


def replace(res: PlanResult, **changes) -> PlanResult:
    return dataclasses.replace(res, **changes)


def raise_or_return(res: PlanResult, raise_on_failure: bool) -> PlanResult:
    if raise_on_failure and res.status == "unreachable":
        raise UnreachableError(res.message, res)
    if raise_on_failure and res.status == "path_infeasible":
        raise InfeasibleError(f"planning failed (path_infeasible): {res.message}", res)
    if raise_on_failure and res.status == "cannot_hold":
        raise InfeasibleError(res.message, res)  # the message leads with the joint's torque
    if raise_on_failure:
        raise PlanningError(f"{res.message} (planning failed: {res.status})", res)
    return res


