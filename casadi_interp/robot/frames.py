"""Numpy forward kinematics of every link body frame, vectorised over N configurations (the
model layer's own FK: the IK, the collision checker and the figures use it)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["as_configurations", "link_frames_np", "link_transforms_cols", "rotation_about"]

#: a :class:`~casadi_interp.robot.model.Robot` (model.py imports this module's users)
Robot = Any


def rotation_about(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rodrigues' formula R = I + sin θ [a]x + (1 − cos θ) [a]x² for a unit axis; (N, 3, 3)."""
    a = np.asarray(axis, float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    th = np.asarray(angle, float)[..., None, None]
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * (K @ K)


def as_configurations(robot: Robot, Q) -> np.ndarray:
    """``Q`` as a finite (N, dof) float array (a single configuration becomes N = 1)."""
    try:
        Q = np.asarray(Q, dtype=float)
    except (TypeError, ValueError) as e:
        raise InputError(f"Q: expected configurations of shape (N, {robot.dof})") from e
    if Q.ndim == 1:
        Q = Q[None]
    if Q.ndim != 2 or Q.shape[1] != robot.dof:
        raise InputError(f"Q: expected shape (N, {robot.dof}), got {Q.shape}")
    if not np.all(np.isfinite(Q)):
        n, i = np.argwhere(~np.isfinite(Q))[0]
        raise InputError(f"Q[{n}, {i}] ({robot.joint_names[i]!r}) is {Q[n, i]}: must be finite")
    return Q


_CHAINS: dict[str, tuple[tuple[bool, np.ndarray], ...]] = {}


def _chain(robot: Robot) -> tuple[tuple[bool, np.ndarray], ...]:
    """Per joint (revolute?, Cᵀ): with C = [Ro | Ro K | Ro K² | po] (revolute, Rodrigues)
    R_i = R_λ (C₀ + sin q C₁ + (1 − cos q) C₂), p_i = p_λ + R_λ C₃; with C = [Ro | po | Ro a]
    (prismatic) R_i = R_λ C₀, p_i = p_λ + R_λ (C₁ + q C₂): one product R_λ C per joint over
    all samples. Cached per robot fingerprint."""
    key = robot.fingerprint
    hit = _CHAINS.get(key)
    if hit is not None:
        return hit
    out = []
    for j in robot.joints:
        Ro, po, a = j.origin[:3, :3], j.origin[:3, 3], j.axis
        if j.kind == "revolute":
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            C = np.hstack([Ro, Ro @ K, Ro @ K @ K, po[:, None]])
        else:
            C = np.hstack([Ro, po[:, None], (Ro @ a)[:, None]])
        Ct = np.ascontiguousarray(C.T)
        Ct.setflags(write=False)
        out.append((j.kind == "revolute", Ct))
    if len(_CHAINS) >= 16:
        _CHAINS.clear()
    hit = _CHAINS[key] = tuple(out)
    return hit


def link_transforms_cols(robot: Robot, Q) -> np.ndarray:
    """The link body frames [R_i | p_i] of :func:`link_frames_np` coordinates first, one column
    per configuration: T (3, dof, 4, N) with T[x, i, :3, n] row x of R_i and T[x, i, 3, n]
    component x of p_i at ``Q[n]``. Per joint one product of the parent's rotations with the
    joint's constants (:func:`_chain`), then a Rodrigues sum over contiguous rows."""
    Q = as_configurations(robot, Q)
    N, m = Q.shape
    q = np.ascontiguousarray(Q.T)
    sin, cos1 = np.sin(q), np.cos(q)
    np.subtract(1.0, cos1, out=cos1)  # 1 − cos q
    T = np.empty((3, m, 4, N))
    tmp = np.empty((3, 3, N))
    R, p = robot.base[:3, :3], robot.base[:3, 3, None]  # the base: constant
    for i, (revolute, Ct) in enumerate(_chain(robot)):
        P = np.matmul(Ct, R) if R.ndim == 3 else (R @ Ct.T)[:, :, None]  # (3, 10 | 5, N | 1)
        Ri, pi = T[:, i, :3], T[:, i, 3]
        if revolute:
            np.multiply(P[:, 3:6], sin[i], out=Ri)
            Ri += P[:, 0:3]
            np.multiply(P[:, 6:9], cos1[i], out=tmp)
            Ri += tmp
            np.add(p, P[:, 9], out=pi)
        else:
            Ri[:] = P[:, 0:3]
            np.add(p, P[:, 3], out=pi)
            pi += P[:, 4] * q[i]
        R, p = Ri, pi
    return T


def link_frames_np(robot: Robot, Q) -> tuple[np.ndarray, np.ndarray]:
    """Base-frame rotation (N, dof, 3, 3) and origin (N, dof, 3) of every link body frame,
    the same chain as :func:`casadi_interp.symbolic.kinematics.link_frames`."""
    T = link_transforms_cols(robot, Q)
    return (np.ascontiguousarray(T[:, :, :3].transpose(3, 1, 0, 2)),
            np.ascontiguousarray(T[:, :, 3].transpose(2, 1, 0)))  # fmt: skip
