"""The goals' loss evaluated numerically, without the symbolic NLP (eq. 12 for the paper's
goal): every engine's measure of how far a plan ends from its goals."""

from __future__ import annotations

import numpy as np

from ..motion.integrator import time_maps
from ..robot.model import Robot
from ..symbolic.buffered import Buffered
from ..task.goal import GoalSpec
from .layout import ParameterLayout
from .transcription import goal_residual_function


class GoalLoss:
    """Σ residual² of the goals at their times, at (controls x, parameters p) (the Euler-angle
    differences of a full goal modulo 2π: :meth:`~casadi_interp.task.goal.GoalSpec.residual`)."""

    def __init__(self, robot: Robot, goals: tuple[GoalSpec, ...], layout: ParameterLayout,
                 intervals: int):  # fmt: skip
        self.layout, self.intervals = layout, intervals
        self.residual_fn = goal_residual_function(robot, goals, layout.n_goal)
        self._residual = Buffered(self.residual_fn)  # its buffers: one Problem per thread
        #: (T, via times) -> time_maps at the goal times: a plan asks for the same few
        self._maps: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}

    def __call__(self, x: np.ndarray, p: np.ndarray) -> float:
        n, k, m = self.layout.order, self.intervals, self.layout.dof
        X0, gp, times, T = self.layout.unpack(p)
        at = (T, *times.tolist())
        maps = self._maps.get(at)
        if maps is None:
            if len(self._maps) >= 64:  # bounded (another thread's clear: a recomputation)
                self._maps.clear()
            maps = self._maps[at] = time_maps(n, k, T / k, at)  # (np.r_: ~8 us a call)
        Cx, Cu = maps
        U = np.asarray(x, float).reshape(k, m)
        D = np.einsum("rgc,cj->rgj", Cx, X0) + np.einsum("rgi,ij->rgj", Cu, U)
        r = self._residual(D[0], D[1], gp)[0].ravel()
        return float(r @ r)
