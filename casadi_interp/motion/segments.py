"""Spliced trajectories: one exact piecewise polynomial per segment, joined at re-plan times."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import InputError

__all__ = ["SegmentedTrajectory", "splice_trajectories"]

#: relative tolerance on the state jump at a splice time
SPLICE_RTOL = 1e-9
_DERIVATIVES = ("position q", "velocity q̇", "acceleration q̈", "jerk q⃛")


def _window(traj) -> tuple[tuple[float, Any], ...]:
    """``traj`` as segments: its own, or a single (0, traj)."""
    return traj.segments if isinstance(traj, SegmentedTrajectory) else ((0.0, traj),)


def splice_trajectories(first, t: float, other) -> SegmentedTrajectory:
    """``first`` until ``t`` [s], then ``other`` (its time 0 at ``t``); checked continuous up to
    q^(n-1): ``other``'s start must equal ``first.state(t)`` to ``SPLICE_RTOL``."""
    try:
        t = float(t)
    except (TypeError, ValueError) as e:
        raise InputError(f"splice time: expected a number [s], got {t!r}") from e
    T = float(first.duration)
    if not (np.isfinite(t) and 0.0 < t < T):
        raise InputError(f"splice time: t = {t!r} s is outside (0, {T!r}) (the duration of the"
                         " trajectory it cuts)")  # fmt: skip
    if other.order != first.order or other.dof != first.dof:
        raise InputError(
            f"splice: the new trajectory has order {other.order} and {other.dof} joints, the"
            f" old one order {first.order} and {first.dof} joints; they must match"
        )
    here = first.state(t)
    there = np.asarray(other.state(0.0))
    scale = np.maximum(1.0, np.abs(here))
    jump = np.abs(there - here)
    bad = jump > SPLICE_RTOL * scale
    if bad.any():
        d, j = (int(x) for x in np.argwhere(bad)[0])
        name = _DERIVATIVES[d] if d < len(_DERIVATIVES) else f"derivative q^({d})"
        raise InputError(
            f"splice at t = {t:g} s: {name} of joint {j + 1} jumps by"
            f" {there[d, j] - here[d, j]:.3g}"
            f" (old {here[d, j]:.17g}, new start {there[d, j]:.17g}; tolerance"
            f" {SPLICE_RTOL:g} relative): plan the new segment from start = old.state({t:g})"
        )
    kept = [(t0, s) for t0, s in _window(first) if t0 < t]
    added = [(t + t0, s) for t0, s in _window(other)]
    robot = first.robot if first.robot is not None else other.robot
    return SegmentedTrajectory(tuple(kept + added), robot=robot)


def clip_times(t: Any, duration: float) -> np.ndarray:
    """``t`` (a real scalar or 1-D array) as a 1-D float array within [0, duration], round-off
    beyond the ends (1e-12 relative) clipped; InputError otherwise."""
    if type(t) is float and 0.0 <= t <= duration:  # one time within: nothing to check
        return np.array([t])
    try:
        raw = np.asarray(t)
    except Exception as exc:  # pragma: no cover - exotic array-likes
        raise InputError(f"t must be a real scalar or 1-D array, got {t!r}") from exc
    if raw.dtype == object or raw.dtype.kind not in "biuf":
        raise InputError(f"t must be a real scalar or 1-D array, got dtype {raw.dtype}")
    if raw.ndim > 1:
        raise InputError(f"t must be a scalar or 1-D array, got shape {raw.shape}")
    times = np.array(raw, dtype=float, ndmin=1)
    T = duration
    tol = 1e-12 * max(1.0, T)
    bad = ~np.isfinite(times) | (times < -tol) | (times > T + tol)
    if bad.any():
        idx = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"t must be finite and within [0, {T!r}] (duration, tolerance {tol:.3g}), "
            f"got {times[idx]!r} at index {idx}"
        )
    return np.clip(times, 0.0, T, out=times)



class Derivatives:
    """q, q̇, q̈, q⃛ at times ``t`` as (N, dof) views of ``sample`` (shared by both kinds of
    trajectory; zero above the chain order)."""

    @property
    def order(self) -> int:  # pragma: no cover - provided by the subclass
        raise NotImplementedError

    @property
    def dof(self) -> int:  # pragma: no cover - provided by the subclass
        raise NotImplementedError

    def sample(self, t: Any) -> np.ndarray:  # pragma: no cover - provided by the subclass
        raise NotImplementedError

    def state(self, t: float) -> np.ndarray:
        """The chain state at one time ``t`` [s]: (order, dof) rows q, q̇, …, q^(n-1) (eq. 9);
        the start state of a plan that goes on from ``t``."""
        if np.ndim(t) != 0:
            raise InputError(f"t: expected one time [s], got shape {np.shape(t)}")
        return self.sample(t)[0, : self.order].copy()

    def dense_samples(self, points_per_interval: int = 50, rate: float = 1000.0,
                      top: int | None = None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """(t, D): the times of ``dense_times(points_per_interval, rate)`` and every derivative
        there as columns, D of shape (order+1, dof, N) (``D[d]`` = ``sample(t)[:, d, :].T``);
        ``top``: the derivatives 0 … top alone."""
        t = self.dense_times(points_per_interval, rate)  # type: ignore[attr-defined]
        S = self.sample(t)
        rows = S.shape[1] if top is None else min(int(top) + 1, S.shape[1])
        return t, np.ascontiguousarray(S[:, :rows].transpose(1, 2, 0))

    def _derivative(self, t: Any, d: int) -> np.ndarray:
        values = self.sample(t)
        return values[:, d, :] if d <= self.order else np.zeros((values.shape[0], self.dof))

    def position(self, t: Any) -> np.ndarray:
        """Joint positions q at ``t``, shape (N, dof). See ``sample``."""
        return self._derivative(t, 0)

    def velocity(self, t: Any) -> np.ndarray:
        """Joint velocities q̇ at ``t``, shape (N, dof)."""
        return self._derivative(t, 1)

    def acceleration(self, t: Any) -> np.ndarray:
        """Joint accelerations q̈ at ``t``, shape (N, dof); zero for order-1 chains."""
        return self._derivative(t, 2)

    def jerk(self, t: Any) -> np.ndarray:
        """Joint jerks q⃛ at ``t``, shape (N, dof); zero for chains of order < 3."""
        return self._derivative(t, 3)


class SegmentedTrajectory(Derivatives):
    """A trajectory made of segments ``(t0_i, traj_i)``: on [t0_i, t0_{i+1}) it is
    ``traj_i(t - t0_i)``, the last one until ``t0_last + traj_last.duration``. A time shared by
    two segments belongs to the later one (as a knot belongs to the interval it starts), so
    q … q^(n-1) are continuous there and only the control q^(n) may jump.

    The same evaluation API as :class:`~casadi_interp.motion.trajectory.Trajectory` (``sample``,
    ``state``, ``position`` … ``torques``, ``dense_times``, ``knot_times``, ``knots``); per-interval
    data (``controls``, ``intervals``, ``dt``) live on the segments and refuse here."""

    def __init__(self, segments, robot: object | None = None):
        segs = tuple((float(t0), s) for t0, s in segments)
        if not segs or segs[0][0] != 0.0:
            raise InputError("segments: need at least one, the first starting at t0 = 0")
        for (a, sa), (b, _) in zip(segs, segs[1:]):
            if not (a < b <= a + sa.duration * (1 + 1e-12)):
                raise InputError(f"segments: start times {a!r}, {b!r}: each must lie after the"
                                 " previous one and within its duration")  # fmt: skip
        if len({(s.order, s.dof) for _, s in segs}) != 1:
            raise InputError("segments: all must have the same order and number of joints")
        self._segs = segs
        self._t0 = np.array([t0 for t0, _ in segs])
        self.robot = robot
        self.duration = float(segs[-1][0] + segs[-1][1].duration)

    # ---- plain data -----------------------------------------------------------------------
    @property
    def segments(self) -> tuple[tuple[float, Any], ...]:
        """(t0 [s], Trajectory) per segment, in time order."""
        return self._segs

    @property
    def splice_times(self) -> np.ndarray:
        """The times [s] where one segment hands over to the next."""
        return self._t0[1:].copy()

    @property
    def order(self) -> int:
        return int(self._segs[0][1].order)

    @property
    def dof(self) -> int:
        return int(self._segs[0][1].dof)

    @property
    def start(self) -> np.ndarray:
        """The state at t = 0 (the first segment's start), (order, dof)."""
        return self._segs[0][1].start

    def _per_segment(self, name: str):
        raise InputError(f"a spliced trajectory has no single {name}: each of its"
                         f" {len(self._segs)} segments has its own (see .segments)")  # fmt: skip

    controls = property(lambda self: self._per_segment("controls"))
    intervals = property(lambda self: self._per_segment("intervals"))
    dt = property(lambda self: self._per_segment("dt (interval length)"))

    def _ends(self) -> np.ndarray:
        return np.append(self._t0[1:], self.duration)

    @property
    def knot_times(self) -> np.ndarray:
        """Every segment's knot times within its window and the splice times, sorted [s]."""
        ends = self._ends()
        out = []
        for (t0, s), t1 in zip(self._segs, ends):
            k = t0 + s.knot_times
            out.append(k[k < t1])
        out.append([self.duration])
        return np.unique(np.concatenate(out))

    @property
    def knots(self) -> np.ndarray:
        """The states at :attr:`knot_times`, (K, order, dof)."""
        return self.sample(self.knot_times)[:, : self.order].copy()

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SegmentedTrajectory):
            return NotImplemented
        return len(self._segs) == len(other._segs) and all(
            a0 == b0 and a == b for (a0, a), (b0, b) in zip(self._segs, other._segs)
        )

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return (f"SegmentedTrajectory(duration={self.duration!r}, segments at"
                f" {self._t0.tolist()})")  # fmt: skip

    # ---- evaluation -----------------------------------------------------------------------
    def _times(self, t: Any) -> np.ndarray:
        return clip_times(t, self.duration)

    def sample(self, t: Any) -> np.ndarray:
        """q, q̇, …, q^(n) at ``t`` (see ``Trajectory.sample``), (N, order+1, dof)."""
        times = self._times(t)
        seg = np.clip(np.searchsorted(self._t0, times, side="right") - 1, 0, len(self._segs) - 1)
        out = np.empty((len(times), self.order + 1, self.dof))
        for i in np.unique(seg):
            t0, s = self._segs[i]
            sel = seg == i
            out[sel] = s.sample(np.clip(times[sel] - t0, 0.0, s.duration))
        return out

    def torques(self, t: Any) -> np.ndarray:
        """Joint torques by the bound robot's inverse dynamics, (N, dof)."""
        times = self._times(t)
        seg = np.clip(np.searchsorted(self._t0, times, side="right") - 1, 0, len(self._segs) - 1)
        out = np.empty((len(times), self.dof))
        for i in np.unique(seg):
            t0, s = self._segs[i]
            sel = seg == i
            s = s.with_robot(self.robot) if self.robot is not None else s
            out[sel] = s.torques(np.clip(times[sel] - t0, 0.0, s.duration))
        return out

    def dense_times(self, points_per_interval: int = 50, rate: float = 1000.0) -> np.ndarray:
        """The union of every segment's dense grid within its window and the splice times."""
        ends = self._ends()
        out = []
        for (t0, s), t1 in zip(self._segs, ends):
            g = t0 + s.dense_times(points_per_interval, rate)
            out.append(g[g < t1])
        out.append(self._t0)
        out.append([self.duration])
        return np.unique(np.clip(np.concatenate(out), 0.0, self.duration))

    def with_robot(self, robot: object | None) -> SegmentedTrajectory:
        return SegmentedTrajectory(self._segs, robot=robot)

    def splice(self, t: float, other) -> SegmentedTrajectory:
        """This trajectory until ``t`` [s], then ``other`` (see :func:`splice_trajectories`)."""
        return splice_trajectories(self, t, other)
