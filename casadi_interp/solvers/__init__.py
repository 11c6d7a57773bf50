"""Solver back-ends over one built :class:`~casadi_interp.problem.Problem`, by name.

A registry in the manner of qpsolvers: ``make_backend(problem, name, ...)`` looks the name up
and builds the back-end once; ``backend.solve(x0, p)`` returns a :class:`SolveReport`.
Compiled C (``compiled=True``) is an option of the back-ends that run on ``casadi.nlpsol``."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from ..errors import CodegenError, SolverError
from .base import CPU_BUDGET_STATUS, Backend, SolveReport
from .nlpsol import NlpsolBackend
from .slsqp import ScipyBackend
from .sqp import SqpBackend

__all__ = ["CPU_BUDGET_STATUS", "Backend", "SolveReport", "SOLVERS", "check_solver",
           "list_solvers", "make_backend"]


@dataclass(frozen=True)
class SolverEntry:
    factory: Callable[..., Backend]
    description: str
    compilable: bool = False


SOLVERS: dict[str, SolverEntry] = {
    "ipopt": SolverEntry(NlpsolBackend, "Ipopt, exact Hessian of the Lagrangian", True),
    "ipopt-lbfgs": SolverEntry(
        NlpsolBackend, "Ipopt, limited-memory quasi-Newton Hessian (the paper's method)", True
    ),
    "sqp-gn": SolverEntry(
        NlpsolBackend, "CasADi sqpmethod (qpOASES) with a Gauss–Newton Hessian of the objective",
        True,
    ),
    "sqp": SolverEntry(
        SqpBackend, "Dense SQP: linear limits precomputed, one CasADi call and one DAQP QP per"
        " iteration, ℓ1 merit line search, elastic mode", True
    ),
    "slsqp": SolverEntry(
        ScipyBackend, "SciPy SLSQP fed CasADi's exact gradients and constraint Jacobians"
    ),
}


AUTO = "auto"  #: the planner's default: the dense SQP first, then Ipopt, then IK seeds


def list_solvers() -> list[str]:
    """Names accepted by ``plan(..., solver=...)``: "auto" (the default) and the back-ends."""
    return [AUTO, *SOLVERS]


def check_solver(name: object) -> str:
    """``name`` if it is a known solver; otherwise SolverError listing the valid names."""
    if not isinstance(name, str) or name not in SOLVERS:
        raise SolverError(f"solver: {name!r} is not known; valid: {list_solvers()}")
    return name


def make_backend(problem, name: str, *, compiled: bool = False, **options) -> Backend:
    """Build back-end ``name`` over ``problem`` (options: verbose, max_iter, history, …)."""
    entry = SOLVERS[check_solver(name)]
    if compiled and not entry.compilable:
        compilable = [k for k, e in SOLVERS.items() if e.compilable]
        raise CodegenError(f"codegen: solver {name!r} has no compiled form; valid: {compilable}")
    if entry.compilable:
        options["compiled"] = compiled
    return entry.factory(problem, name, **options)
