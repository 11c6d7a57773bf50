"""The redundancy-resolved end state: on an arm with more joints than a full pose fixes, the
(q_T, q̇_T) on the goal's manifold that minimises the steered guess's smoothness.

Stage 1 (eq. 12) ends anywhere on the self-motion manifold of the goal, and the reach SQP
then has to travel along it to the optimum: on the Panda 4–85 iterations with steps cut to
α ≈ 1/32, each leaving the curved manifold. The steered guess is the exact optimum of the
smoothness for its end state (:func:`~.seed.steer_controls`, the reach objective's own
quadratic), so the reach's optimum — where no limit is active — is the steer to the end
state E = (q_T, q̇_T) that minimises that optimum's cost, a quadratic in E per joint:

    F(E) = ½ Σ_j (e_j − e_free_j)ᵀ M (e_j − e_free_j),    e_j = (q_T,j, q̇_T,j),

with e_free the free response's end and M = (C H⁻¹ Cᵀ)⁻¹ (H the objective's Hessian in one
joint's controls, C their map to the end's (q, q̇); the end's q̈, q⃛ are free). Minimised
subject to the goal's own rows (pose and twist) and the position and velocity limits — 2m
variables, 12 equality rows — by Ipopt (exact Hessian), from stage 1's end. From that end state the
reach took 91 iterations on 40 witnessed Panda targets where it took 811 from stage 1's
(benchmarks' witnessed targets, seed 0; a local optimum each, not always the same one).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any

import casadi as ca
import numpy as np

from .._util import evict_lru
from ..motion.integrator import time_maps
from ..nlp.spec import ProblemSpec
from ..robot.model import Robot
from ..solvers.linear_rows import quadratic_objective
from ..task.goal import GoalSpec, goal_params
from ..task.target import Target

#: the goal's pose and twist to this (the reach's own target tolerance is far coarser)
GOAL_TOL = 1e-9
#: within this of a bound, Ipopt's answer is at it (its bound_relax_factor is 1e-8)
BOUND_TOL = 1e-7
#: Ipopt's iteration cap (it took 5–30 on witnessed Panda targets)
MAX_ITER = 100

_SOLVERS: OrderedDict = OrderedDict()
_LOCK = threading.Lock()
#: Ipopt's options: quiet, tight (the goal to GOAL_TOL), capped
IPOPT: dict[str, Any] = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                         "ipopt.tol": 1e-12, "ipopt.constr_viol_tol": 1e-12,
                         "ipopt.max_iter": MAX_ITER}


def applies(robot: Robot, spec: ProblemSpec, target, via) -> bool:
    """Whether the end state is redundant and this module's optimum is the reach's: more
    joints than 6, an exact full pose and twist, no via-points, no path rows, a quadratic
    smoothness (not torque)."""
    task = spec.task
    return (robot.dof > 6 and isinstance(target, Target) and target.is_full and not via
            and spec.smoothness != "torque" and spec.order >= 2
            and (task is None or task.paths is None))  # fmt: skip


def prepare(robot: Robot) -> None:
    """Build this thread's solver for ``robot`` now if its end state can be redundant
    (~35 ms for the Panda; ``Planner.prepare`` calls it)."""
    if robot.dof > 6:
        _solver(robot)


def end_quadratic(spec: ProblemSpec, X0: np.ndarray, T: float) -> tuple[np.ndarray, np.ndarray]:
    """(e_free (2, m), M (2, 2)) of F above for the start X0 (order, m) and duration T."""
    n, k = spec.order, spec.intervals
    dt = T / k
    ox, Gq, W = quadratic_objective(spec, X0, dt)
    H = 2.0 * Gq.T @ (W[:, None] * Gq)
    g = 2.0 * Gq.T @ (W[:, None] * ox)
    gCx, gCu = time_maps(n, k, dt, [T])
    C, Cx = gCu[:2, 0], gCx[:2, 0]
    e_free = C @ np.linalg.solve(H, -g) + Cx @ X0
    return e_free, np.linalg.inv(C @ np.linalg.solve(H, C.T))


def _solver(robot: Robot) -> tuple[ca.Function, np.ndarray, np.ndarray]:
    """(Ipopt on min F(z) s.t. the goal's own rows (:meth:`GoalSpec.rows
    <casadi_interp.task.goal.GoalSpec.rows>` of an exact full pose and twist: position,
    orientation, twist and the orientation-branch row), z = [q; q̇] within bounds; the rows'
    lower and upper bounds), per robot and thread (an nlpsol's memory is its own):
    p = [the goal's numbers (:func:`~casadi_interp.task.goal.goal_params`), e_free (2m, by
    row), vec(M) (4)]. Ipopt, not the dense SQP: its ℓ1-merit line search crawls along the
    curved manifold here as the reach does (20 of 40 Panda cases ran to 40 iterations, ~3 ms
    each); Ipopt's filter took 4–10 ms to converge on each."""
    key = (robot.fingerprint, threading.get_ident())
    with _LOCK:
        hit = _SOLVERS.get(key)
        if hit is not None:
            _SOLVERS.move_to_end(key)
            return hit
    m = robot.dof
    goal = GoalSpec("full", m)
    z, p = ca.SX.sym("z", 2 * m), ca.SX.sym("p", goal.n_params + 2 * m + 4)
    q, qd = z[:m], z[m:]
    rows, lo, hi, _ = goal.rows(robot, q, qd, p[:goal.n_params])
    a, b, M = p[goal.n_params:goal.n_params + m], p[goal.n_params + m:-4], p[-4:]
    dq, dv = q - a, qd - b
    F = 0.5 * ca.sum1(M[0] * dq * dq + (M[1] + M[2]) * dq * dv + M[3] * dv * dv)
    S = ca.nlpsol("redundancy_end", "ipopt", {"x": z, "p": p, "f": F, "g": rows}, IPOPT)
    with _LOCK:
        _SOLVERS[key] = (S, lo, hi)
        evict_lru(_SOLVERS, 16)
    return S, lo, hi


def optimal_end(robot: Robot, spec: ProblemSpec, X0: np.ndarray, T: float, target, via,
                end: np.ndarray) -> np.ndarray | None:  # fmt: skip
    """The end state (order, m) minimising F on the goal's manifold within the position and
    velocity limits, from stage 1's ``end`` (order, m); None where it does not apply
    (:func:`applies`) or Ipopt does not converge to a point that meets the goal to
    :data:`GOAL_TOL` strictly inside the limits."""
    if not applies(robot, spec, target, via):
        return None
    m, R = robot.dof, target.orientation
    S, glo, ghi = _solver(robot)
    try:
        e_free, M = end_quadratic(spec, X0, T)
    except np.linalg.LinAlgError:  # a smoothness that leaves a control free: no such F
        return None
    p = np.r_[goal_params(target, m), e_free.ravel(), M.T.ravel()]
    lim = robot.limits
    zlo, zhi = np.r_[lim.q_min, -lim.v_max], np.r_[lim.q_max, lim.v_max]
    z0 = np.clip(np.r_[end[0], end[1]], zlo, zhi)
    try:
        sol = S(x0=z0, p=p, lbx=zlo, ubx=zhi, lbg=glo, ubg=ghi)
    except RuntimeError:  # Ipopt's own failure: the stage-1 guess stands
        return None
    if not S.stats().get("success", False):
        return None
    z = np.asarray(sol["x"]).ravel()
    if np.any(z < zlo + BOUND_TOL) or np.any(z > zhi - BOUND_TOL):
        # a limit binds: the reach's optimum has other rows active there, and from this end it
        # settled in worse optima (Panda, 100 targets: objectives +4.4 % in sum), so stage 1's
        # guess stays the only one
        return None
    # the goal met, judged by the robot's own FK and twist
    q, qd = z[:m], z[m:]
    pose = robot.fk(q)
    err = np.r_[pose[:3, 3] - target.position, (pose[:3, :3] - R).ravel(),
                robot.twist(q, qd) - target.twist]  # fmt: skip
    if np.abs(err).max() > GOAL_TOL:
        return None
    out = np.zeros_like(end)
    out[0], out[1] = q, qd
    return out
