"""The NLP's structure: what shapes it (targets, starts and durations are its parameters)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import InputError
from ..task.task import TaskSpec

FORMULATIONS = ("reach", "paper")
SMOOTHNESS = ("jerk", "jounce", "acceleration", "torque")


@dataclass(frozen=True)
class ProblemSpec:
    """Everything that shapes the NLP's structure (targets and durations are parameters)."""

    order: int = 4
    intervals: int = 6
    formulation: str = "reach"
    constraint_points: int = 3
    smoothness: str = "jerk"
    #: fraction by which "reach" tightens its limits at the constraint points, so that the
    #: exact polynomial stays inside them between the points (checked densely after);
    #: None = 0.02 for "reach", 0 for "paper" (the paper's problem as posed)
    margin: float | None = None
    #: the task's structure (:class:`casadi_interp.task.task.TaskSpec`); None = the paper's goal
    task: Any = None

    def __post_init__(self):
        if self.margin is None:
            object.__setattr__(self, "margin", 0.02 if self.formulation == "reach" else 0.0)
        for f in ("order", "intervals", "constraint_points"):
            v = getattr(self, f)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
                raise InputError(f"{f}: expected an integer, got {v!r}")
        if self.order < 1:
            raise InputError(f"order: {self.order} must be >= 1 (4 = jounce control)")
        if self.intervals < self.order:
            raise InputError(
                f"intervals: {self.intervals} must be >= order = {self.order} (paper: k >= n)"
            )
        if self.constraint_points < 0:
            raise InputError(f"constraint_points: {self.constraint_points} must be >= 0")
        if self.formulation not in FORMULATIONS:
            raise InputError(
                f"formulation: {self.formulation!r} is not known; valid: {FORMULATIONS}"
            )
        if self.smoothness not in SMOOTHNESS:
            raise InputError(f"smoothness: {self.smoothness!r} is not known; valid: {SMOOTHNESS}")
        if not (0.0 <= self.margin < 0.5):
            raise InputError(f"margin: {self.margin} must be in [0, 0.5)")


def stage1_spec(spec: ProblemSpec) -> ProblemSpec:
    """Stage 1 of the IK-free seed for ``spec``: the task's "paper" problem (eq. 12 for the
    paper's goal) at the knots, margin 0 — every goal's residual, no smooth end, no workspace
    or path rows. The Python planner and the C planner both build it from here."""
    task = spec.task
    if task is not None:
        task = TaskSpec(task.goals)
        task = None if task.classic else task
    return ProblemSpec(spec.order, spec.intervals, "paper", 0, spec.smoothness, task=task)
