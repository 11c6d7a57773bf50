"""The dense grid of a trajectory (every knot, at least so many points per interval and a
spacing of at most 1/rate) and every derivative on it in one matrix product (eqs. 14-15)."""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..errors import InputError
from .integrator import check_dt

MAX_DENSE_POINTS = 10_000_000


def steps_per_interval(dt: float, intervals: int, points_per_interval: int, rate: float) -> int:
    """max(points_per_interval, ceil(dt · rate)), the arguments validated and the grid's size
    bounded by :data:`MAX_DENSE_POINTS`."""
    if (
        isinstance(points_per_interval, bool)
        or not isinstance(points_per_interval, numbers.Integral)
        or points_per_interval < 1
    ):
        raise InputError(
            f"points_per_interval must be an integer >= 1, got {points_per_interval!r}"
        )
    rate = check_dt(rate, "rate")
    steps = max(int(points_per_interval), math.ceil(dt * rate))
    total = intervals * steps + 1
    if total > MAX_DENSE_POINTS:
        raise InputError(
            f"dense_times would produce {total} points (> {MAX_DENSE_POINTS}); lower "
            f"rate={rate!r} or points_per_interval={points_per_interval!r}"
        )
    return steps


def grid(knot_times: np.ndarray, points_per_interval: int,
         rate: float) -> tuple[int, np.ndarray]:  # fmt: skip
    """(steps per interval, the sorted unique times [s]) over [0, T] of the knots
    ``knot_times`` (k+1, uniform, the last exactly T): every interval split into the same
    steps, the knots exactly on the grid."""
    k = knot_times.size - 1
    duration = float(knot_times[-1])
    dt = duration / k
    steps = steps_per_interval(dt, k, points_per_interval, rate)
    frac = np.arange(steps, dtype=float) / steps
    out = np.empty(k * steps + 1)
    np.add(knot_times[:-1, None], dt * frac[None, :], out=out[:-1].reshape(k, steps))
    out[-1] = duration
    out[::steps] = knot_times  # knots exactly
    np.clip(out, 0.0, duration, out=out)
    if out.size > 1 and not bool(np.all(out[1:] > out[:-1])):  # dt near round-off
        out = np.unique(out)
    return steps, out


def derivatives(knots: np.ndarray, controls: np.ndarray, dt: float, steps: int) -> np.ndarray:
    """Every derivative D (order+1, dof, k·steps+1) on the full grid of :func:`grid` (not
    a degenerate one) from the knot states (k+1, n, dof) and the controls (k, dof).

    The grid puts the same offsets s_j = j dt / steps into every interval, so all
    derivatives at all samples are one product of the knot coefficients (dof·k, n+1) with the
    fixed powers s_j^p / p! shifted per derivative ((n+1), (n+1)·(steps+1)), instead of a
    Horner pass per sample."""
    k, n, m = controls.shape[0], knots.shape[1], controls.shape[1]
    s = dt * np.arange(steps + 1, dtype=float) / steps  # the last one: s = dt, t = T
    powers = np.zeros((n + 1, n + 1, steps + 1))  # [p + d, d]: s^p / p!
    powers[0, 0] = 1.0
    for p in range(1, n + 1):
        powers[p, 0] = powers[p - 1, 0] * s / p
    for d in range(1, n + 1):
        powers[d:, d] = powers[: n + 1 - d, 0]
    # [x_i[0], ..., x_i[n-1], u_i] per interval, as (dof, k, n+1)
    coef = np.concatenate((knots[:-1], controls[:, None, :]), axis=1)
    coef = coef.transpose(2, 0, 1).reshape(m * k, n + 1)
    vals = (coef @ powers.reshape(n + 1, -1)).reshape(m, k, n + 1, steps + 1)
    out = np.empty((n + 1, m, k * steps + 1))
    body = out[:, :, :-1].reshape(n + 1, m, k, steps)  # a view: its last axis split
    assert np.may_share_memory(body, out)
    np.copyto(body, vals[:, :, :, :steps].transpose(2, 0, 1, 3))
    out[:, :, -1] = vals[:, -1, :, steps].T
    return out
