"""Running the NLP: validation, typed attempts tried in order, dense verification, the result.

A plan is a short, fixed sequence of :class:`Attempt` objects (problem structure, back-end and
how the initial guess is made), tried until one passes the dense check of :mod:`verify`.
With ``solver="auto"`` (the default):

1. "reach/paper-seeded" (sqp): stage 1 solves the paper's eq. (12) at the knots (no IK) with
   the dense SQP; its end state, moved to the nearest turn of every joint, steers the
   minimum-jerk initial guess of the reach NLP, solved by the dense SQP;
2. "reach/dense" (sqp): ~3× the constraint points, from the best answer so far (only when it
   reached the target: more points only tighten limits between the old ones);
3. "reach/ik-seeded" (sqp): the nearest IK branches as seeds;
4. "reach/paper-seeded/ipopt", "reach/ik-seeded/ipopt": Ipopt from those seeds, where the
   SQP failed;
5. where all of these failed on the default grid (a tight duration, a start mid-motion): the
   dense SQP's attempts 1-3 again on a finer grid (:meth:`~.attempt_loop.AttemptLoop.finer_case`).

A named solver runs the same sequence with that back-end alone (stage 1 still on the SQP).
The "paper" formulation is one attempt: the paper's problem as posed, from a perturbed guess.
The loop that tries them is :class:`~.attempt_loop.AttemptLoop`, mixed into :class:`Planner`.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import time
from collections.abc import Mapping, Sequence
from typing import Any

from ..check.holding import cannot_hold_reason
from ..check.paths import infeasible_reason
from ..errors import InputError
from ..nlp.spec import ProblemSpec, stage1_spec
from ..results.result import AttemptRecord, PlanResult
from ..robot.model import Robot
from ..solvers import check_solver
from ..task.path_rows import pinned
from ..task.target import JointTarget, Target, Waypoint, unreachable_reason
from . import duration as _duration_search
from . import redundancy
from .attempt import (
    AUTO,
    SQP,
    Attempt,
    Built,
    Candidate,
    Case,
    Seed,
    build,
    record,
)
from .attempt_loop import AttemptLoop
from .inputs import make_case
from .min_time import plan_min_time
from .outcome import make_result
from .progress import reporting

EFFORTS = ("fast", "best")
#: auto's Ipopt fallbacks with effort "fast": Ipopt's CPU cap per solve and per attempt [s]
FALLBACK_BUDGET = 3.0
#: a named engine's attempts with effort "fast": its CPU cap per solve [s]; every guess is
#: still tried (a UR5 tight start at 0.7 T plans on Ipopt from its second IK branch after the
#: first failed); effort "best": the engines' own cap, 20 s. From bench_named_engines.py
#: --solves (irb120, ur5, panda; tight moving starts at 1.0, 0.85 and 0.7 T, witnessed
#: targets; ~100 planned solves per engine, wall time on a loaded 2-core VM): the slowest
#: single solve that planned took ipopt 1.0 s, ipopt-lbfgs 8.4 s, sqp-gn 1.4 s, slsqp 23.7 s
#: (under the 20 s CPU cap), where failing Ipopt solves ran to the 20 s cap. The caps are
#: set well above those (ipopt and sqp-gn ~7-10x): a user who names an engine gets its answer
#: on larger tasks and slower machines too; the caps only bound a hopeless solve. The dense
#: SQP needs none.
ENGINE_BUDGET = {"ipopt": 10.0, "ipopt-lbfgs": 10.0, "sqp-gn": 10.0, "slsqp": 20.0}


# ---- the planner --------------------------------------------------------------------------------
class Planner(AttemptLoop):
    """A built problem and solver for one robot and structure; ``plan`` re-solves it for any
    target, start state and duration without rebuilding.

    Options (defaults in :class:`ProblemSpec`): ``order`` n (control = q^(n)), ``intervals``
    k ≥ n, ``formulation`` "reach" or "paper", ``constraint_points`` per interval besides the
    knots, ``smoothness``; ``solver`` ("auto" or one of ``list_solvers()``), ``effort``
    ("fast": the first plan that passes the dense check, a named engine's and auto's Ipopt
    fallbacks' solves under a CPU budget; "best": every attempt, the lowest objective that
    passes, each solve up to the engine's own 20 s), ``codegen`` (nonlinear functions as
    compiled C), ``history`` (record Ipopt's loss per iteration: a Python callback per
    iterate; the SQP always records it), ``verbose`` (solver logs)."""

    def __init__(self, robot: Robot, *, order: int = ProblemSpec.order,
                 intervals: int | None = None,
                 formulation: str = ProblemSpec.formulation,
                 constraint_points: int | None = None,
                 solver: str = AUTO, smoothness: str = ProblemSpec.smoothness,
                 effort: str = "fast", verbose: bool = False, codegen: bool = False,
                 history: bool = False):  # fmt: skip
        if not isinstance(robot, Robot):
            raise InputError(f"robot: expected a casadi_interp.Robot, got {type(robot).__name__}")
        if solver != AUTO:
            check_solver(solver)
        if effort not in EFFORTS:
            raise InputError(f"effort: {effort!r} is not known; valid: {list(EFFORTS)}")
        cp = ProblemSpec.constraint_points if constraint_points is None else constraint_points
        self.robot, self.solver, self.verbose, self.effort = robot, solver, verbose, effort
        self.codegen, self.history = bool(codegen), bool(history)
        self._intervals_given = intervals is not None
        k = ProblemSpec.intervals if intervals is None else intervals
        self.spec = ProblemSpec(order, k, formulation, cp, smoothness)
        first = self.attempts()[0]
        built = self._build(first.spec, first.solver)
        self.problem, self.backend, self.build_time = built.problem, built.backend, built.build_time

    def prepare(self) -> float:
        """Build now what the default attempts on the dense SQP build on first use (stage 1's
        problem, the denser re-solve's), so that a warmed worker's first plans cost what its
        later ones do; Ipopt's fallbacks (~1-2 s each) stay lazy. The seconds it took."""
        t0 = time.perf_counter()
        if self.spec.formulation != "paper":
            self._build(stage1_spec(self.spec), SQP)
            redundancy.prepare(self.robot)
        for a in self.attempts():
            if a.solver == SQP:
                self._build(a.spec, a.solver, budget=a.budget)
        return time.perf_counter() - t0

    @property
    def intervals(self) -> int | None:
        """The ``intervals`` option as given: None for the default (6, plus 3 per via-point
        and at least 24 for ``duration="min"``, decided per plan)."""
        return self.spec.intervals if self._intervals_given else None

    def _build(self, spec: ProblemSpec, solver: str, history: bool | None = None,
               budget: float | None = None) -> Built:  # fmt: skip
        h = self.history if history is None else history
        return build(self.robot, spec, solver, verbose=self.verbose, compiled=self.codegen,
                     history=h or solver == "sqp", max_cpu_time=budget)  # fmt: skip

    def attempts(self, spec: ProblemSpec | None = None) -> tuple[Attempt, ...]:
        """The attempts ``plan`` tries, in order (see the module docstring), for ``spec``
        (default: the planner's). Every engine takes every task: the NLP is one."""
        primary = SQP if self.solver == AUTO else self.solver
        own = (ENGINE_BUDGET.get(primary) if self.solver != AUTO and self.effort == "fast"
               else None)  # fmt: skip
        fallback = FALLBACK_BUDGET if self.effort == "fast" else None
        s = spec or self.spec
        # a task's spec compares by structure alone (another call's obstacles, paths compare
        # equal): made afresh; the paper's goal (task None) made once
        make = _classic_attempts if s.task is None else _attempts
        return make(self.solver, s, own, fallback)

    def plan(self, target: Target | JointTarget, duration: float | str = 2.0, *, q0=None,
             start=None, via: Sequence[Waypoint] = (), end: str = "free",
             obstacles: Sequence = (), floor: bool = False, self_collision: bool = False,
             clearance: float = 0.01, radii: Mapping[str, float] | None = None,
             allowed_pairs: Sequence[tuple[str, str]] = (), max_duration: float = 10.0,
             constraints: Sequence = (), raise_on_failure: bool = True,
             progress: Any = None) -> PlanResult:  # fmt: skip
        """Plan to ``target`` (a Target or JointTarget) at t = ``duration`` [s] (or "min": the
        shortest T up to ``max_duration`` at which a plan meets every limit) from ``q0``
        (dof,) or the full ``start`` (order, dof); neither: from rest at ``robot.home``.

        ``via``: waypoints at times in (0, T); ``end``: "free" (pose and twist only, the
        paper) or "smooth" (also q̈(T) = … = q^(n−1)(T) = 0); ``obstacles``, ``floor`` (the
        plane z = 0), ``self_collision``, ``clearance`` [m], ``radii`` {link: m},
        ``allowed_pairs``: the workspace, kept on the constraint points and verified on the
        dense grid; ``constraints``: task-space path constraints (LinePath, KeepAxis,
        MaxTcpSpeed, MaxTcpAcceleration, TcpBox), the same way. Raises PlanningError (with
        ``.result``) unless ``raise_on_failure=False``; bad input raises InputError/TargetError
        either way, before solving. ``progress``: a callable ``(message, elapsed_s)`` told of
        each attempt as it starts (a long call is seen working), ``True`` for one line each on
        stderr."""
        with reporting(progress):
            return self._plan(target, duration, q0, start, via, end, obstacles, floor,
                              self_collision, clearance, radii, allowed_pairs, max_duration,
                              constraints, raise_on_failure)  # fmt: skip

    def _plan(self, target, duration, q0, start, via, end, obstacles, floor, self_collision,
              clearance, radii, allowed_pairs, max_duration, constraints,
              raise_on_failure) -> PlanResult:  # fmt: skip
        robot = self.robot
        case = make_case(robot, self.spec, self._intervals_given, target, duration, q0, start,
                         via, end, obstacles, floor,
                          self_collision, clearance, radii, allowed_pairs,
                          max_duration, constraints)  # fmt: skip
        t_start = time.perf_counter()
        why = unreachable_reason(robot, target)
        if why:  # a planning outcome, decided before any solve
            records = [AttemptRecord("workspace check", why, False)]
            return make_result(self, case, None, records, time.perf_counter() - t_start,
                                self.build_time, raise_on_failure, status="unreachable",
                                message=why)  # fmt: skip
        if case.paths is not None and duration != "min":  # decided before any solve too
            pin = pinned(robot, case.X0[0], target, case.via, case.T)
            why = infeasible_reason(case.paths, pin)
            if why:
                records = [AttemptRecord("path constraint check", why, False)]
                return make_result(self, case, None, records, time.perf_counter() - t_start,
                                   self.build_time, raise_on_failure, status="path_infeasible",
                                   message=why)  # fmt: skip
        end_mode = case.spec.task.end if case.spec.task is not None else "free"
        why = cannot_hold_reason(robot, case.X0, target, end_mode)
        if why:  # no duration helps: decided before any solve too
            records = [AttemptRecord("static torque check", why, False)]
            return make_result(self, case, None, records, time.perf_counter() - t_start,
                                self.build_time, raise_on_failure, status="cannot_hold",
                                message=why)  # fmt: skip
        if duration == "min":
            return plan_min_time(self, case, max_duration, t_start, raise_on_failure)
        best, records, build_time = self._attempt_all_c(case)
        if best is None or not best.check.ok:  # a tight duration, a moving start: a finer grid
            case, best, bt = self._attempt_finer(case, best, records)
            build_time += bt
        if best is not None and best.check.ok and case.spec.formulation == "reach":
            fixed = self._untwist(case, best)
            if fixed is not None:
                records.append(record(fixed, time.perf_counter() - t_start))
                best = fixed
        solve_time = time.perf_counter() - t_start
        return make_result(self, case, best, records, solve_time, self.build_time + build_time,
                            raise_on_failure)  # fmt: skip

    def feasible(self, case: Case, duration: float, engine: str | None = None,
                 every_seed: bool = False) -> Candidate | None:  # fmt: skip
        """The plan the fast attempts (on ``engine``, default the planner's; ``every_seed``:
        the IK-seeded ones too) find for ``case`` in ``duration`` [s], if it passes."""
        return _duration_search.feasible(self, case, duration, engine, every_seed)

    def shortest_duration(self, case: Case, **kw) -> tuple[float, Candidate] | None:
        """See :func:`casadi_interp.planning.duration.shortest_duration`."""
        return _duration_search.shortest_duration(self, case, **kw)


def _attempts(solver: str, s: ProblemSpec, own: float | None,
              fallback_budget: float | None) -> tuple[Attempt, ...]:  # fmt: skip
    """:meth:`Planner.attempts` of a planner with ``solver`` for ``s``, the engine's budget
    ``own`` and auto's fallbacks' ``fallback_budget`` (effort "fast"; None: "best")."""
    primary = SQP if solver == AUTO else solver
    if s.formulation == "paper":
        return (Attempt("paper", s, Seed.PERTURBED, primary, own),)
    if solver == AUTO and s.smoothness == "torque":
        primary = "ipopt"  # not a quadratic objective: the dense SQP does not take it
    # distances and paths move faster between points than joint limits do: they get 16
    task = s.task
    dense_min = 16 if task is not None and (task.collision or task.paths) else 8
    dense = dataclasses.replace(s, constraint_points=max(3 * s.constraint_points, dense_min))
    fallback = solver == AUTO and primary != "ipopt"
    out = [Attempt("reach/paper-seeded", s, Seed.PAPER, primary, own),
           Attempt("reach/dense", dense, Seed.PREVIOUS, primary, own),
           Attempt("reach/ik-seeded", dense, Seed.IK, primary, own)]  # fmt: skip
    if fallback:  # Ipopt last: where the SQP failed from stage 1, the IK-seeded SQP
        # usually plans in an iteration or two, and Ipopt's failed fallback cost ~1 s first
        # (bench_targets.py: the slowest witnessed UR5 target 1084 -> 175 ms)
        # each with a budget: where the SQP failed from every seed, Ipopt that ends
        # "infeasible" spent up to 20 s a guess (a UR5 tight moving start at 0.7 T: 18 s
        # over three IK branches), where the fallbacks that plan took ~1 s
        b = fallback_budget
        out += [Attempt("reach/paper-seeded/ipopt", s, Seed.PAPER, "ipopt", b, True),
                Attempt("reach/ik-seeded/ipopt", dense, Seed.IK, "ipopt", b, True)]  # fmt: skip
    return tuple(out)


#: :func:`_attempts` of the paper's goal (task None), made once per structure and budgets
#: (frozen; :func:`plan` makes a Planner a call)
_classic_attempts = functools.lru_cache(maxsize=64)(_attempts)


def plan(robot: Robot, target: Target | JointTarget, duration: float | str = 2.0, *,
         q0=None, start=None, order: int = ProblemSpec.order, intervals: int | None = None,
         solver: str = AUTO, formulation: str = ProblemSpec.formulation,
         constraint_points: int | None = None, smoothness: str = ProblemSpec.smoothness,
         effort: str = "fast", raise_on_failure: bool = True, verbose: bool = False,
         codegen: bool = False, history: bool = False, progress: Any = None,
         **task) -> PlanResult:  # fmt: skip
    """Plan a joint trajectory reaching ``target`` at t = ``duration`` [s] (or "min").

    See docs/api.md. Builds (or reuses) a :class:`Planner` and calls its ``plan``; ``task``
    options (via, end, obstacles, floor, self_collision, clearance, radii, allowed_pairs,
    max_duration, constraints) go to :meth:`Planner.plan`."""
    bad = sorted(set(task) - TASK_OPTIONS)
    if bad:  # before building anything (a TypeError from Planner.plan would come after)
        raise InputError(f"plan: unknown option(s) {bad}; valid: {sorted(PLAN_OPTIONS)}")
    planner = Planner(robot, order=order, intervals=intervals, formulation=formulation,
                      constraint_points=constraint_points, solver=solver, smoothness=smoothness,
                      effort=effort, verbose=verbose, codegen=codegen,
                      history=history)  # fmt: skip
    return planner.plan(target, duration, q0=q0, start=start, raise_on_failure=raise_on_failure,
                        progress=progress, **task)


#: the ``task`` keywords :func:`plan` passes to :meth:`Planner.plan`, and every option it takes
TASK_OPTIONS = frozenset(inspect.signature(Planner.plan).parameters) - {
    "self", "target", "duration", "q0", "start", "raise_on_failure", "progress"}
PLAN_OPTIONS = frozenset(inspect.signature(plan).parameters) - {"robot", "target", "task"}
PLAN_OPTIONS |= TASK_OPTIONS
