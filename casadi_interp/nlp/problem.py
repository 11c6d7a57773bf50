"""The NLP, built once per problem structure, for every task (no solver here).

Decision variable: the controls U = [u_0; …; u_{k-1}] (k·m values, row-major (k, m)), the n-th
derivative of every joint held on each of k intervals (eq. 14). Parameters p: start, goals,
obstacles, path numbers, via times and T (:mod:`casadi_interp.nlp.layout`), so one built
problem serves every target, start, obstacle placement, path and duration of its structure.
The expressions in U: :mod:`casadi_interp.nlp.transcription`.

    "reach" (default):  min  S(U) = Σ_i ∫ |q^(r)(t)|² dt      (r = 3, jerk, by default)
                        s.t. every goal's rows at its time (:class:`~.task.goal.GoalSpec`;
                             the paper's goal: p(q_T) = p*, ½ vee(R*ᵀR − RᵀR*) = 0,
                             tr(R*ᵀR) ≥ −½, J(q_T) q̇_T = [v*; ω*]),
                             q^(r)(T) = 0 for r = 2 … n−1 (end "smooth")
    "paper":            min  L(U) = Σ |residual|²       (eq. 12 for the paper's goal)
    both, at every constraint point t_j (knots and `constraint_points` per interval):
        q_min ≤ q(t_j) ≤ q_max,  |q̇(t_j)| ≤ v_max,  |τ(q, q̇, q̈)(t_j)| ≤ τ_max   (eq. 13)
        (and |q̈| ≤ a_max, |q⃛| ≤ j_max where finite), distances ≥ clearance (workspace),
        every path constraint's rows ≤ 0 (:mod:`casadi_interp.task.path_rows`)

The bounds, scales, margins and the first-interval rule come from :mod:`casadi_interp.nlp.rules`
(the dense SQP takes them from there too); the bounds depend on the start, so
:meth:`Problem.bounds` gives them per parameter vector. Built with CasADi's Opti (the user's
interface) on first use of :attr:`Problem.nlp`, so an engine that does not need the symbolic
form (the dense SQP) never pays for it.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from typing import cast

import casadi as ca
import numpy as np

from .._util import graph_property
from ..robot.model import Robot
from ..task import path_rows
from ..task.goal import GoalSpec, goal_params
from ..task.path_rows import PathSpec
from ..task.target import Waypoint
from ..task.task import CollisionSpec, TaskSpec
from . import rules, transcription
from .goal_loss import GoalLoss
from .layout import ParameterLayout
from .spec import ProblemSpec

log = logging.getLogger(__name__)


class Problem:
    """The NLP for one robot and one :class:`ProblemSpec` (its ``task`` None: the paper's goal)."""

    def __init__(self, robot: Robot, spec: ProblemSpec):
        self.robot, self.spec = robot, spec
        m = robot.dof
        paper_goal = TaskSpec((GoalSpec("full", m),))
        self.task: TaskSpec = spec.task if spec.task is not None else paper_goal
        self.goals = self.task.goals
        self.n_x = spec.intervals * m
        #: the goals' numbers, then the obstacles' (parameters of the distance rows)
        coll = self.task.collision
        self.n_obstacle = coll.n_params if coll is not None else 0
        self.n_goal_only = sum(g.n_params for g in self.goals)
        self.point_times = rules.point_times(spec)
        #: the path constraints' numbers: per constraint point, after the obstacles'
        self.paths: PathSpec | None = self.task.paths
        self.n_path = self.paths.n_numbers * self.point_times.size if self.paths else 0
        self.layout = ParameterLayout(spec.order, m, self.n_goal_only, self.n_obstacle,
                                      self.n_path, len(self.goals) - 1)  # fmt: skip
        self.n_goal, self.n_p = self.layout.n_goal, self.layout.n_p
        self.build_time = 0.0

    # ---- the parameter layout -----------------------------------------------------------
    def parameters(self, start: np.ndarray, target, duration: float,
                   via: Sequence[Waypoint] = (),
                   collision: CollisionSpec | None = None,
                   paths: PathSpec | None = None) -> np.ndarray:  # fmt: skip
        """p for one call; ``collision``: this call's obstacles, ``paths``: its path
        constraints (same structure as the task's; None: the task's own)."""
        m = self.robot.dof
        if len(via) != len(self.goals) - 1:
            raise ValueError(f"via: {len(via)} waypoints for a problem built with"
                             f" {len(self.goals) - 1}")  # fmt: skip
        gps = [goal_params(target, m)] + [goal_params(w.target, m) for w in via]  # type: ignore[arg-type]
        coll = collision if collision is not None else self.task.collision
        obs = coll.numbers() if coll is not None and self.n_obstacle else np.zeros(0)
        if obs.size != self.n_obstacle:
            raise ValueError(f"collision: {obs.size} obstacle numbers for a problem built with"
                             f" {self.n_obstacle}")  # fmt: skip
        X0 = np.asarray(start, float)
        path = self.path_numbers(X0, target, float(duration), tuple(via), paths)
        return self.layout.pack(X0, np.concatenate(gps), obs, path, [w.time for w in via],
                                duration)  # fmt: skip

    def path_numbers(self, X0: np.ndarray, target, T: float, via: tuple,
                     paths: PathSpec | None = None) -> np.ndarray:  # fmt: skip
        """The path constraints' numbers at every constraint point (point-major), their
        bounds tightened by :data:`rules.PATH_MARGIN`."""
        spec = paths if paths is not None else self.paths
        if not self.n_path:
            return np.zeros(0)
        if spec is None or spec.key != self.paths.key:  # type: ignore[union-attr]
            raise ValueError("paths: a structure other than the built problem's")
        pin = path_rows.pinned(self.robot, np.reshape(X0, (self.spec.order, -1))[0], target, via, T)
        return path_rows.point_numbers(spec, pin, self.point_times * T, rules.PATH_MARGIN).ravel()

    def unpack(self, p: np.ndarray):
        """(X0 (n, m), goal and obstacle numbers, via times [s], T [s]) from p."""
        return self.layout.unpack(p)

    # ---- the bounds (they depend on the start: the first-interval rule) -----------------
    def bounds(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lbg, ubg) of :attr:`nlp`'s g for the parameters p."""
        X0 = self.unpack(p)[0]
        return self._bounds(X0, self.start_torque(X0))

    def start_torque(self, X0: np.ndarray) -> np.ndarray:
        """τ at the start state X0 (order, dof), by the robot's CasADi RNEA."""
        n, z = self.spec.order, np.zeros(self.robot.dof)
        return np.asarray(self.robot.symbolic["inverse_dynamics"](
            X0[0], X0[1] if n >= 2 else z, X0[2] if n >= 3 else z)).ravel()

    @graph_property
    def lbg(self) -> np.ndarray:
        """The bounds without the first-interval relaxation (a start inside every limit)."""
        return self._bounds(None, None)[0]

    @graph_property
    def ubg(self) -> np.ndarray:
        return self._bounds(None, None)[1]

    def _bounds(self, X0, tau0) -> tuple[np.ndarray, np.ndarray]:
        lo, hi = rules.limit_bounds(self.robot.limits, self.spec, X0, tau0)
        return np.concatenate([lo, self._tail[0]]), np.concatenate([hi, self._tail[1]])

    # ---- the symbolic NLP -------------------------------------------------------------------
    @graph_property
    def free_time(self) -> dict:
        """The same NLP with the duration a decision variable (``duration="min"`` on an nlpsol
        engine): {"x": [vec U; T], "p", "f": T, "g": [g; T]} — the rows of :attr:`nlp` with T
        a variable instead of the parameter (whose slot in p is then unused), and T itself as
        the last row for its bounds."""
        return self._build(free_time=True)["nlp"]

    @graph_property
    def _built(self) -> dict:
        t0 = time.perf_counter()
        out = self._build()
        self.build_time = time.perf_counter() - t0
        log.debug("built %s problem in %.3f s", self.spec, self.build_time)
        return out

    @property
    def nlp(self) -> dict:
        """{"x", "p", "f", "g"}: the NLP's symbols and expressions (for ``casadi.nlpsol``)."""
        return self._built["nlp"]

    @property
    def opti(self) -> ca.Opti:
        return self._built["opti"]

    @property
    def constraint_names(self) -> list:
        """One label per row of g: (family, joint or component, time as a fraction of T)."""
        return self._built["labels"]

    @property
    def residual(self):
        """The goals' least-squares residual (eq. 12 for the paper's goal), an expression."""
        return self._built["residual"]

    @property
    def loss_fn(self) -> ca.Function:
        """Σ residual² at (x, p) (eq. 12 for the paper's goal)."""
        return self._built["loss_fn"]

    @property
    def residual_fn(self) -> ca.Function:
        return self._built["residual_fn"]

    @property
    def objective_fn(self) -> ca.Function:
        return self._built["objective_fn"]

    @property
    def end_fn(self) -> ca.Function:
        """(end pose (4, 4), twist (6), orientation error vee) at (x, p)."""
        return self._built["end_fn"]

    @graph_property
    def _tail(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the rows after the limits: distances, smooth end, goals (constant)."""
        s, m = self.spec, self.robot.dof
        lo, hi = [], []
        npts = self.point_times.size
        fn = self._distance[0]
        if n_dist := (fn.numel_out(0) if fn is not None else 0):
            c = rules.distance_bound(cast(CollisionSpec, self.task.collision).clearance)
            lo.append(np.full(npts * n_dist, c))
            hi.append(np.full(npts * n_dist, np.inf))
        if self.paths is not None:  # every path row: ≤ 0
            lo.append(np.full(npts * self.paths.n_rows, -np.inf))
            hi.append(np.zeros(npts * self.paths.n_rows))
        if s.formulation == "reach":
            n_end = len(rules.smooth_end_orders(s)) * m if self.task.end == "smooth" else 0
            lo.append(np.zeros(n_end))
            hi.append(np.zeros(n_end))
            for g in self.goals:
                _, glo, ghi, _ = transcription.goal_row_function(self.robot, g)
                lo.append(glo)
                hi.append(ghi)
        return (np.concatenate(lo or [np.zeros(0)]), np.concatenate(hi or [np.zeros(0)]))

    @property
    def path_row_span(self) -> tuple[int, int]:
        """(first row, count) of the path constraints' rows in g (with paths only)."""
        self.nlp  # noqa: B018 - built on first use, sets _path_span
        return self._path_span

    @graph_property
    def _distance(self) -> tuple[ca.Function | None, list]:
        """((q, obstacle numbers) → distance rows at one configuration, their labels)."""
        return transcription.distance_function(self.robot, self.task.collision, self.n_obstacle)

    def _build(self, free_time: bool = False) -> dict:
        spec, robot, task = self.spec, self.robot, self.task
        n, k, m = spec.order, spec.intervals, robot.dof
        opti = ca.Opti()
        w = opti.variable(self.n_x)
        p = opti.parameter(self.n_p)
        X0, GP, OP, PP, vias, T_p = self.layout.split(p)
        T = opti.variable() if free_time else T_p
        dt = T / k
        U = [w[i * m: (i + 1) * m].T for i in range(k)]  # rows (1, m)

        # knot states by eq. (5) and the exact in-interval maps for the constraint points
        X = transcription.knot_states(X0, U, n, dt)
        pts = transcription.point_blocks(X, U, n, rules.point_fractions(spec)[:-1], dt)
        npts = len(pts)
        pt = self.point_times

        rows, labels = transcription.limit_rows(robot, spec, pts, pt)
        Q, QD, QDD = (transcription.derivative(pts, r, n, m) for r in range(3))
        dist_fn, dist_labels = self._distance
        if dist_fn is not None:
            args = [Q] + ([OP] if self.n_obstacle else [ca.DM.zeros(0, 1)])
            rows.append(ca.vec(dist_fn.map(npts)(*args)))  # (rows, npts)
            labels += [(lab, -1, t) for t in pt for lab in dist_labels]
        if self.paths is not None:
            self._path_span = (sum(r.numel() for r in rows), self.paths.n_rows * npts)
            rows.append(transcription.path_rows(robot, self.paths, Q, QD, QDD, PP))
            labels += [(lab, -1, t) for t in pt for lab in self.paths.labels()]

        # the goals' states: the final one at T, the via-points' at their (parameter) times
        ends = [ca.vertcat(X[k], U[k - 1])] + [transcription.state_at(vias[j], X, U, n, dt)
                                          for j in range(vias.numel())]
        goal_rows, residual = transcription.goal_rows(robot, self.goals, ends, GP, U[k - 1])
        loss = ca.sumsqr(residual)  # eq. (12) for the paper's goal
        if spec.formulation == "reach":
            if task.end == "smooth":
                for r in rules.smooth_end_orders(spec):
                    rows.append(X[k][r, :].T)
                    labels += [(f"end derivative {r}", j, 1.0) for j in range(m)]
            for r, lab in goal_rows:
                rows.append(r)
                labels += lab
            objective = transcription.smoothness(spec, robot, X, U, dt)
        else:
            objective = loss

        g = ca.vertcat(*rows)
        if free_time:
            return {"nlp": {"x": ca.vertcat(w, T), "p": p, "f": T, "g": ca.vertcat(g, T)}}
        lbg, ubg = self.lbg, self.ubg
        opti.minimize(objective)
        opti.subject_to(opti.bounded(lbg, g, ubg))
        Tk, twk, rot_err = transcription.end_pose(robot, ends[0], GP[3:12], U[k - 1])
        return {"opti": opti, "nlp": {"x": opti.x, "p": opti.p, "f": opti.f, "g": g},
                "labels": labels, "residual": residual,
                "loss_fn": ca.Function("loss", [w, p], [loss]),
                "residual_fn": ca.Function("residual", [w, p], [residual]),
                "objective_fn": ca.Function("objective", [w, p], [objective]),
                "end_fn": ca.Function("end", [w, p], [Tk, twk, rot_err])}  # fmt: skip

    # ---- numeric helpers every engine shares --------------------------------------------------
    @graph_property
    def goal_loss(self) -> GoalLoss:
        """The goals' loss, numeric (no symbolic build)."""
        return GoalLoss(self.robot, self.goals, self.layout, self.spec.intervals)

    def loss(self, x: np.ndarray, p: np.ndarray) -> float:
        """Σ residual² of the goals at their times (eq. 12), numeric: :attr:`goal_loss`."""
        return self.goal_loss(x, p)
