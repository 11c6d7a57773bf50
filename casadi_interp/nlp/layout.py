"""The parameter vector p of the NLP: one layout for every engine.

p = [X_0 (n·m, row-major (n, m)); each goal's numbers (the final goal first, then the
via-points in time order; :func:`casadi_interp.task.goal.goal_params`); the obstacles'
numbers; the path constraints' numbers at every constraint point (point-major,
:func:`casadi_interp.task.path_rows.point_numbers`); the via-point times [s]; the duration
T [s]], so one built problem serves every target, start state, obstacle placement, path and
duration of its structure."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import casadi as ca
import numpy as np


class Slices(NamedTuple):
    """The parts of a symbolic p (see :meth:`ParameterLayout.split`)."""

    X0: Any  # (n, m): row r the r-th derivative of the start
    goals: Any  # the goals' numbers
    obstacles: Any  # the obstacles' numbers
    paths: Any  # the path constraints' numbers, point-major
    via_times: Any  # [s]
    duration: Any  # T [s]


@dataclass(frozen=True)
class ParameterLayout:
    """Sizes and offsets of p for a problem of chain order ``order`` on ``dof`` joints."""

    order: int
    dof: int
    n_goal_only: int  # the goals' numbers
    n_obstacle: int  # the obstacles' numbers
    n_path: int  # the path constraints' numbers, every constraint point
    n_via: int  # via-points (each has a time)

    @property
    def n_start(self) -> int:
        return self.order * self.dof

    @property
    def n_goal(self) -> int:
        """The goals', the obstacles' and the paths' numbers together."""
        return self.n_goal_only + self.n_obstacle + self.n_path

    @property
    def n_p(self) -> int:
        return self.n_start + self.n_goal + self.n_via + 1

    def pack(self, X0: Any, goals: Any, obstacles: Any, paths: Any, via_times: Any,
             duration: float) -> np.ndarray:  # fmt: skip
        """p from its parts (numpy); each part's size checked against the layout."""
        parts = [np.asarray(X0, float).ravel(), np.asarray(goals, float).ravel(),
                 np.asarray(obstacles, float).ravel(), np.asarray(paths, float).ravel(),
                 np.asarray(via_times, float).ravel(), np.array([float(duration)])]  # fmt: skip
        sizes = (self.n_start, self.n_goal_only, self.n_obstacle, self.n_path, self.n_via, 1)
        names = ("start", "goal numbers", "obstacle numbers", "path numbers", "via times", "T")
        for part, size, name in zip(parts, sizes, names):
            if part.size != size:
                raise ValueError(f"{name}: {part.size} values for a layout of {size}")
        return np.concatenate(parts)

    def unpack(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """(X0 (n, m), goal and obstacle and path numbers, via times [s], T [s]) from p."""
        n, m, o = self.order, self.dof, self.n_start
        p = np.asarray(p, float)
        return (p[:o].reshape(n, m), p[o: o + self.n_goal], p[o + self.n_goal: -1],
                float(p[-1]))  # fmt: skip

    def split(self, p: Any) -> Slices:
        """The parts of a symbolic p (CasADi), X0 reshaped to (n, m)."""
        n, m, o = self.order, self.dof, self.n_start
        ng, no = self.n_goal_only, self.n_obstacle
        return Slices(ca.reshape(p[:o], m, n).T, p[o: o + ng], p[o + ng: o + ng + no],
                      p[o + ng + no: o + self.n_goal], p[o + self.n_goal: self.n_p - 1],
                      p[self.n_p - 1])  # fmt: skip
