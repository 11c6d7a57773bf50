"""The NLP, built once per problem structure (no solver here).

Decision variable: the controls U = [u_0; …; u_{k-1}] (k·m values, row-major (k, m)), the n-th
derivative of every joint held on each of k intervals (eq. 14). Parameters p: the start state
X_0 (n·m, row-major (n, m)), the target position (3), rotation (9, row-major), twist (6) and the
duration T (1), so one built problem serves every target, start state and duration.

Every state along the plan is affine in U (eq. 9, X = ℳ X_0 + ℵ U; evaluated per interval with
the exact Taylor maps of `integrator.taylor_matrices`), so FK, Jacobian and RNEA are built on
per-point states and the chain rule through that map gives exact derivatives.

    "reach" (default):  min  S(U) = Σ_i ∫ |q^(r)(t)|² dt      (r = 3, jerk, by default)
                        s.t. p(q_T) = p*,  ½ vee(R*ᵀR − RᵀR*) = 0,  tr(R*ᵀR) ≥ −½,
                             J(q_T) q̇_T = [v*; ω*]
    "paper":            min  L(U) = |[P*; V*] − Y_k|²                 (eq. 12; P with the
                                                                        paper's Euler angles)
    both, at every constraint point t_j (knots and `constraint_points` per interval):
        q_min ≤ q(t_j) ≤ q_max,  |q̇(t_j)| ≤ v_max,  |τ(q, q̇, q̈)(t_j)| ≤ τ_max   (eq. 13)
        (and |q̈| ≤ a_max, |q⃛| ≤ j_max where those limits are finite)

Built with CasADi's Opti (the user's interface); `nlp` exposes the same expressions for
`nlpsol`, which the planner calls directly because re-solving an Opti object re-runs its
bookkeeping on every call (`tests/test_planner.py` checks both give the same solution).
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Any, cast

import casadi as ca
import numpy as np

from .errors import InputError, SolverError
from .integrator import taylor_matrices
from .robot.model import Robot
from .target import JointTarget, Target, paper_euler

log = logging.getLogger(__name__)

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
    #: the task's structure (:class:`casadi_interp.task.TaskSpec`); None = the paper's goal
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


def _gauss_legendre(npts: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = np.polynomial.legendre.leggauss(npts)
    return 0.5 * (x + 1), 0.5 * w  # on [0, 1]


@dataclass(frozen=True)
class Rows:
    """One constraint block of the NLP: lo <= expr <= hi, one label (family, joint or
    component, time as a fraction of T) per row."""

    expr: Any
    lo: np.ndarray
    hi: np.ndarray
    labels: tuple

    @staticmethod
    def equal(expr, label: str) -> Rows:
        """expr = 0, labelled (label, component, T)."""
        n = expr.numel()
        return Rows(expr, np.zeros(n), np.zeros(n), tuple((label, j, 1.0) for j in range(n)))


def limit_rows(expr, lo: np.ndarray, hi: np.ndarray, label: str, times: np.ndarray) -> Rows:
    """One limit family (eq. 13) at every constraint point: rows of ``expr`` (m, points) per
    joint with a finite bound, lo[j] <= expr[j, :] <= hi[j]; joints with infinite limits drop."""
    joints = [j for j in range(expr.shape[0]) if np.isfinite(lo[j]) or np.isfinite(hi[j])]
    npts = times.size
    return Rows(ca.vertcat(*[expr[j, :].T for j in joints]) if joints else ca.MX(0, 1),
                np.concatenate([np.full(npts, lo[j]) for j in joints] or [np.zeros(0)]),
                np.concatenate([np.full(npts, hi[j]) for j in joints] or [np.zeros(0)]),
                tuple((label, j, t) for j in joints for t in times))  # fmt: skip


class Problem:
    """The built NLP for one robot and one :class:`ProblemSpec`."""

    def __init__(self, robot: Robot, spec: ProblemSpec):
        t0 = time.perf_counter()
        if spec.task is not None and not spec.task.classic:
            raise SolverError(
                "this task (a partial or joint goal, tolerances, a free twist, via-points,"
                ' end="smooth" or obstacles) is solved by the dense SQP only: use solver="auto"'
                ' or "sqp" (Ipopt on the Opti problem covers the paper\'s goal)'
            )
        self.robot, self.spec = robot, spec
        n, k, m = spec.order, spec.intervals, robot.dof
        self.n_x, self.n_p = k * m, n * m + 3 + 9 + 6 + 1
        opti = ca.Opti()
        w = opti.variable(self.n_x)
        p = opti.parameter(self.n_p)
        self.opti = opti
        X0 = ca.reshape(p[: n * m], m, n).T  # (n, m), row r = r-th derivative
        o = n * m
        p_t, R_t = p[o : o + 3], ca.reshape(p[o + 3 : o + 12], 3, 3).T
        tw_t, T = p[o + 12 : o + 18], p[o + 18]
        dt = T / k
        U = [w[i * m : (i + 1) * m].T for i in range(k)]  # rows (1, m)

        # knot states by eq. (5) and the exact in-interval maps for the constraint points
        A, B = taylor_matrices(n, dt)
        A, B = A[:n, :], B[:n]
        X = [X0]
        for i in range(k):
            X.append(ca.mtimes(A, X[i]) + ca.mtimes(B, U[i]))
        fracs = [(j + 1) / (spec.constraint_points + 1) for j in range(spec.constraint_points)]
        maps = [taylor_matrices(n, f * dt) for f in fracs]
        pts = []  # (n+1, m) derivative blocks at every constraint point, in time order
        times: list[float] = []  # as fractions of T
        for i in range(k):
            for f, (E, F) in zip(fracs, maps):
                pts.append(ca.mtimes(E, X[i]) + ca.mtimes(F, U[i]))
                times.append((i + f) / k)
            nxt = ca.vertcat(X[i + 1], U[i])
            pts.append(nxt)
            times.append((i + 1) / k)
        self.point_times = np.array(times)
        npts = len(pts)

        def deriv(r):  # (m, npts): r-th derivative at all constraint points
            if r > n:
                return ca.MX.zeros(m, npts)
            return ca.horzcat(*[b[r, :].T for b in pts])

        Q, QD = deriv(0), deriv(1)
        QDD = deriv(2)
        lim = robot.limits
        mg = cast(float, spec.margin)  # a float after ProblemSpec.__post_init__
        half = 0.5 * (lim.q_max - lim.q_min)
        shrink = np.where(np.isfinite(half), mg * 0.1 * half, 0.0)
        one = np.ones(m) * (1 - mg)
        pt = self.point_times
        blocks = [limit_rows(Q, lim.q_min + shrink, lim.q_max - shrink, "position", pt),
                  limit_rows(QD / lim.v_max, -one, one, "velocity", pt)]  # fmt: skip
        a_max = cast(np.ndarray, lim.a_max)  # arrays after Limits.__post_init__
        j_max = cast(np.ndarray, lim.j_max)
        if np.any(np.isfinite(a_max)):
            blocks.append(limit_rows(QDD / a_max, -one, one, "acceleration", pt))
        if np.any(np.isfinite(j_max)) and n >= 3:
            blocks.append(limit_rows(deriv(3) / j_max, -one, one, "jerk", pt))
        rnea = robot.symbolic["inverse_dynamics"].map(npts)
        TAU = rnea(Q, QD, QDD)
        if np.any(np.isfinite(lim.tau_max)):
            blocks.append(limit_rows(TAU / lim.tau_max, -one, one, "torque", pt))

        # end pose and twist (eq. 8)
        qT, qdT = X[k][0, :].T, (X[k][1, :].T if n >= 2 else U[k - 1].T)
        Tk, twk = robot.symbolic["fk_twist"](qT, qdT)
        Rk, pk = Tk[:3, :3], Tk[:3, 3]
        ang_k = ca.vertcat(*paper_euler(Rk, ca.atan2, ca.sqrt))
        ang_t = ca.vertcat(*paper_euler(R_t, ca.atan2, ca.sqrt))
        resid = ca.vertcat(pk - p_t, ang_k - ang_t, twk - tw_t)
        loss = ca.sumsqr(resid)  # eq. (12)
        Re = ca.mtimes(R_t.T, Rk)
        rot_err = 0.5 * ca.vertcat(Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1])
        if spec.formulation == "reach":
            for expr, label in ((pk - p_t, "target position"), (rot_err, "target orientation"),
                                (twk - tw_t, "target twist")):  # fmt: skip
                blocks.append(Rows.equal(expr, label))
            blocks.append(Rows(ca.trace(Re), np.array([-0.5]), np.array([np.inf]),
                               (("target orientation branch", 0, 1.0),)))  # fmt: skip
            objective = self._smoothness(spec, X, U, dt, robot)
        else:
            objective = loss

        g = ca.vertcat(*[b.expr for b in blocks])
        self.lbg = np.concatenate([b.lo for b in blocks])
        self.ubg = np.concatenate([b.hi for b in blocks])
        opti.minimize(objective)
        opti.subject_to(opti.bounded(self.lbg, g, self.ubg))
        self.constraint_names = [lab for b in blocks for lab in b.labels]
        self.nlp = {"x": opti.x, "p": opti.p, "f": opti.f, "g": g}
        self.residual = resid
        # helpers on (x, p): the paper's loss, end pose/twist, orientation error
        self.loss_fn = ca.Function("loss", [w, p], [loss])
        self.residual_fn = ca.Function("residual", [w, p], [resid])
        self.end_fn = ca.Function("end", [w, p], [Tk, twk, rot_err])
        self.objective_fn = ca.Function("objective", [w, p], [objective])
        self.build_time = time.perf_counter() - t0
        log.debug("built %s problem in %.3f s", spec, self.build_time)

    @staticmethod
    def _smoothness(spec, X, U, dt, robot):
        """Σ_i ∫ over interval i of |q^(r)|² (exact by Gauss–Legendre with n+1 nodes), or of
        |τ|² at the same nodes for "torque"."""
        n = spec.order
        r = {"jerk": min(3, n), "jounce": n, "acceleration": min(2, n)}.get(spec.smoothness, n)
        nodes, weights = _gauss_legendre(n + 1)
        total = 0
        blocks = []
        for i in range(len(U)):
            for s, wq in zip(nodes, weights):
                E, F = taylor_matrices(n, s * dt)
                d = ca.mtimes(E, X[i]) + ca.mtimes(F, U[i])
                if spec.smoothness == "torque":
                    blocks.append((wq, d))
                else:
                    total = total + wq * ca.sumsqr(d[r, :])
        if spec.smoothness == "torque":
            m = robot.dof
            rnea = robot.symbolic["inverse_dynamics"].map(len(blocks))
            z = ca.MX.zeros(1, m)

            def row(d, j):
                return d[j, :] if j <= n else z

            tau = rnea(*[ca.horzcat(*[row(d, j).T for _, d in blocks]) for j in range(3)])
            scale = np.where(np.isfinite(robot.tau_max), robot.tau_max, 1.0)
            wv = ca.DM(np.array([[wq for wq, _ in blocks]]))
            total = ca.sum2(wv * ca.sum1((tau / ca.DM(scale)) ** 2))
        return total * dt

    # ---- numeric side ----------------------------------------------------------------------
    def unpack(self, p: np.ndarray):
        """(X0 (n, m), the goal's numbers in :mod:`casadi_interp.goal`'s layout, no via times,
        T) from p: what the dense SQP reads when it runs on this problem."""
        n, m = self.spec.order, self.robot.dof
        o = n * m
        gp = np.zeros(29 + 2 * m)
        gp[:18] = p[o: o + 18]
        gp[18:21] = (0.0, 0.0, 1.0)
        gp[21:24], gp[24:27] = (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0)
        return p[:o].reshape(n, m), gp, np.zeros(0), float(p[-1])

    def parameters(self, start: np.ndarray, target: Target | JointTarget, duration: float,
                   via: tuple = ()) -> np.ndarray:  # fmt: skip
        """The parameter vector p for one (start, target, duration); no via-points here."""
        if via:
            raise SolverError("via-points are solved by the dense SQP (solver 'auto'/'sqp')")
        if not isinstance(target, Target) or target.orientation is None:
            raise SolverError("a partial or joint goal is solved by the task problem (dense SQP)")
        return np.concatenate(
            [
                np.asarray(start, float).ravel(),
                target.position,
                target.orientation.ravel(),
                target.twist,
                [float(duration)],
            ]  # fmt: skip
        )


def gn_hessian(problem) -> ca.Function:
    """Gauss–Newton Hessian of the Lagrangian: constraint curvature dropped; for the paper's
    least-squares loss (eq. 12) 2 JᵣᵀJᵣ (+1e-8 I, as JᵣᵀJᵣ has rank 12 of k·m), for the
    smoothness objectives their (constant) Hessian."""
    x, p, f = problem.nlp["x"], problem.nlp["p"], problem.nlp["f"]
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", problem.lbg.size)
    if problem.spec.formulation == "paper":
        Jr = ca.jacobian(problem.residual, x)
        H = 2 * ca.mtimes(Jr.T, Jr) + 1e-8 * ca.DM.eye(problem.n_x)
    else:
        H = ca.hessian(f, x)[0]
    return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [lam_f * H],
                       ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])  # fmt: skip
