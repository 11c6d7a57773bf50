"""Why a plan failed, and the error text that says so (named binding limits, a duration)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..check import verify
from ..check.paths import PathViolation
from ..errors import InfeasibleError, PlanningError
from ..motion.trajectory import Trajectory
from ..results.result import PlanResult
from ..robot.model import Robot
from ..task.target import JointTarget, Target
from ..tolerances import TARGET_TOL
from . import seed

if TYPE_CHECKING:
    from ..collision.checker import CollisionViolation

#: (joint index, joint name, quantity, |value| / limit)
Binding = tuple[int, str, str, float]


@dataclass(frozen=True)
class Diagnosis:
    """From the smoothest trajectory that reaches an IK solution of the target in T with limits
    ignored: whether IK found one, the limits it breaks, and a duration at which it breaks none."""

    ik: bool
    q_star: tuple[float, ...] = ()
    binding: tuple[Binding, ...] = ()
    duration: float | None = None
    planned: bool = False  # the duration was planned and dense-checked, not only estimated
    violations: tuple[verify.Violation, ...] = ()  # the binding limits as Violation objects

    def to_dict(self) -> dict:
        return {"ik": self.ik, "q_star": list(self.q_star),
                "binding": [list(b) for b in self.binding], "duration": self.duration,
                "planned": self.planned}  # fmt: skip


def diagnose(robot: Robot, order: int, intervals: int, X0: np.ndarray, target: Target | JointTarget,
             T: float) -> Diagnosis:  # fmt: skip
    """Scale the IK-steered trajectory's duration up until it meets every limit."""
    q_star = seed.ik(robot, target, np.random.default_rng(7), q_ref=X0[0])
    if q_star is None:
        return Diagnosis(ik=False)
    end = np.zeros_like(X0)
    end[0] = q_star
    if order >= 2:
        end[1] = seed.goal_velocity(robot, q_star, target)
    binding: tuple[Binding, ...] = ()
    worst: list[verify.Violation] = []
    for f in (1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0):
        U = seed.steer_controls(order, intervals, X0, end, T * f)
        chk = verify.check(Trajectory(T * f, X0, U, robot=robot), robot, target, 20, 200.0)
        if f == 1.0:
            lims = [v for v in chk.violations if isinstance(v, verify.Violation)]  # no collision
            worst = sorted(lims, key=lambda v: -v.ratio)[:4]
            binding = tuple((v.joint_index, v.joint, v.quantity, v.ratio) for v in worst)
        if not chk.violations:
            return Diagnosis(True, tuple(q_star), binding, T * f, violations=tuple(worst))
    return Diagnosis(True, tuple(q_star), binding, None, violations=tuple(worst))


def failure_status(chk: verify.Check, solver_status: str) -> str:
    if not chk.target_reached:
        return "target_not_reached"
    if any(hasattr(v, "body_a") for v in chk.violations):
        return "collision"
    if any(hasattr(v, "constraint") for v in chk.violations):
        return "path_violated"
    if chk.violations:
        return "limits_violated"
    return "solver_failed:" + solver_status


def evidence(res: PlanResult,
             diag: Diagnosis | None,
             ) -> tuple[verify.Violation | CollisionViolation | PathViolation, ...]:  # fmt: skip
    """The violations a failed result carries: its own, or, when its trajectory breaks none
    (it misses the target), the binding limits :func:`explain` names from the diagnosis."""
    if res.violations or diag is None or not diag.ik:
        return tuple(res.violations)
    return tuple(diag.violations)


def _by(res: PlanResult) -> str:
    """Who planned a suggested duration: the search runs on the dense SQP whatever the engine."""
    return "" if res.problem.get("solver") in ("auto", "sqp") else " by the dense SQP"


def explain(res: PlanResult, diag: Diagnosis | None,
            elsewhere: str = "") -> tuple[type[PlanningError], str]:  # fmt: skip
    """(exception class, message) for a failed result: what is off, what binds, what to try;
    ``elsewhere``: the named engine that failed where the dense SQP plans this duration."""
    T = res.duration
    # a violation is a limit's (verify.Violation), a path constraint's (PathViolation) or a
    # collision's (CollisionViolation)
    path = [v for v in res.violations if isinstance(v, PathViolation)]
    if path and not any(hasattr(v, "body_a") for v in res.violations):
        why = "; ".join(str(v) for v in sorted(path, key=lambda v: -v.relative)[:3])
        lims = [v for v in res.violations if isinstance(v, verify.Violation)]
        also = (" Joint limits broken too: " + "; ".join(str(v) for v in lims[:2]) + "."
                if lims else "")  # fmt: skip
        hint = (f" A duration of {diag.duration:.3g} s works (planned{_by(res)} and checked on"
                " the dense grid)." if diag is not None and diag.duration and diag.planned else
                " Try a looser tolerance, a longer duration, or another start.")  # fmt: skip
        return PlanningError, (f"no trajectory meeting the path constraints found in T = {T:g} s"
                               f" ({res.status}): binding: {why}.{also}{hint}")  # fmt: skip
    hits = [v for v in res.violations
            if not isinstance(v, (verify.Violation, PathViolation))]  # fmt: skip
    lims = [v for v in res.violations if isinstance(v, verify.Violation)]
    binding: list[Binding] = [(v.joint_index, v.joint, v.quantity, v.ratio) for v in lims]
    end = res.extras.get("goal_collision", "")
    if end and not hits:
        return PlanningError, (f"the target itself is {end} (no collision-free"
                               f" trajectory found in T = {T:g} s, {res.status})")
    if hits:
        why = "; ".join(str(v) for v in sorted(hits, key=lambda v: v.distance)[:3])
        end = res.extras.get("goal_collision", "")
        tail = (f" The target itself is {end}." if end
                else " Try another duration, start, or fewer/smaller obstacles.")
        return PlanningError, (f"collision: {why}.{tail} (no collision-free trajectory found"
                               f" in T = {T:g} s, {res.status})")  # fmt: skip
    if diag is not None and (not binding or res.status in ("target_not_reached", "infeasible")):
        binding = list(diag.binding) or binding  # then the diagnosis knows more
    text = "; ".join(
        f"joint {j + 1} ({nm}) {qty} {r:.2f}× its limit"
        for j, nm, qty, r in sorted(binding, key=lambda b: -b[3])[:4]
    )
    if elsewhere:
        hint = (f"This duration is feasible: the dense SQP plans it (solver=\"auto\" or"
                f" \"sqp\"); {elsewhere} found no plan from its guesses (effort=\"best\" tries"
                " every guess to the engine's own cap).")
    elif diag is not None and diag.duration and diag.planned:
        hint = (f"Try a longer duration: {diag.duration:.3g} s works (planned{_by(res)} and"
                " checked on the dense grid).")
    elif diag is not None and diag.duration and diag.duration <= T * (1 + 1e-9):
        hint = ("A smooth move to an IK solution meets every limit in this T, but the solver"
                " found no plan: try another start, effort=\"best\" or another solver.")
    elif binding or (diag is not None and diag.duration):
        # a duration is named only when it was planned and checked (suggested_duration then
        # holds it); an estimate from the limits is not one
        hint = ("Try a longer duration (no longer one was planned here: plan with"
                " duration=\"min\" for the shortest that meets every limit).")
    else:
        hint = "Try a longer duration or another start state."
    e = res.errors
    where = (
        f"final position error {e['position']:.2e} m, rotation error {e['rotation']:.2e},"
        f" twist error {e['twist']:.2e}"
    )
    missed = [(t, w) for t, w in res.extras.get("waypoint_errors", ()) if w > TARGET_TOL]
    if missed:  # the goal at T may be met where a via-point is not
        where += "; " + ", ".join(f"via-point at t = {t:g} s missed by {w:.2e}"
                                  for t, w in missed)  # fmt: skip
    # the fact a user can act on first, the solver's status and errors after
    if diag is not None and not diag.ik:
        return PlanningError, (
            "no IK solution of this pose within the joint limits: the pose is probably"
            f" unreachable within them (no plan found in T = {T:g} s, {res.status}; {where})"
        )
    if binding:
        return PlanningError if elsewhere else InfeasibleError, (
            f"binding limits: {text} (in T = {T:g} s). {hint} (no trajectory within the"
            f" limits found, {res.status}; {where})"
        )
    return PlanningError, f"no plan found in T = {T:g} s. {hint} ({res.status}; {where})"
