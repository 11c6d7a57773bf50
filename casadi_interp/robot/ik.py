"""Numerical inverse kinematics (numpy): damped least squares from many in-limit starts at once.

The planner's IK seeds and :meth:`Robot.ik <casadi_interp.robot.model.Robot.ik>` use it. A goal
is any object with ``kind`` ("full", "axis", "position" or "joint"), ``position`` (3,),
``orientation`` (3, 3), and for "axis" ``axis`` and ``tool_axis``; for "joint" ``q``."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .frames import link_frames_np

__all__ = ["PoseGoal", "flange_jacobian_np", "ik_solutions", "nearest_turn"]

#: a :class:`~casadi_interp.robot.model.Robot` (model.py imports this module)
Robot = Any

#: the damped least squares drops a start whose error did not fall by 10 % over this many
#: iterations, unless the error is below STALL_ERROR (converging slowly near a singular wrist)
STALL_EVERY = 10
STALL_ERROR = 1e-6
STALL_FACTOR = 0.9


@dataclass(frozen=True)
class PoseGoal:
    """A full flange pose: position [m] and rotation (3, 3), base frame."""

    position: np.ndarray
    orientation: np.ndarray
    kind: str = "full"


def ik_solutions(robot, target, rng=None, restarts: int = 64, iters: int = 150, q_ref=None):
    """Joint positions within limits whose flange pose matches ``target``, or None.

    Damped least squares from ``q_ref`` then random in-limit starts; the distinct solutions
    found, closest to ``q_ref`` first."""
    rng = np.random.default_rng(0) if rng is None else rng
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
    q_ref = np.zeros(robot.dof) if q_ref is None else np.clip(q_ref, lo, hi)
    if getattr(target, "kind", "") == "joint":
        q = np.asarray(target.q, float)
        ok = np.all(q >= robot.q_min - 1e-9) and np.all(q <= robot.q_max + 1e-9)
        return [q.copy()] if ok else []
    kind = target.kind
    Rt, pt = target.orientation, target.position
    rows = {"full": slice(0, 6), "axis": slice(0, 6), "position": slice(0, 3)}[kind]
    # an axis goal fixes 5 numbers: the rotation rows are its 2 components across the axis
    # (the rate about it is free); all 3 pin the roll, which a 5-joint arm cannot keep while
    # turning the axis (the least-squares step then stalls at ~1e-5)
    B = np.linalg.svd(np.atleast_2d(target.axis))[2][1:].T if kind == "axis" else None

    def errors(Re, pe):
        """(N, 6) task errors [Δp; rotation vector towards the goal] and (N,) residual norms."""
        e = np.zeros((Re.shape[0], 6))
        e[:, :3] = pt - pe
        if kind == "position":
            return e, np.linalg.norm(e[:, :3], axis=1)
        if kind == "axis":
            z = Re @ target.tool_axis
            e[:, 3:] = _cross(z, np.asarray(target.axis, float))
            return e, np.linalg.norm(e[:, :3], axis=1) + np.linalg.norm(z - target.axis, axis=1)
        M = Re @ Rt.T
        e[:, 3:] = -0.5 * np.stack([M[:, 2, 1] - M[:, 1, 2], M[:, 0, 2] - M[:, 2, 0],
                                    M[:, 1, 0] - M[:, 0, 1]], axis=1)  # fmt: skip
        far = np.trace(M, axis1=1, axis2=2) < -0.5  # far from the goal: any direction helps
        if far.any():
            e[far, 3:] -= 0.5 * rng.standard_normal((int(far.sum()), 3))
        return e, np.linalg.norm(e[:, :3], axis=1) + np.linalg.norm(Re - Rt, axis=(1, 2))

    found: list[tuple[float, np.ndarray]] = []
    Q = np.clip(np.array([q_ref + 1e-3] + [rng.uniform(lo, hi) for _ in range(restarts)]), lo, hi)
    active = np.ones(len(Q), bool)
    norm_then = np.full(len(Q), np.inf)  # each start's |e| STALL_EVERY iterations ago
    for it in range(iters):  # damped least squares, every start at once (numpy FK/Jacobian)
        Re, pe, J = flange_jacobian_np(robot, Q[active])
        e, _ = errors(Re, pe)
        e, J = e[:, rows], J[:, rows]
        if B is not None:  # [Δp; Bᵀ(z × a)] and [J_v; Bᵀ J_ω]
            e = np.concatenate([e[:, :3], e[:, 3:] @ B], axis=1)
            J = np.concatenate([J[:, :3], np.einsum("ik,nkj->nij", B.T, J[:, 3:])], axis=1)
        norm = np.linalg.norm(e, axis=1)
        done = norm < 1e-12
        if it and it % STALL_EVERY == 0:
            # a start whose error did not fall by 10 % over the last STALL_EVERY steps sits in a
            # local minimum or against a limit: it is dropped (on the UR5 half the starts
            # sat still from iteration ~40 to 150, two thirds of the IK's time)
            idx = np.flatnonzero(active)
            stalled = (norm > STALL_ERROR) & (norm > STALL_FACTOR * norm_then[idx])
            norm_then[idx] = norm
            if stalled.any():
                active[idx[stalled]] = False
                keep = ~stalled
                Re, pe, J, e, norm, done = (a[keep] for a in (Re, pe, J, e, norm, done))
        if done.all():
            break
        # damping that vanishes with the error: near a singular wrist (q5 ≈ 0 on the
        # IRB-120) a fixed 1e-4 floor made the last digits take hundreds of iterations
        lam = 1e-12 + 1e-2 * np.minimum(1.0, np.einsum("ni,ni->n", e, e))
        dq = _dls_step(J, e, lam)
        # a joint at a limit that the step pushes outwards is held there (its column out of
        # J, the step solved again): clipping it instead left the others a step they could
        # not finish, and the error fell ~6 % per iteration (Panda starts ran to 150)
        idx = np.flatnonzero(active)
        held = ((Q[idx] <= lo) & (dq < 0)) | ((Q[idx] >= hi) & (dq > 0))
        rows_held = held.any(axis=1)
        if rows_held.any():
            Jh = J[rows_held] * ~held[rows_held][:, None, :]
            dq[rows_held] = _dls_step(Jh, e[rows_held], lam[rows_held])
        step = np.max(np.abs(dq), axis=1)
        big = step > 0.5  # a trust region against the near-singular blow-up
        dq[big] *= (0.5 / step[big])[:, None]
        dq[done] = 0.0
        idx = np.flatnonzero(active)
        Q[idx] = np.clip(Q[idx] + dq, lo, hi)
        still = np.ones(len(idx), bool)
        still[done] = False
        active[idx] = still
    Re, pe, _ = flange_jacobian_np(robot, Q)
    _, err = errors(Re, pe)
    for q, er in zip(Q, err):
        if er < 1e-8:
            q = nearest_turn(robot, q, q_ref)
            if all(np.abs(q - f).max() > 1e-3 for _, f in found):
                found.append((float(np.linalg.norm(q - q_ref)), q))
    return [q for _, q in sorted(found, key=lambda e: e[0])]


def _dls_step(J, e, lam):
    """Damped least-squares steps Jᵀ(JJᵀ + λI)⁻¹e for N problems at once."""
    A = J @ np.transpose(J, (0, 2, 1)) + lam[:, None, None] * np.eye(J.shape[1])
    return np.einsum("nij,ni->nj", J, np.linalg.solve(A, e[..., None])[..., 0])


def flange_jacobian_np(robot, Q: np.ndarray):
    """Flange rotation (N, 3, 3), position (N, 3) and geometric Jacobian (N, 6, dof), rows
    [v; ω] in base axes, for N configurations at once (numpy; the columns from the link frames:
    revolute aᵢ × (p − oᵢ) over aᵢ, prismatic aᵢ over 0)."""
    R, p = link_frames_np(robot, Q)
    Re = R[:, -1] @ robot.tool[:3, :3]
    pe = p[:, -1] + R[:, -1] @ robot.tool[:3, 3]
    axes = np.einsum("nkij,kj->nki", R, np.array([j.axis for j in robot.joints]))
    J = np.zeros((len(Re), 6, robot.dof))
    rev = np.array([j.kind == "revolute" for j in robot.joints])
    lever = _cross(axes, pe[:, None, :] - p)
    J[:, :3, :] = np.transpose(np.where(rev[None, :, None], lever, axes), (0, 2, 1))
    J[:, 3:, :] = np.transpose(np.where(rev[None, :, None], axes, 0.0), (0, 2, 1))
    return Re, pe, J


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the last axis: np.cross's products and differences, bit for bit, without
    its axis moves (~50 µs a call, a quarter of the IK's Jacobian)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def nearest_turn(robot, q, q_ref):
    """Each revolute joint moved by whole turns towards ``q_ref`` where the limits allow: the
    same pose, and the shortest way there."""
    q = np.array(q, float)  # a copy
    q_ref = np.asarray(q_ref, float)
    # every joint at once, each by the same float operations as one at a time
    alt = q_ref + (q - q_ref + np.pi) % (2 * np.pi) - np.pi
    lim = robot.limits
    turn = _revolute_mask(robot) & (lim.q_min <= alt) & (alt <= lim.q_max)
    q[turn] = alt[turn]
    return q


def _revolute_mask(robot) -> np.ndarray:
    return np.array([j.kind == "revolute" for j in robot.joints], bool)
