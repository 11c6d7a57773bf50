"""Static feasibility, before any solve: a start, or a goal at rest, whose torque the arm cannot
give within τ_max. No duration helps there, so it is a planning outcome ("cannot_hold")
decided in milliseconds rather than a search over durations.

With order n ≥ 3 the start state fixes q, q̇ and q̈ at t = 0, so τ(0) = RNEA(q0, q̇0, q̈0)
(eq. 11) is fixed too; with n ≤ 2 q̈(0) is a control (free), and nothing is decided. A
JointTarget with q̇* = 0 and ``end="smooth"`` (q̈(T) = 0, n ≥ 3) must be held by gravity alone:
τ(T) = G(q*)."""

from __future__ import annotations

import functools
import logging
from typing import Any

import numpy as np

from ..robot import rnea
from ..tolerances import LIMIT_ATOL, LIMIT_RTOL

log = logging.getLogger(__name__)

__all__ = ["cannot_hold_reason", "over_limit"]


def over_limit(robot: Any, tau: np.ndarray) -> list[int]:
    """Joints whose |τ| is beyond τ_max (with the dense check's slack), worst ratio first."""
    lim = robot.tau_max
    slack = lim + LIMIT_RTOL * lim + LIMIT_ATOL
    bad = [i for i in range(robot.dof) if np.isfinite(lim[i]) and abs(tau[i]) > slack[i]]
    return sorted(bad, key=lambda i: -abs(tau[i]) / lim[i])


def _unit(robot: Any, i: int) -> str:
    return "N·m" if robot.joints[i].kind == "revolute" else "N"


def _say(robot: Any, tau: np.ndarray, bad: list[int], where: str, extra: str) -> str:
    i = bad[0]
    u = _unit(robot, i)
    head = (f"joint {robot.joint_names[i]} needs {abs(tau[i]):.4g} {u} {where} against its"
            f" limit {robot.tau_max[i]:.4g} {u}; no duration helps")  # fmt: skip
    more = "".join(f"; joint {robot.joint_names[j]} needs {abs(tau[j]):.4g} {_unit(robot, j)}"
                   f" (limit {robot.tau_max[j]:.4g})" for j in bad[1:])  # fmt: skip
    return (f"{head}{more} ({extra}; a lighter payload, another {where.split()[-1]} or a"
            f" higher tau_max (robot.with_limits) would)")  # fmt: skip


def _start_torque(robot: Any, X0: np.ndarray) -> np.ndarray:
    """τ(0) = RNEA(q0, q̇0, q̈0) (read-only), remembered for the last 64 (robot, start) pairs:
    a batch or a benchmark plans many goals from one start."""
    X = np.ascontiguousarray(X0[:3], float)
    return _torque_at(robot, X.tobytes(), X.shape)


@functools.lru_cache(maxsize=64)
def _torque_at(robot: Any, state: bytes, shape: tuple[int, int]) -> np.ndarray:
    q, qd, qdd = np.frombuffer(state).reshape(shape)  # a Robot hashes by its fingerprint
    tau = rnea.inverse_dynamics(robot, q[None], qd[None], qdd[None])[0]
    tau.setflags(write=False)
    return tau


def cannot_hold_reason(robot: Any, X0: np.ndarray, target: Any, end: str = "free") -> str:
    """Why the start state ``X0`` (order, dof), or the goal ``target`` at rest, cannot be
    held within τ_max (see the module docstring); "" when nothing rules the plan out."""
    order = X0.shape[0]
    if order < 3:
        return ""
    tau = _start_torque(robot, X0)
    bad = over_limit(robot, tau)
    if bad:
        at_rest = not np.any(X0[1:3])
        extra = ("gravity at q0" if at_rest
                 else "τ = M(q0) q̈0 + C(q0, q̇0) q̇0 + G(q0) of the start state")  # fmt: skip
        return _say(robot, tau, bad, "at the start", extra)
    if getattr(target, "kind", "") != "joint" or target.qd is None or np.any(target.qd):
        return ""
    q = np.asarray(target.q, float)
    if q.shape != (robot.dof,):
        return ""  # the shape error is raised elsewhere, with the field named
    zero = np.zeros((1, robot.dof))
    tau = rnea.inverse_dynamics(robot, q[None], zero, zero)[0]
    bad = over_limit(robot, tau)
    if not bad:
        return ""
    if end != "smooth":  # q̈(T) is free: a plan may arrive, but the arm cannot stay there
        log.warning("the goal cannot be held at rest: joint %s needs %.4g against its limit"
                    " %.4g (gravity at q*); the arm will not stay there", robot.joint_names[bad[0]],
                    abs(tau[bad[0]]), robot.tau_max[bad[0]])  # fmt: skip
        return ""
    return _say(robot, tau, bad, "at the goal", "gravity at q* with the arm at rest")
