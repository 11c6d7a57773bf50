"""Several joints at once: the block-diagonal transition (eqs. 6-7), the lifted batch map of
the whole horizon (eqs. 9-11) and the knot states by stepping eq. (5)."""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from ..errors import InputError
from .integrator import (
    as_finite_matrix,
    check_dt,
    check_positive_int,
    checked_transition,
    transition_matrices,
)

__all__ = ["block_diagonal", "knot_states", "lifted_maps"]


def block_diagonal(order: int, dof: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Block-diagonal transition of ``dof`` joints, eqs. (6)-(7).

    The stacked state uses the paper ordering ``X = [x_joint1; x_joint2; ...]`` (each ``x_joint``
    is ``[q, q', ..., q^(n-1)]``) and ``U = [u_joint1; ...; u_jointm]``, so that
    ``X_{i+1} = AA X_i + BB U_i`` (eq. 5).

    Args:
        order: chain order n >= 1.
        dof: number of joints m >= 1.
        dt: interval length [s], finite and > 0.

    Returns:
        ``AA`` of shape (m*n, m*n) and ``BB`` of shape (m*n, m).

    Raises:
        InputError: on a non-integer or < 1 ``order``/``dof`` or a bad ``dt``.
    """
    n = check_positive_int(order, "order")
    m = check_positive_int(dof, "dof")
    a_mat, b_vec = transition_matrices(n, check_dt(dt))
    eye = np.eye(m)
    return np.kron(eye, a_mat), np.kron(eye, b_vec.reshape(n, 1))


def lifted_maps(order: int, dof: int, intervals: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Lifted (batch) dynamics ``[X_1; ...; X_k] = Mcal X_0 + Ncal [U_0; ...; U_{k-1}]``, eqs. 9-11.

    ``Mcal = [AA; AA^2; ...; AA^k]`` (eq. 10) and ``Ncal`` is lower block-triangular with block
    ``(i, j) = AA^(i-j) BB`` for ``j <= i`` (eq. 11), where ``AA, BB`` are from
    :func:`block_diagonal` (paper ordering).

    Args:
        order: chain order n >= 1.
        dof: number of joints m >= 1.
        intervals: number of control intervals k >= 1.
        dt: interval length [s], finite and > 0.

    Returns:
        ``Mcal`` of shape (k*m*n, m*n) and ``Ncal`` of shape (k*m*n, k*m).

    Raises:
        InputError: on bad ``order``, ``dof``, ``intervals`` or ``dt``.
    """
    n = check_positive_int(order, "order")
    m = check_positive_int(dof, "dof")
    k = check_positive_int(intervals, "intervals")
    aa, bb = block_diagonal(n, m, dt)
    size = m * n
    powers = [np.eye(size)]
    for _ in range(k):
        powers.append(aa @ powers[-1])
    m_cal = np.vstack(powers[1:])
    pb = [p @ bb for p in powers[:k]]  # AA^p BB, p = 0..k-1
    n_cal = np.zeros((k * size, k * m))
    for i in range(k):
        for j in range(i + 1):
            n_cal[i * size : (i + 1) * size, j * m : (j + 1) * m] = pb[i - j]
    return m_cal, n_cal


def knot_states(start: Any, controls: Any, dt: float) -> np.ndarray:
    """States at every knot ``t_i = i dt`` by stepping eq. (5), vectorised over joints.

    Args:
        start: initial state, shape (n, m); row r holds the r-th derivative of all m joints.
        controls: piecewise-constant controls ``u_i = q^(n)``, shape (k, m).
        dt: interval length [s], finite and > 0.

    Returns:
        Array of shape (k+1, n, m); entry ``[i]`` is the state at ``t_i`` (``[0]`` is ``start``).
        Equal to the lifted map of eqs. (9)-(11) rearranged.

    Raises:
        InputError: on non-2-D/non-finite inputs, mismatched joint counts, k = 0, or a bad ``dt``.
    """
    x0 = as_finite_matrix(start, "start")
    u = as_finite_matrix(controls, "controls")
    step = check_dt(dt)
    n, m = x0.shape
    if n < 1 or m < 1:
        raise InputError(f"start must have shape (order >= 1, dof >= 1), got {x0.shape}")
    if u.shape[0] < 1 or u.shape[1] != m:
        raise InputError(
            f"controls must have shape (intervals >= 1, dof={m}) to match start, got {u.shape}"
        )
    return stepped(x0, u, step)


def stepped(x0: np.ndarray, u: np.ndarray, dt: float) -> np.ndarray:
    """:func:`knot_states` of inputs it has validated: x0 (n, m) and u (k, m) finite float
    arrays, dt > 0 (a trajectory checks its own once)."""
    a_mat, b_vec = checked_transition(x0.shape[0], float(dt))
    bu = b_vec[None, :, None] * u[:, None, :]  # B u_i of every interval, (k, n, m)
    out = np.empty((u.shape[0] + 1, *x0.shape))
    out[0] = x0
    for i in range(u.shape[0]):
        np.add(a_mat @ out[i], bu[i], out=out[i + 1])
    return out


def horner(x: np.ndarray, u: np.ndarray, s: float) -> np.ndarray:
    """q, …, q^(n) (n+1, m) a time s into an interval from its knot state x (n, m) and control
    u (m,): derivative d takes n − d Horner steps q^(d) = x[d] + s/1 (x[d+1] + s/2 (… +
    s/(n−d) u)); step j of every row adds the same x[n−1−j] (times s/(n−d−j)), so the rows
    still running step together, each by the same multiplications and additions as
    Trajectory.sample's one at a time (bit for bit)."""
    n = x.shape[0]
    out = np.empty((n + 1, u.shape[0]))
    out[:] = u
    c = s / _horner_divisors(n)  # c[j, d] = s / (n − d − j) while row d runs
    for j in range(n):
        rows = out[: n - j]
        np.multiply(rows, c[j, : n - j, None], out=rows)
        np.add(x[n - 1 - j], rows, out=rows)
    return out


@functools.lru_cache(maxsize=16)
def _horner_divisors(n: int) -> np.ndarray:
    """(n, n) P[j, d] = n − d − j where derivative d's Horner step j runs (d < n − j), else 1
    (read-only)."""
    j, d = np.indices((n, n))
    out = np.where(d < n - j, n - d - j, 1).astype(float)
    out.setflags(write=False)
    return out
