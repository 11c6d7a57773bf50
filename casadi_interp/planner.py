"""Running the NLP: attempts, dense verification, and the result (``plan``, ``Planner``)."""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field

import numpy as np

from . import seed, verify
from .errors import InfeasibleError, InputError, PlanningError, TargetError
from .model import Robot
from .problem import Problem, ProblemSpec
from .solvers import check_solver, make_backend
from .target import Target, check_reachable
from .trajectory import Trajectory

log = logging.getLogger(__name__)

DEFAULT_CONSTRAINT_POINTS = 3
_CACHE: dict = {}  # (robot fingerprint, spec, solver, verbose) -> (problem, backend)


def _built(robot: Robot, spec: ProblemSpec, solver: str, verbose: bool):
    """The built problem and solver for this structure, built once per process."""
    key = (robot.fingerprint, spec, solver, verbose)
    if key not in _CACHE:
        t0 = time.perf_counter()
        problem = Problem(robot, spec)
        backend = make_backend(problem, solver, verbose=verbose)
        _CACHE[key] = (problem, backend, time.perf_counter() - t0)
        if len(_CACHE) > 32:
            _CACHE.pop(next(iter(_CACHE)))
        return _CACHE[key]
    problem, backend, _ = _CACHE[key]
    return problem, backend, 0.0


@dataclass(frozen=True)
class PlanResult:
    """The outcome of :func:`plan`: status, metrics, the controls and the exact trajectory."""

    success: bool
    status: str
    violations: tuple
    loss: float
    iterations: int
    solve_time: float
    build_time: float
    loss_history: np.ndarray
    controls: np.ndarray
    trajectory: Trajectory
    target: Target
    robot: Robot = field(repr=False)
    problem: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)
    max_ratio: dict = field(default_factory=dict)
    attempts: tuple = ()
    extras: dict = field(default_factory=dict)

    def save(self, path) -> None:
        """Write the result as JSON (atomically); :func:`load_result` reads it back."""
        from .results import save_result

        save_result(self, path)

    def summary(self) -> str:
        e = self.errors
        lines = [
            f"status: {self.status} (success: {self.success})",
            f"iterations: {self.iterations}, solve time {self.solve_time * 1e3:.1f} ms,"
            f" build time {self.build_time * 1e3:.1f} ms",
            f"loss (eq. 12): {self.loss:.3e}",
            f"final error: position {e.get('position', np.nan):.2e} m, rotation"
            f" {e.get('rotation', np.nan):.2e}, twist {e.get('twist', np.nan):.2e}",
            "largest |value|/limit on the dense grid: "
            + ", ".join(f"{k} {v:.3f}" for k, v in self.max_ratio.items()),
        ]
        for v in self.violations:
            lines.append(f"VIOLATION: {v}")
        return "\n".join(lines)


def _start_state(robot: Robot, order: int, q0, start) -> np.ndarray:
    m = robot.dof
    if start is not None and q0 is not None:
        raise InputError("give either q0 or start, not both")
    if start is not None:
        try:
            X0 = np.asarray(start, dtype=float)
        except (TypeError, ValueError) as e:
            raise InputError(f"start: expected numbers of shape ({order}, {m})") from e
        if X0.ndim == 1 and X0.shape == (m,):
            X0 = np.vstack([X0, np.zeros((order - 1, m))])
        if X0.shape != (order, m):
            raise InputError(
                f"start: expected shape (order, dof) = ({order}, {m}) (q, q̇, … q^(n-1)),"
                f" got {X0.shape}"
            )
    else:
        X0 = np.zeros((order, m))
        if q0 is not None:
            X0[0] = robot._vec(q0, "q0")
    if not np.all(np.isfinite(X0)):
        r, j = np.argwhere(~np.isfinite(X0))[0]
        raise InputError(f"start[{r}][{j}] (joint {robot.joint_names[j]!r}) is {X0[r, j]}")
    for j, nm in enumerate(robot.joint_names):
        q = X0[0, j]
        if not (robot.q_min[j] - 1e-9 <= q <= robot.q_max[j] + 1e-9):
            raise InputError(
                f"start position of joint {j + 1} ({nm!r}) is {q:.6g} rad, outside its limits"
                f" [{robot.q_min[j]:.6g}, {robot.q_max[j]:.6g}]"
            )
        if order >= 2 and abs(X0[1, j]) > robot.v_max[j] * (1 + 1e-9):
            raise InputError(
                f"start velocity of joint {j + 1} ({nm!r}) is {X0[1, j]:.6g} rad/s, beyond"
                f" v_max = {robot.v_max[j]:.6g}"
            )
    return X0


def _duration(duration) -> float:
    try:
        T = float(duration)
    except (TypeError, ValueError) as e:
        raise InputError(f"duration: expected a number of seconds, got {duration!r}") from e
    if not math.isfinite(T) or T <= 0:
        raise InputError(f"duration: {duration!r} must be a finite number > 0 [s]")
    return T


class Planner:
    """A built problem and solver for one robot and structure; ``plan`` re-solves it for any
    target, start state and duration without rebuilding."""

    def __init__(self, robot: Robot, order: int = 4, intervals: int = 6,
                 formulation: str = "reach", constraint_points: int | None = None,
                 solver: str = "ipopt", smoothness: str = "jerk", verbose: bool = False,
                 builder=None):  # fmt: skip
        if not isinstance(robot, Robot):
            raise InputError(f"robot: expected a casadi_interp.Robot, got {type(robot).__name__}")
        check_solver(solver)
        cp = DEFAULT_CONSTRAINT_POINTS if constraint_points is None else constraint_points
        self.robot, self.solver, self.verbose = robot, solver, verbose
        # "reach" tightens its limits by a small margin at the constraint points so that the
        # exact polynomial stays inside them between the points (checked densely after)
        margin = 0.02 if formulation == "reach" else 0.0
        self.spec = ProblemSpec(order, intervals, formulation, cp, smoothness, margin)
        # builder(robot, spec, solver, verbose) -> (problem, backend, build time [s]); the
        # compiled planner (codegen) swaps in one that loads generated C
        self._build = builder or _built
        self.problem, self.backend, self.build_time = self._build(robot, self.spec, solver, verbose)

    def _attempts(self):
        """(name, spec, initial guess), tried in order until one passes the dense check.

        "paper" is the paper's problem as posed: one attempt, no rescue."""
        s = self.spec
        if s.formulation == "paper":
            return [("paper", s, "perturbed")]
        dense = ProblemSpec(s.order, s.intervals, "reach", max(3 * s.constraint_points, 8),
                            s.smoothness, margin=0.02)  # fmt: skip
        return [("reach/paper-seeded", s, "paper"), ("reach/dense", dense, "best"),
                ("reach/ik-seeded", dense, "ik")]  # fmt: skip

    def _perturbed_solve(self, problem, backend, p, rng, trials: int = 3, scale: float = 0.3):
        """Solve from seeded random guesses (U = 0 sits on the IRB-120's wrist singularity,
        errata item 7) until the paper's loss is ~0; the best run is kept."""
        best, iters = None, 0
        for trial in range(trials):
            x, info = backend.solve(scale * rng(trial).standard_normal(problem.n_x), p)
            iters += info["iterations"]
            loss = float(problem.loss_fn(x, p))
            if best is None or loss < best[0]:
                best = (loss, x, info)
            if loss < 1e-12:  # the paper reports 6.27e-12
                break
        loss, x, info = best
        return x, {**info, "iterations": iters}

    def _first_feasible(self, problem, backend, p, guesses, X0, target, T):
        """Solve from each guess in turn; the first that passes the dense check wins, else the
        one closest to the target."""
        best, iters = None, 0
        for x0 in guesses:
            x, info = backend.solve(x0, p)
            iters += info["iterations"]
            traj = Trajectory(T, X0, x.reshape(self.spec.intervals, -1), robot=self.robot)
            chk = verify.check(traj, self.robot, target)
            score = (chk.ok, chk.target_reached, -len(chk.violations))
            if best is None or score > best[0]:
                best = (score, x, info)
            if chk.ok:
                break
        _, x, info = best
        return x, {**info, "iterations": iters}

    def _paper_end_state(self, X0, target, T, rng):
        """Stage 1 of the IK-free seed: solve eq. (12) at the knots (the paper's method) and keep
        its end state (q_T, q̇_T) as the joint-space goal of a minimum-jerk initial guess."""
        s = self.spec
        pspec = ProblemSpec(s.order, s.intervals, "paper", 0, s.smoothness)
        # Gauss–Newton SQP: on eq. (12) it needs ~10 iterations where Ipopt needs ~30 (measured
        # on Table IV and 15 random targets: 10 ms vs 146 ms, no more stalls)
        problem, backend, bt = self._build(self.robot, pspec, "sqp-gn", False)
        p = problem.parameters(X0, target, T)
        x, info = self._perturbed_solve(problem, backend, p, rng, scale=0.1)
        traj = Trajectory(T, X0, x.reshape(s.intervals, -1))
        end = traj.knots[-1].copy()
        end[2:] = 0.0
        return end, float(problem.loss_fn(x, p)), info, bt

    def plan(self, target: Target, duration: float = 2.0, q0=None, start=None,
             raise_on_failure: bool = True) -> PlanResult:  # fmt: skip
        """Plan to ``target`` in ``duration`` seconds from ``q0`` (or the full ``start``)."""
        if not isinstance(target, Target):
            raise TargetError(
                f"target: expected a casadi_interp.Target, got {type(target).__name__}"
            )
        robot, s = self.robot, self.spec
        T = _duration(duration)
        X0 = _start_state(robot, s.order, q0, start)
        check_reachable(robot, target)
        t_start = time.perf_counter()
        build_time = self.build_time
        attempts, best = [], None
        total_iters, history = 0, []
        prev_x = None
        stage1_history: list = []

        def rng(i):
            return np.random.default_rng(1000 + i)

        for name, spec, init in self._attempts():
            problem, backend, bt = self._build(robot, spec, self.solver, self.verbose)
            build_time += bt
            p = problem.parameters(X0, target, T)
            t0 = time.perf_counter()
            note = {}
            if init == "paper":
                end, l1, info1, bt1 = self._paper_end_state(X0, target, T, rng)
                build_time += bt1
                total_iters += info1["iterations"]
                note["stage1_loss"] = l1
                stage1_history = info1["loss_history"]
                if l1 > 1e-4:  # eq. (12) stalled in a local minimum: its end state is no goal
                    status = f"stage 1 stalled at loss {l1:.2e}"
                    attempts.append({"name": name, "status": status, "success": False,
                                     "iterations": info1["iterations"]})  # fmt: skip
                    continue
                x0 = seed.steer_controls(s.order, s.intervals, X0, end, T).ravel()
            elif init == "ik":
                sols = seed.ik_solutions(robot, target, rng(7), q_ref=X0[0])
                if not sols:
                    attempts.append({"name": name, "status": "no IK solution within limits",
                                     "success": False})  # fmt: skip
                    continue
                x0 = []
                for q_star in sols[:3]:  # the closest IK branches, one NLP each until success
                    end = np.zeros_like(X0)
                    end[0] = q_star
                    if s.order >= 2:
                        end[1] = seed.end_velocity(robot, q_star, target.twist)
                    x0.append(seed.steer_controls(s.order, s.intervals, X0, end, T).ravel())
            elif init == "best":
                if best is None or not best[5].target_reached:
                    continue  # refining limits only helps a plan that reaches the target
                x0 = prev_x
            else:
                x0 = None
            if x0 is None:
                x, info = self._perturbed_solve(problem, backend, p, rng)
            elif isinstance(x0, list):
                x, info = self._first_feasible(problem, backend, p, x0, X0, target, T)
            else:
                x, info = backend.solve(x0, p)
            total_iters += info["iterations"]
            history += info["loss_history"]
            U = x.reshape(s.intervals, robot.dof)
            traj = Trajectory(T, X0, U, robot=robot)
            chk = verify.check(traj, robot, target)
            loss = float(problem.loss_fn(x, p))
            ok = chk.ok
            rec = {"name": name, "status": info["status"], "success": ok,
                   "iterations": info["iterations"], "time": time.perf_counter() - t0,
                   "violations": len(chk.violations), **note}  # fmt: skip
            attempts.append(rec)
            log.debug("attempt %s", rec)
            score = (ok, chk.target_reached, -len(chk.violations), -loss)
            if best is None or score > best[0]:
                best = (score, name, x, info, traj, chk, loss, spec)
            prev_x = best[2]
            if ok:
                break
        solve_time = time.perf_counter() - t_start
        if best is None:
            raise PlanningError("no attempt could start (no initial guess found)")
        (ok, *_), name, x, info, traj, chk, loss, spec = best
        status = "solved" if ok else self._failure_status(chk, info)
        res = PlanResult(
            success=bool(ok), status=status, violations=chk.violations, loss=loss,
            iterations=total_iters, solve_time=solve_time, build_time=build_time,
            loss_history=np.array(history), controls=x.reshape(s.intervals, robot.dof),
            trajectory=traj, target=target, robot=robot,
            problem={"order": s.order, "intervals": s.intervals, "formulation": s.formulation,
                     "constraint_points": s.constraint_points, "smoothness": s.smoothness,
                     "solver": self.solver, "duration": T, "start": X0.tolist()},
            errors={"position": chk.position_error, "rotation": chk.rotation_error,
                    "twist": chk.twist_error},
            max_ratio=chk.max_ratio, attempts=tuple(attempts),
            extras={"attempt": name, "stage1_loss_history": stage1_history,
                    "solver_status": info["status"],
                    "dense_samples": chk.n_samples, "final_spec": spec.__dict__},
        )  # fmt: skip
        if not ok and raise_on_failure:
            res.extras["diagnosis"] = self._diagnose(X0, target, T)
            raise self._error(res, T)
        return res

    @staticmethod
    def _failure_status(chk, info) -> str:
        if not chk.target_reached:
            return "target_not_reached"
        if chk.violations:
            return "limits_violated"
        return "solver_failed:" + info["status"]

    def _diagnose(self, X0, target, T) -> dict:
        """Why a plan failed, from the smoothest trajectory that reaches an IK solution of the
        target in T with limits ignored: what it breaks, and a duration at which it does not."""
        robot, s = self.robot, self.spec
        q_star = seed.ik(robot, target, np.random.default_rng(7), q_ref=X0[0])
        if q_star is None:
            return {"ik": False}
        end = np.zeros_like(X0)
        end[0] = q_star
        if s.order >= 2:
            end[1] = seed.end_velocity(robot, q_star, target.twist)
        out: dict = {"ik": True, "q_star": q_star.tolist(), "binding": [], "duration": None}
        for f in (1.0, 1.25, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 16.0):
            U = seed.steer_controls(s.order, s.intervals, X0, end, T * f)
            chk = verify.check(Trajectory(T * f, X0, U, robot=robot), robot, target, 20, 200.0)
            if f == 1.0:
                worst = sorted(chk.violations, key=lambda v: -v.ratio)[:4]
                out["binding"] = [(v.joint_index, v.joint, v.quantity, v.ratio) for v in worst]
            if not chk.violations:
                out["duration"] = T * f
                break
        return out

    @staticmethod
    def _error(res: PlanResult, T: float) -> PlanningError:
        diag = res.extras.get("diagnosis", {})
        binding = [(v.joint_index, v.joint, v.quantity, v.ratio) for v in res.violations]
        if not binding or res.status == "target_not_reached":  # then the diagnosis knows more
            binding = diag.get("binding") or binding
        text = "; ".join(
            f"joint {j + 1} ({nm}) {qty} {r:.2f}× its limit"
            for j, nm, qty, r in sorted(binding, key=lambda b: -b[3])[:4]
        )
        if diag.get("duration"):
            hint = f"Try a longer duration (e.g. {diag['duration']:.3g} s or more)."
        elif binding:
            r = max(b[3] for b in binding)
            hint = f"Try a longer duration (e.g. {T * max(1.5, math.sqrt(r) * 1.2):.3g} s or more)."
        else:
            hint = "Try a longer duration or another start state."
        e = res.errors
        where = (
            f"final position error {e['position']:.2e} m, rotation error {e['rotation']:.2e},"
            f" twist error {e['twist']:.2e}"
        )
        if diag and not diag.get("ik", True):
            return PlanningError(
                f"planning failed ({res.status}): {where}; no IK solution of the target pose"
                " within the joint limits was found either: the pose is probably unreachable"
                " within the limits.",
                res,
            )
        if binding:
            return InfeasibleError(
                f"no trajectory within limits found in T = {T:g} s ({res.status}; {where});"
                f" binding limits: {text}. {hint}",
                res,
            )
        return PlanningError(f"planning failed ({res.status}): {where}. {hint}", res)


def plan(robot: Robot, target: Target, duration: float = 2.0, q0=None, start=None,
         order: int = 4, intervals: int = 6, solver: str = "ipopt", formulation: str = "reach",
         constraint_points: int | None = None, smoothness: str = "jerk",
         raise_on_failure: bool = True, verbose: bool = False, codegen: bool = False,
         ) -> PlanResult:  # fmt: skip
    """Plan a joint trajectory reaching ``target`` (pose and twist) at t = ``duration``.

    See api.md: ``order`` n (control = q^(n)), ``intervals`` k ≥ n, ``formulation`` "reach"
    (hard target, minimise ∫|q^(3)|²) or "paper" (minimise eq. 12), ``constraint_points`` limit
    points per interval besides the knots (0 = the paper's knots only). Raises PlanningError
    (with ``.result``) unless ``raise_on_failure=False``."""
    if codegen:
        from .codegen import compiled_planner

        planner = compiled_planner(robot, order, intervals, formulation, constraint_points,
                                   solver, smoothness, verbose)  # fmt: skip
    else:
        planner = Planner(robot, order, intervals, formulation, constraint_points, solver,
                          smoothness, verbose)  # fmt: skip
    return planner.plan(target, duration, q0=q0, start=start, raise_on_failure=raise_on_failure)
