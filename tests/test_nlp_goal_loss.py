"""nlp.goal_loss: the numeric goal loss equals the symbolic residual's, whose Euler rows are
wrapped in the graph."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import casadi_interp as ci
from casadi_interp.motion.trajectory import Trajectory
from casadi_interp.nlp.goal_loss import GoalLoss
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec
from casadi_interp.task.goal import GoalSpec
from casadi_interp.task.task import TaskSpec


def _end_angles(robot, X0, x, T, k):
    """The paper's angles (R = Rx Ry Rz, scipy's intrinsic "XYZ") of the flange at T after
    the controls x, independently of the residual's graph."""
    q_T = Trajectory(T, X0, np.asarray(x, float).reshape(k, -1)).knots[-1][0]
    return Rotation.from_matrix(robot.fk(q_T)[:3, :3]).as_euler("XYZ")


def test_the_loss_is_the_residual_with_euler_differences_modulo_2pi(irb120):
    """problem.loss (numeric maps, no Opti build) equals Σ residual² of the symbolic residual,
    whose Euler rows are the angle differences to the target taken to (−π, π]: scipy's angles of
    the end pose minus the target's, wrapped independently."""
    pr = Problem(irb120, ProblemSpec())
    X0, tg = np.zeros((4, 6)), ci.paper_target()
    p = pr.parameters(X0, tg, 2.0)
    ang_t = Rotation.from_matrix(tg.orientation).as_euler("XYZ")
    xs = [np.random.default_rng(seed).normal(size=pr.n_x) * 3 for seed in range(8)]
    losses = [pr.loss(x, p) for x in xs]
    assert "_built" not in pr.__dict__  # the loss did not build the Opti problem
    wrapped = 0
    for x, loss in zip(xs, losses):
        r = np.asarray(pr.residual_fn(x, p)).ravel()
        raw = _end_angles(irb120, X0, x, 2.0, pr.spec.intervals) - ang_t
        assert r[3:6] == pytest.approx(np.angle(np.exp(1j * raw)), abs=1e-9)
        wrapped += int(np.any(np.abs(raw) > np.pi))
        assert loss == pytest.approx(float(r @ r), rel=1e-10)
    assert wrapped > 0  # some of the draws needed the wrap


def test_every_full_goals_euler_rows_are_wrapped(irb120):
    """A full exact goal's residual has 12 rows (position, Euler angles, twist): a second full
    goal's (a via-point's) angle rows, 12 rows on, lie in (−π, π] too."""
    full = GoalSpec("full", 6)
    two = Problem(irb120, ProblemSpec(task=TaskSpec((full, full))))
    p = two.parameters(np.zeros((4, 6)), ci.paper_target(), 2.0,
                       (ci.Waypoint(1.0, ci.paper_target()),))  # fmt: skip
    rng = np.random.default_rng(5)
    for _ in range(8):
        r = np.asarray(two.residual_fn(rng.normal(size=two.n_x) * 5, p)).ravel()
        assert r.size == 24 and np.all(np.abs(r[[3, 4, 5, 15, 16, 17]]) <= np.pi)
    assert isinstance(two.goal_loss, GoalLoss)


