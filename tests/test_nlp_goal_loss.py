"""nlp.goal_loss: the numeric goal loss equals the symbolic residual's, Euler rows wrapped."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.nlp.goal_loss import GoalLoss
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec
from casadi_interp.task.goal import GoalSpec
from casadi_interp.task.task import TaskSpec


def test_the_loss_wraps_euler_angles_and_needs_no_symbolic_build(irb120):
    """problem.loss (numeric maps) equals Σ residual² of the symbolic residual with its
    Euler rows taken to the nearest equivalent angle."""
    pr = Problem(irb120, ProblemSpec())
    p = pr.parameters(np.zeros((4, 6)), ci.paper_target(), 2.0)
    x = np.random.default_rng(1).normal(size=pr.n_x) * 3
    loss = pr.loss(x, p)
    assert "_built" not in pr.__dict__  # the loss did not build the Opti problem
    r = np.asarray(pr.residual_fn(x, p)).ravel()
    r[3:6] = np.angle(np.exp(1j * r[3:6]))
    assert loss == pytest.approx(float(r @ r), rel=1e-10)


def test_angle_rows_are_the_euler_rows_of_full_goals_only(irb120):
    """A full exact goal's residual (12 rows: position, Euler angles, twist) has its rows 3:6
    as angles; a position-only goal has none; a second full goal's sit 12 rows on."""
    full, pos = GoalSpec("full", 6), GoalSpec("position", 6)
    two = Problem(irb120, ProblemSpec(task=TaskSpec((full, full)))).goal_loss
    assert isinstance(two, GoalLoss) and two.angle_rows.tolist() == [3, 4, 5, 15, 16, 17]
    mixed = Problem(irb120, ProblemSpec(task=TaskSpec((full, pos))))
    assert mixed.angle_rows.tolist() == [3, 4, 5]
    assert Problem(irb120, ProblemSpec(task=TaskSpec((pos,)))).angle_rows.tolist() == []
