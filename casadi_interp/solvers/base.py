"""What every solver back-end returns (:class:`SolveReport`) and promises (:class:`Backend`)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from .._util import readonly

#: the status of a solve stopped at its CPU budget (a back-end's ``max_cpu_time``): Ipopt's own
#: word for it, used by every engine; its report's ``extras["cpu_budget"]`` holds the budget [s]
CPU_BUDGET_STATUS = "Maximum_CpuTime_Exceeded"


def budget_message(seconds: float) -> str:
    """The message of a solve stopped at its CPU budget."""
    return f"{CPU_BUDGET_STATUS}: stopped at its CPU budget of {seconds:g} s per solve"


@dataclass(frozen=True)
class SolveReport:
    """One solve: the solution ``x``, whether the solver says it converged, and its evidence.

    ``message`` keeps the solver's own text (an exception it raised, its return status), so a
    failure is never swallowed; ``loss_history`` is the paper's loss (eq. 12) per iteration when
    it was recorded (empty otherwise); ``objective_history`` and ``violation_history`` are the
    NLP's objective and largest constraint violation per iteration where the back-end has them.
    """

    x: np.ndarray
    status: str
    solved: bool
    iterations: int
    solve_time: float
    message: str = ""
    loss_history: tuple[float, ...] = ()
    objective_history: tuple[float, ...] = ()
    violation_history: tuple[float, ...] = ()
    extras: dict = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "x", readonly(np.asarray(self.x, float).ravel()))
        for f in ("loss_history", "objective_history", "violation_history"):
            object.__setattr__(self, f, tuple(float(v) for v in getattr(self, f)))


class Backend(Protocol):
    """A solver built once over one problem, solved for many parameter vectors ``p``."""

    name: str
    build_time: float

    def solve(self, x0: np.ndarray, p: np.ndarray) -> SolveReport: ...
