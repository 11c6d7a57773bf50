"""What the planner tries and keeps: the cache of built problems and back-ends, typed
attempts (structure, back-end, how the initial guess is made), the candidates they produce
and the records a result carries."""

from __future__ import annotations

import dataclasses
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from enum import Enum

import numpy as np

from .._util import GRAPH_LOCK, evict_lru
from ..check import verify
from ..errors import CodegenError
from ..motion.trajectory import Trajectory
from ..nlp import rules
from ..nlp.problem import Problem
from ..nlp.spec import ProblemSpec
from ..results.result import AttemptRecord
from ..robot.model import Robot
from ..solvers import Backend, SolveReport, make_backend, native
from ..task.path_rows import PathSpec
from ..task.target import JointTarget, Target, Waypoint
from ..task.task import CollisionSpec
from . import redundancy

AUTO, SQP = "auto", "sqp"
C = "c"  # the generated C planner run in this process (codegen=True)


# ---- one cache of built problems and solvers ----------------------------------------------------
@dataclass(frozen=True)
class BuildKey:
    robot: str  # fingerprint
    spec: ProblemSpec
    solver: str
    verbose: bool
    compiled: bool
    history: bool
    max_cpu_time: float | None = None  # the engine's CPU cap per solve [s] (None: its own)


@dataclass(frozen=True)
class Built:
    problem: Problem
    backend: Backend
    build_time: float  # [s], 0 when it came from the cache


EFFORTS = ("fast", "best")
#: built problems and back-ends, least recently used first; a back-end holds mutable evaluation
#: buffers, so each thread gets its own (the key holds the thread's id)
_BUILT: OrderedDict[tuple[BuildKey, int], Built] = OrderedDict()
_BUILT_MAX = 32
_LOCK = threading.Lock()


def build(robot: Robot, spec: ProblemSpec, solver: str, *, verbose: bool = False,
          compiled: bool = False, history: bool = True,
          max_cpu_time: float | None = None) -> Built:  # fmt: skip
    """The built problem and back-end for this structure, built once per process and thread
    (least recently used evicted beyond ``_BUILT_MAX``); ``max_cpu_time``: the engine's CPU
    cap per solve (Ipopt, sqpmethod, SLSQP; the dense SQP has none)."""
    key = (BuildKey(robot.fingerprint, spec, solver, verbose, compiled, history, max_cpu_time),
           threading.get_ident())  # fmt: skip
    extra = {} if max_cpu_time is None else {"max_cpu_time": max_cpu_time}
    with _LOCK:
        hit = _BUILT.get(key)
        if hit is not None:
            _BUILT.move_to_end(key)
            return Built(hit.problem, hit.backend, 0.0)
    t0 = time.perf_counter()
    with GRAPH_LOCK:  # CasADi graphs are built one thread at a time
        problem = Problem(robot, spec)
        try:
            backend = make_backend(problem, solver, compiled=compiled, verbose=verbose,
                                   history=history, **extra)  # fmt: skip
        except CodegenError as e:  # no working C compiler: said once, then in memory
            if not (compiled and native.compiler_failed(e)):
                raise
            native.unavailable(e)
            backend = make_backend(problem, solver, compiled=False, verbose=verbose,
                                   history=history, **extra)  # fmt: skip
    built = Built(problem, backend, time.perf_counter() - t0)
    with _LOCK:
        _BUILT[key] = built
        evict_lru(_BUILT, _BUILT_MAX)
    return built


# ---- attempts -----------------------------------------------------------------------------------
def clear_built() -> None:
    """Forget every built back-end of this process (benchmarks time a first build with it)."""
    _BUILT.clear()


class Seed(Enum):
    """How an attempt's initial guesses are made."""

    PAPER = "stage 1: eq. (12) at the knots, its end state steers a minimum-jerk guess"
    PREVIOUS = "the best answer of the attempts before (refinement)"
    IK = "up to three IK branches of the target, steered to"
    PERTURBED = "seeded random controls (U = 0 sits on the IRB-120's wrist singularity)"


@dataclass(frozen=True)
class Attempt:
    name: str
    spec: ProblemSpec
    seed: Seed
    solver: str
    #: with effort "fast", auto's Ipopt fallbacks and a named engine's attempts: the engine's
    #: CPU cap per solve [s] (None: the engine's own)
    budget: float | None = None
    #: auto's fallbacks: no further guess once the attempt has spent ``budget`` (a named
    #: engine tries every guess: its later IK branches plan where the first fails)
    spend_once: bool = False
    #: the dense SQP's (max_iter, max_elastic) per solve, for an attempt that only probes
    #: (None: the engine's own limits)
    probe: tuple[int, int] | None = None


@dataclass(frozen=True)
class Candidate:
    """A solved attempt and its dense check."""

    attempt: Attempt
    report: SolveReport
    trajectory: Trajectory
    check: verify.Check
    loss: float  # eq. (12), Euler angles compared modulo 2π
    objective: float  # what the attempt's NLP minimises

    @property
    def score(self) -> tuple:
        c = self.check
        return (c.ok, c.target_reached, -len(c.violations), -self.objective)


@dataclass
class Case:
    """What one ``plan`` call is about, and the stage-1 seed once it is known."""

    X0: np.ndarray
    target: Target | JointTarget
    T: float
    spec: ProblemSpec
    via: tuple[Waypoint, ...] = ()
    collision: CollisionSpec | None = None
    paths: PathSpec | None = None
    stage1: tuple | None = None  # (guesses, build time, record, why): computed once per call
    #: (spec, solver, guess) of every solve run for this call (a re-plan skips a repeat)
    solved: list = field(default_factory=list)

    def seen(self, spec: ProblemSpec, solver: str, x0: np.ndarray) -> bool:
        """Whether ``solver`` already solved ``spec`` for this call from ``x0`` to rounding
        (1e-9 relative: the untwisting re-plan's guess is stage 1's to ~1e-11 when the turn it
        goes back to is the one stage 1's first guess already lost on)."""
        tol = 1e-9 * (1.0 + float(np.abs(x0).max(initial=0.0)))
        return any(so == solver and g.shape == x0.shape and float(np.abs(g - x0).max()) <= tol
                   and sp == spec for sp, so, g in self.solved)  # fmt: skip

    def check(self, traj: Trajectory, robot: Robot) -> verify.Check:
        return verify.check(traj, robot, self.target, via=self.via, collision=self.collision,
                            paths=self.paths)  # fmt: skip

    def params(self, built: Built) -> np.ndarray:
        """p of the built problem for this call: its obstacles' and paths' numbers."""
        return built.problem.parameters(self.X0, self.target, self.T, self.via,
                                        self.collision, self.paths)  # fmt: skip


def rng(i: int) -> np.random.Generator:
    return np.random.default_rng(rules.GUESS_SEED + i)



def candidate(robot: Robot, built: Built, attempt: Attempt, case: Case, p: np.ndarray,
              rep: SolveReport) -> Candidate:
    """The solve ``rep`` of ``attempt`` for ``case`` (parameters p) as a Candidate: its exact
    trajectory, the dense check, the paper's loss and the attempt's objective."""
    U = rep.x.reshape(attempt.spec.intervals, robot.dof)
    traj = Trajectory(case.T, case.X0, U, robot=robot)
    return Candidate(attempt, rep, traj, case.check(traj, robot), loss_of(built, rep.x, p),
                     objective_of(built, rep.x, p))  # fmt: skip


def compiled_candidate(robot: Robot, built: Built, case: Case) -> Candidate | None:
    """``codegen=True``'s first attempt: the generated C planner (stage 1 and the reach SQP,
    :mod:`casadi_interp.solvers.native`) run in this process on the case's parameters, any
    task the C planner takes, as a Candidate judged by the usual dense check (``built``: the
    reach SQP's problem, for p, the loss and the objective). None where it does not apply or
    no C compiler works."""
    if not native.supported(case.spec):
        return None
    planner = native.compiled_planner(robot, case.spec)
    if planner is None:
        return None
    p = case.params(built)
    t0 = time.perf_counter()
    # the C's dense check (limits on verify.check's grid, torques by its own Newton–Euler, not
    # the NLP's graph) decides a plan without workspace or path constraints; with them (exact
    # distances, path rows) verify.check decides, and the C's check would only repeat part
    own_check = case.collision is None and case.paths is None
    if redundancy.applies(robot, case.spec, case.target, case.via):
        code, U, info = _redundant_plan(robot, planner, case, p, own_check)
    else:
        code, U, info = planner.plan_p(p, dense_check=own_check)
    if code == 1:  # the C's own input check (e.g. a start outside the limits): Python decides
        return None
    rep = SolveReport(U, native.STATUS.get(code, f"code {code}"), code == 0,
                      info["iterations"], time.perf_counter() - t0, native.describe(code, info),
                      extras={"elastic_steps": info["elastic_steps"], "c_code": code})  # fmt: skip
    att = Attempt("c/paper-seeded", case.spec, Seed.PAPER, C)
    if not (own_check and code == 0):  # a failure's report (every violation) is verify.check's
        return candidate(robot, built, att, case, p, rep)
    traj = Trajectory(case.T, case.X0, U, robot=robot)
    ratios = {q: info[f"max_ratio_{q}"]
              for q in ("position", "velocity", "acceleration", "jerk", "torque")}
    chk = verify.goals_only(traj, robot, case.target, ratios, info["dense_samples"],
                            via=case.via)  # fmt: skip
    return Candidate(att, rep, traj, chk, loss_of(built, rep.x, p), info["objective"])


def _redundant_plan(robot: Robot, planner: native.CompiledPlanner, case: Case, p: np.ndarray,
                    own_check: bool) -> tuple[int, np.ndarray, dict]:
    """The C planner's plan_p on an arm with a redundant end state, steered as in memory: C's
    stage 1, then the redundancy-resolved end state (:func:`.redundancy.optimal_end`, where
    it exists) as the reach's goal, then C's reach from it (stage 1's end where it does
    not): the plan the Python planner's first guess makes. (code, controls, info)."""
    code, end, U, info = planner.stage1_p(p)
    if code != 0:  # stalled (or bad input): as plan_p reports it
        return code, U, info
    best = redundancy.optimal_end(robot, case.spec, case.X0, case.T, case.target, case.via,
                                  end)  # fmt: skip
    code, U, reach = planner.plan_p_from_end(p, end if best is None else best,
                                             dense_check=own_check)  # fmt: skip
    stage1 = {q: info[q] for q in ("stage1_iterations", "stage1_trials", "stage1_loss")}
    return code, U, {**reach, **stage1, "iterations": info["iterations"] + reach["iterations"]}


def loss_of(built: Built, x: np.ndarray, p: np.ndarray) -> float:
    """The goals' Σ residual² (eq. 12 for the paper's goal), every Euler angle modulo 2π."""
    return built.problem.loss(x, p)


def objective_of(built: Built, x: np.ndarray, p: np.ndarray) -> float:
    """What the attempt's NLP minimises, by its engine (the SQP's exact quadratic, or the
    symbolic objective)."""
    own = getattr(built.backend, "objective", None)
    if own is not None:
        return float(own(x, p))
    return float(built.problem.objective_fn(x, p))


def record(cand: Candidate, spent: float) -> AttemptRecord:
    rep = cand.report
    return AttemptRecord(
        f"{cand.attempt.name}", rep.status, cand.check.ok, rep.iterations, spent, rep.message,
        len(cand.check.violations), loss_history=rep.loss_history,
        objective_history=rep.objective_history,
        violation_history=rep.violation_history,
        solver=cand.attempt.solver)  # fmt: skip


#: what a failed attempt's message says when its CPU budget stopped it (outcome.py looks for it)
BUDGET_NOTE = "CPU budget"


def budget_note(message: str, attempt: Attempt, capped: int, tried: int, guesses: int) -> str:
    """``message`` and what the attempt's budget (effort "fast") cut: solves stopped at it,
    guesses not tried once it was spent."""
    cut = [f"{capped} solve(s) stopped at it"] if capped else []
    if tried < guesses:
        cut.append(f"{guesses - tried} of {guesses} guesses not tried")
    per = "per solve and attempt" if attempt.spend_once else "per solve"
    return (f"{message}; {BUDGET_NOTE} of {attempt.budget:g} s {per} (effort=\"fast\"):"
            f" {', '.join(cut)}")


def errors(chk: verify.Check) -> dict[str, float]:
    return {"position": chk.position_error, "rotation": chk.rotation_error,
            "twist": chk.twist_error}  # fmt: skip


def with_report(rep: SolveReport, **changes) -> SolveReport:
    return dataclasses.replace(rep, **changes)


