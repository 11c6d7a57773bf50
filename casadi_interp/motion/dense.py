"""The dense grid of a trajectory (every knot, at least so many points per interval and a
spacing of at most 1/rate) and every derivative on it in one matrix product (eqs. 14-15)."""

from __future__ import annotations

import math
import numbers
from functools import lru_cache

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


#: (knot times' bytes, points per interval, rate) -> (steps, read-only times) of valid grids
_GRIDS: dict[tuple, tuple[int, np.ndarray]] = {}


def grid(knot_times: np.ndarray, points_per_interval: int,
         rate: float) -> tuple[int, np.ndarray]:  # fmt: skip
    """(steps per interval, the sorted unique times [s]) over [0, T] of the knots
    ``knot_times`` (k+1, uniform, the last exactly T): every interval split into the same
    steps, the knots exactly on the grid. A grid made once for the same knot times and
    arguments (a plain int and number: validated when first made) is copied from a cache."""
    key = None
    if type(points_per_interval) is int and type(rate) in (int, float):
        key = (knot_times.tobytes(), points_per_interval, rate)
        hit = _GRIDS.get(key)
        if hit is not None:
            return hit[0], hit[1].copy()
    steps, out = _grid(knot_times, points_per_interval, rate)
    if key is not None:
        if len(_GRIDS) >= 64:
            _GRIDS.clear()
        keep = out.copy()
        keep.setflags(write=False)
        _GRIDS[key] = (steps, keep)
    return steps, out


def _grid(knot_times: np.ndarray, points_per_interval: int,
          rate: float) -> tuple[int, np.ndarray]:  # fmt: skip
    """:func:`grid`, made."""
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


@lru_cache(maxsize=64)
def _powers(n: int, top: int, dt: float, steps: int) -> np.ndarray:
    """The fixed powers s_j^p / p! of :func:`derivatives` shifted per derivative, [p, d, j] for
    the derivatives d ≤ top, as (n+1, (top+1)·(steps+1)); cached per (n, top, dt, steps): the
    same plan layout (intervals, duration, grid) reuses them."""
    s = dt * np.arange(steps + 1, dtype=float) / steps  # the last one: s = dt, t = T
    powers = np.zeros((n + 1, n + 1, steps + 1))  # [p + d, d]: s^p / p!
    powers[0, 0] = 1.0
    for p in range(1, n + 1):
        powers[p, 0] = powers[p - 1, 0] * s / p
    for d in range(1, n + 1):
        powers[d:, d] = powers[: n + 1 - d, 0]
    out = np.ascontiguousarray(powers[:, : top + 1]).reshape(n + 1, -1)
    out.setflags(write=False)
    return out


def derivatives(knots: np.ndarray, controls: np.ndarray, dt: float, steps: int,
                top: int | None = None) -> np.ndarray:  # fmt: skip
    """Every derivative D (order+1, dof, k·steps+1) on the full grid of :func:`grid` (not
    a degenerate one) from the knot states (k+1, n, dof) and the controls (k, dof); ``top``:
    the derivatives 0 … top alone (top+1, dof, k·steps+1), bitwise the same rows.

    The grid puts the same offsets s_j = j dt / steps into every interval, so all
    derivatives at all samples are one product of the knot coefficients (dof·k, n+1) with the
    fixed powers s_j^p / p! shifted per derivative ((n+1), (top+1)·(steps+1)), instead of a
    Horner pass per sample."""
    k, n, m = controls.shape[0], knots.shape[1], controls.shape[1]
    top = n if top is None else min(int(top), n)
    powers = _powers(n, top, float(dt), int(steps))
    # [x_i[0], ..., x_i[n-1], u_i] per interval, as (dof, k, n+1)
    coef = np.empty((m, k, n + 1))
    coef[:, :, :n] = knots[:-1].transpose(2, 0, 1)
    coef[:, :, n] = controls.T
    vals = (coef.reshape(m * k, n + 1) @ powers).reshape(m, k, top + 1, steps + 1)
    out = np.empty((top + 1, m, k * steps + 1))
    body = out[:, :, :-1].reshape(top + 1, m, k, steps)  # a view: its last axis split
    assert np.may_share_memory(body, out)
    np.copyto(body, vals[:, :, :, :steps].transpose(2, 0, 1, 3))
    out[:, :, -1] = vals[:, -1, :, steps].T
    return out
