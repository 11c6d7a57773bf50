"""Exact piecewise-polynomial joint trajectories of integrator chains (paper eqs. 14-15)."""

from __future__ import annotations

import bisect
import dataclasses
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .._util import evict_lru
from ..errors import InputError
from . import dense
from .integrator import as_finite_matrix, check_dt
from .lifted import horner, stepped
from .segments import Derivatives, SegmentedTrajectory, clip_times, splice_trajectories

__all__ = ["Trajectory"]

_MAP_CACHE_SIZE = 32
# (id(function), N) -> (function, mapped function). Holding the function keeps its id unique.
_MAP_CACHE: OrderedDict[tuple[int, int], tuple[ca.Function, ca.Function]] = OrderedDict()


def _mapped(function: ca.Function, count: int) -> ca.Function:
    """Return ``function.map(count)``, cached per (function, count)."""
    key = (id(function), count)
    hit = _MAP_CACHE.get(key)
    if hit is not None and hit[0] is function:
        _MAP_CACHE.move_to_end(key)
        return hit[1]
    mapped = function.map(count)
    _MAP_CACHE[key] = (function, mapped)
    evict_lru(_MAP_CACHE, _MAP_CACHE_SIZE)
    return mapped


def _readonly(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Trajectory(Derivatives):
    """Joint trajectory of an n-th order integrator chain with piecewise-constant control.

    On interval ``i`` (``t_i = i dt``, ``dt = duration / intervals``) every joint follows the
    degree-n polynomial obtained by integrating the constant control ``u_i = q^(n)`` n times from
    the knot state ``x_i`` (eqs. 14-15, Cauchy's repeated-integration formula):

        q^(d)(t_i + s) = sum_{j=d}^{n-1} s^(j-d)/(j-d)! x_i[j] + s^(n-d)/(n-d)! u_i.

    Attributes:
        duration: total time T [s], finite and > 0.
        start: initial state, shape (order, dof); row r is the r-th derivative of every joint.
        controls: control ``q^(order)`` per interval, shape (intervals, dof).
        robot: optional robot model whose ``symbolic["inverse_dynamics"]`` is used by
            :meth:`torques`; excluded from comparison and repr.

    Arrays are stored as read-only float copies. Two trajectories compare equal when their
    duration, start and controls are equal.
    """

    duration: float
    start: np.ndarray
    controls: np.ndarray
    robot: object | None = field(default=None, compare=False, repr=False)
    _knots: np.ndarray = field(init=False, repr=False, compare=False)
    _knot_times: np.ndarray = field(init=False, repr=False, compare=False)
    _knot_list: tuple = field(init=False, repr=False, compare=False)  # for bisect
    #: q, …, q^(n) at t = T, made on first use (the goal check and the nearest-turn test of
    #: a plan both read the end)
    _end: np.ndarray | None = field(init=False, default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        duration = check_dt(self.duration, "duration")
        start = as_finite_matrix(self.start, "start")
        controls = as_finite_matrix(self.controls, "controls")
        if start.shape[0] < 1 or start.shape[1] < 1:
            raise InputError(f"start must have shape (order >= 1, dof >= 1), got {start.shape}")
        if controls.shape[0] < 1 or controls.shape[1] != start.shape[1]:
            raise InputError(
                f"controls must have shape (intervals >= 1, dof={start.shape[1]}) to match "
                f"start, got {controls.shape}"
            )
        k = controls.shape[0]
        dt = duration / k
        times = np.arange(k + 1, dtype=float) * dt
        times[-1] = duration
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "start", _readonly(start))
        object.__setattr__(self, "controls", _readonly(controls))
        object.__setattr__(self, "_knots", _readonly(stepped(start, controls, dt)))
        object.__setattr__(self, "_knot_times", _readonly(times))
        object.__setattr__(self, "_knot_list", tuple(times.tolist()))
        object.__setattr__(self, "_end", None)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trajectory):
            return NotImplemented
        return (
            self.duration == other.duration
            and self.start.shape == other.start.shape
            and self.controls.shape == other.controls.shape
            and bool(np.array_equal(self.start, other.start))
            and bool(np.array_equal(self.controls, other.controls))
        )

    __hash__ = None  # type: ignore[assignment]

    # ----------------------------------------------------------------------------- properties

    @property
    def order(self) -> int:
        """Chain order n (the control is the n-th derivative of the joint position)."""
        return int(self.start.shape[0])

    @property
    def dof(self) -> int:
        """Number of joints m."""
        return int(self.start.shape[1])

    @property
    def intervals(self) -> int:
        """Number of control intervals k."""
        return int(self.controls.shape[0])

    @property
    def dt(self) -> float:
        """Interval length T/k [s]."""
        return self.duration / self.intervals

    @property
    def knot_times(self) -> np.ndarray:
        """Knot times ``t_i = i dt``, i = 0..k, shape (k+1,), last entry exactly T (read-only)."""
        return self._knot_times

    @property
    def knots(self) -> np.ndarray:
        """States at the knots, shape (k+1, order, dof) (eq. 5 stepped; read-only)."""
        return self._knots

    # ----------------------------------------------------------------------------- evaluation

    def _times(self, t: Any) -> np.ndarray:
        """Validate ``t`` and return it as a clipped 1-D float array."""
        return clip_times(t, self.duration)

    def sample(self, t: Any) -> np.ndarray:
        """All derivatives q, q', ..., q^(n) at the times ``t`` (eqs. 14-15), vectorised.

        Args:
            t: time [s], a scalar or 1-D array-like within [0, T]. A knot time ``t_i`` (i < k)
                belongs to interval i, ``t = T`` to the last interval; values outside [0, T] by
                at most ``1e-12 * max(1, T)`` are clipped.

        Returns:
            Array of shape (N, order+1, dof); ``[:, d, :]`` is the d-th derivative (``d = order``
            is the piecewise-constant control). N = 1 for a scalar ``t``.

        Raises:
            InputError: ``t`` is not real, not finite, has ndim > 1, or lies outside [0, T].
        """
        times = self._times(t)
        if times.size == 1:  # one time (a goal's, the end): the same Horner steps on one row
            return self._at(float(times[0]))[None]
        n, k = self.order, self.intervals
        idx = np.searchsorted(self._knot_times, times, side="right") - 1
        np.clip(idx, 0, k - 1, out=idx)
        s = (times - self._knot_times[idx])[:, None]
        # Derivative vector at the left knot: [x_i[0], ..., x_i[n-1], u_i], shape (N, n+1, dof).
        coef = np.concatenate((self._knots[idx], self.controls[idx][:, None, :]), axis=1)
        out = np.empty_like(coef)
        out[:, n, :] = coef[:, n, :]
        for d in range(n - 1, -1, -1):
            # Horner: q^(d) = c_d + s/1 (c_{d+1} + s/2 (c_{d+2} + ... + s/(n-d) c_n)).
            acc = coef[:, n, :]
            for p in range(n - d, 0, -1):
                acc = coef[:, d + p - 1, :] + acc * (s / p)
            out[:, d, :] = acc
        return out

    def state(self, t: float) -> np.ndarray:
        """The chain state at one time ``t`` [s]: (order, dof) rows q, q̇, …, q^(n-1) (eq. 9);
        the start state of a plan that goes on from ``t``. Bit for bit ``sample(t)[0, :order]``
        (the same Horner steps on one row)."""
        if np.ndim(t) != 0:
            raise InputError(f"t: expected one time [s], got shape {np.shape(t)}")
        return self._at(float(self._times(t)[0]))[: self.order]

    def _at(self, ts: float) -> np.ndarray:
        """q, …, q^(n) (n+1, dof) at one time ts within [0, T] (a new array): :meth:`sample`'s
        Horner steps on the rows of its interval (a knot time belongs to the interval it
        starts, :func:`.lifted.horner`); the end (ts = T) made once, then copied."""
        end = ts == self.duration
        if end and self._end is not None:
            return self._end.copy()
        i = min(max(bisect.bisect_right(self._knot_list, ts) - 1, 0), self.controls.shape[0] - 1)
        out = horner(self._knots[i], self.controls[i], ts - self._knot_list[i])
        if end:
            object.__setattr__(self, "_end", _readonly(out.copy()))
        return out

    def torques(self, t: Any) -> np.ndarray:
        """Joint torques from the bound robot's inverse dynamics at ``t``, shape (N, dof).

        Evaluates ``self.robot.symbolic["inverse_dynamics"]`` (a casadi Function
        ``(q, qd, qdd) -> tau`` on (dof, 1) columns) batched over all samples with ``.map(N)``.

        Raises:
            InputError: no robot is bound, or its inverse dynamics do not match ``dof``, or ``t``
                is invalid (see :meth:`sample`).
        """
        if self.robot is None:
            raise InputError("torques() needs a robot: bind one with with_robot(robot)")
        try:
            function = self.robot.symbolic["inverse_dynamics"]  # type: ignore[attr-defined]
        except (AttributeError, KeyError, TypeError) as exc:
            raise InputError(
                f"robot {type(self.robot).__name__} has no symbolic['inverse_dynamics'] function"
            ) from exc
        if not isinstance(function, ca.Function) or function.n_in() < 3:
            raise InputError(
                "robot.symbolic['inverse_dynamics'] must be a casadi.Function (q, qd, qdd) -> tau"
                f", got {function!r}"
            )
        m = self.dof
        for i in range(3):
            if function.size_in(i) != (m, 1):
                raise InputError(
                    f"robot inverse dynamics input {function.name_in(i)!r} has shape "
                    f"{function.size_in(i)}, expected ({m}, 1) for this {m}-joint trajectory"
                )
        values = self.sample(t)
        count = values.shape[0]
        if count == 0:
            return np.zeros((0, m))
        q = values[:, 0, :].T
        qd = values[:, 1, :].T
        qdd = values[:, 2, :].T if self.order >= 2 else np.zeros_like(q)
        tau = _mapped(function, count).call([q, qd, qdd])[0]
        return np.asarray(tau, dtype=float).reshape(m, count).T.copy()

    def dense_times(self, points_per_interval: int = 50, rate: float = 1000.0) -> np.ndarray:
        """Sorted unique sample times over [0, T] that include every knot time.

        Each interval is split uniformly into ``max(points_per_interval, ceil(dt * rate))``
        steps, so it holds at least ``points_per_interval`` points (not counting its right knot)
        and the spacing is at most ``1 / rate``.

        Args:
            points_per_interval: minimum number of points per interval, integer >= 1.
            rate: minimum sampling rate [Hz], finite and > 0.

        Raises:
            InputError: on bad arguments, or if more than 10 million points would be produced.
        """
        return dense.grid(self._knot_times, points_per_interval, rate)[1]

    def dense_samples(self, points_per_interval: int = 50, rate: float = 1000.0,
                      top: int | None = None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """(t, D): the times of :meth:`dense_times` and every derivative there as columns,
        D (order+1, dof, N) with ``D[d]`` = ``sample(t)[:, d, :].T`` (to round-off), by one
        matrix product (:func:`.dense.derivatives`); ``top``: the derivatives 0 … top alone
        (the same rows)."""
        steps, t = dense.grid(self._knot_times, points_per_interval, rate)
        if t.shape[0] != self.intervals * steps + 1:  # a degenerate grid (dt below round-off)
            rows = self.order + 1 if top is None else min(int(top), self.order) + 1
            return t, np.ascontiguousarray(self.sample(t)[:, :rows].transpose(1, 2, 0))
        return t, dense.derivatives(self._knots, self.controls, self.dt, steps, top)

    def with_robot(self, robot: object | None) -> Trajectory:
        """Return a copy of this trajectory bound to ``robot`` (used by :meth:`torques`)."""
        return dataclasses.replace(self, robot=robot)

    @property
    def segments(self) -> tuple[tuple[float, Trajectory]]:
        """One segment: ``((0.0, self),)`` (see :class:`SegmentedTrajectory`)."""
        return ((0.0, self),)

    def splice(self, t: float, other: Trajectory | SegmentedTrajectory) -> SegmentedTrajectory:
        """This trajectory until ``t`` [s] in (0, T), then ``other`` (its time 0 at ``t``).

        ``other.start`` must equal :meth:`state` at ``t`` (q … q^(n-1), 1e-9 relative), so the
        result is continuous up to q^(n-1); InputError names the derivative, joint and jump."""
        return splice_trajectories(self, t, other)
