"""The NLP's expressions in the controls: states at the knots, the constraint points and any
time (eqs. 5 and 9, exact Taylor maps), the row functions of goals and distances, and the
smoothness integral (the objective of "reach").

Every state along the plan is affine in U (eq. 9, X = ℳ X_0 + ℵ U; evaluated per interval with
the exact Taylor maps of `integrator.taylor_matrices`), so FK, Jacobian and RNEA are built on
per-point states and the chain rule through that map gives exact derivatives."""

from __future__ import annotations

from typing import Any, cast

import casadi as ca
import numpy as np

from ..motion.integrator import taylor_matrices
from ..robot.model import Robot
from ..task import path_rows as task_path_rows
from ..task.goal import GoalSpec
from ..task.path_rows import PathSpec
from ..task.task import CollisionSpec
from . import rules
from .spec import ProblemSpec


def knot_states(X0: Any, U: list, order: int, dt: Any) -> list:
    """The (n, m) states at the k+1 knots by eq. (5), from X0 and the (1, m) controls U."""
    A, B = taylor_matrices(order, dt)
    A, B = A[:order, :], B[:order]
    X = [X0]
    for u in U:
        X.append(ca.mtimes(A, X[-1]) + ca.mtimes(B, u))
    return X


def point_blocks(X: list, U: list, order: int, fractions: Any, dt: Any) -> list:
    """(n+1, m) derivative blocks at every constraint point, in time order: the points inside
    interval i at ``fractions`` [0, 1) of dt by the exact maps, then its end knot."""
    maps = [taylor_matrices(order, f * dt) for f in fractions]
    pts = []
    for i, u in enumerate(U):
        for E, F in maps:
            pts.append(ca.mtimes(E, X[i]) + ca.mtimes(F, u))
        pts.append(ca.vertcat(X[i + 1], u))
    return pts


def state_at(t: Any, X: list, U: list, order: int, dt: Any) -> Any:
    """(n+1, m) derivatives at a (symbolic) time t [s]: a time on a knot belongs to the
    interval before it (as :func:`casadi_interp.motion.integrator.time_maps`)."""
    n, k, m = order, len(U), U[0].size2()
    u = t / dt - 1e-12
    acc: Any = 0
    for i in range(k):
        E, F = taylor_matrices(n, t - i * dt)
        blk = ca.mtimes(E, X[i]) + ca.mtimes(F, U[i])
        if k == 1:
            return blk
        cond = u <= 1 if i == 0 else (u > k - 1 if i == k - 1 else
                                     ca.logic_and(u > i, u <= i + 1))  # fmt: skip
        acc = acc + ca.if_else(cond, blk, ca.MX.zeros(n + 1, m))
    return acc


def derivative(pts: list, r: int, order: int, dof: int) -> Any:
    """(m, npts): the r-th derivative at every constraint point (zero above the chain)."""
    if r > order:
        return ca.MX.zeros(dof, len(pts))
    return ca.horzcat(*[b[r, :].T for b in pts])


def limit_rows(robot: Robot, spec: ProblemSpec, pts: list,
               point_times: np.ndarray) -> tuple[list, list]:  # fmt: skip
    """(rows, labels) of the limits at every constraint point (eq. 13): each linear family's
    derivative, then the torque by the robot's CasADi RNEA, joint-major and scaled as
    :mod:`casadi_interp.nlp.rules` says."""
    n, m = spec.order, robot.dof
    rows: list = []
    labels: list = []
    for fam in rules.limit_families(robot.limits, spec):
        D = derivative(pts, cast(int, fam.order), n, m)
        rows += [D[int(j), :].T / fam.scale[j] for j in fam.joints]
        labels += [(fam.name, int(j), t) for j in fam.joints for t in point_times]
    Q, QD, QDD = (derivative(pts, r, n, m) for r in range(3))
    TAU = robot.symbolic["inverse_dynamics"].map(len(pts))(Q, QD, QDD)
    tf = rules.torque_family(robot.limits, spec)
    rows += [TAU[int(j), :].T / tf.scale[j] for j in tf.joints]
    labels += [("torque", int(j), t) for j in tf.joints for t in point_times]
    return rows, labels


def path_rows(robot: Robot, paths: PathSpec, Q: Any, QD: Any, QDD: Any, numbers: Any) -> Any:
    """The path constraints' rows (each ≤ 0) at every constraint point, point-major, from the
    (m, npts) derivatives and their point-major ``numbers``."""
    npts = Q.size2()
    fn = task_path_rows.row_function(robot, paths).map(npts)
    return ca.vec(fn(Q, QD, QDD, ca.reshape(numbers, paths.n_numbers, npts)))


def goal_residual_function(robot: Robot, goals: tuple[GoalSpec, ...],
                           n_numbers: int) -> ca.Function:  # fmt: skip
    """(QG (m, G), QDG (m, G), goal numbers) → the goals' residuals (:meth:`GoalSpec.residual`),
    stacked."""
    m, G = robot.dof, len(goals)
    QG, QDG = ca.SX.sym("qg", m, G), ca.SX.sym("qdg", m, G)
    GP = ca.SX.sym("gp", n_numbers)
    res, off = [], 0
    for j, g in enumerate(goals):
        res.append(g.residual(robot, QG[:, j], QDG[:, j], GP[off: off + g.n_params]))
        off += g.n_params
    return ca.Function("goal_residual", [QG, QDG, GP], [ca.vertcat(*res)])


def goal_rows(robot: Robot, goals: tuple[GoalSpec, ...], ends: list, numbers: Any,
              last_control: Any) -> tuple[list, Any]:  # fmt: skip
    """([(rows, labels)] per goal, the stacked residual (eq. 12 for the paper's goal)) from
    each goal's (n+1, m) state block in ``ends`` (the final goal's first) and the goals'
    ``numbers``; q̇ is the last control where the chain is first order."""
    out, resid, off = [], [], 0
    for j, g in enumerate(goals):
        fn, _, _, lab = goal_row_function(robot, g)
        qd = ends[j][1, :].T if ends[j].size1() > 2 else last_control.T
        r, res = fn(ends[j][0, :].T, qd, numbers[off: off + g.n_params])
        off += g.n_params
        resid.append(res)
        where = "target" if j == 0 else f"waypoint {j}"
        out.append((r, [(f"{where} {name}", i, 1.0 if j == 0 else -1.0) for name, i in lab]))
    return out, ca.vertcat(*resid)


def end_pose(robot: Robot, end: Any, rotation: Any, last_control: Any) -> tuple[Any, Any, Any]:
    """(pose (4, 4), twist (6), ½ vee(R*ᵀR − RᵀR*)) at the final (n+1, m) state ``end``;
    ``rotation``: R* row-major (9)."""
    q = end[0, :].T
    qd = end[1, :].T if end.size1() > 2 else last_control.T
    Tk, twk = robot.symbolic["fk_twist"](q, qd)
    Rt = ca.reshape(rotation, 3, 3).T
    Re = ca.mtimes(Rt.T, Tk[:3, :3])
    rot_err = 0.5 * ca.vertcat(Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1])
    return Tk, twk, rot_err


def goal_row_function(robot: Robot, goal: GoalSpec) -> tuple[ca.Function, Any, Any, list]:
    """(rows fn of (q, q̇, goal numbers) → (rows, residual), lo, hi, labels) of one goal."""
    m = robot.dof
    q, qd, gp = ca.SX.sym("q", m), ca.SX.sym("qd", m), ca.SX.sym("gp", goal.n_params)
    r, lo, hi, lab = goal.rows(robot, q, qd, gp)
    res = goal.residual(robot, q, qd, gp)
    return ca.Function("goal_rows", [q, qd, gp], [r, res]), lo, hi, lab


def distance_function(robot: Robot, collision: CollisionSpec | None,
                      n_obstacle: int) -> tuple[ca.Function | None, list]:  # fmt: skip
    """((q, obstacle numbers) → distance rows at one configuration, their labels); (None, [])
    without a workspace."""
    if collision is None:
        return None, []
    q = ca.SX.sym("q", robot.dof)
    op = ca.SX.sym("op", n_obstacle)
    d, labels = collision.rows(robot, q, op)
    return ca.Function("distance_rows", [q, op], [d]), labels


def smoothness(spec: ProblemSpec, robot: Robot, X: list, U: list, dt: Any) -> Any:
    """Σ_i ∫ over interval i of |q^(r)|² (exact by Gauss–Legendre with n+1 nodes), or of
    |τ/τ_max|² at the same nodes for "torque"."""
    n = spec.order
    nodes, weights = rules.quadrature(n + 1)
    total = 0
    blocks = []
    r = rules.smoothness_order(spec)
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
        scale = rules.torque_scale(robot.limits)
        wv = ca.DM(np.array([[wq for wq, _ in blocks]]))
        total = ca.sum2(wv * ca.sum1((tau / ca.DM(scale)) ** 2))
    return total * dt
