"""problem: the NLP's structure, built without a solver."""

from __future__ import annotations

import numpy as np

from casadi_interp.problem import Problem, ProblemSpec


def test_problem_structure_without_solver(irb120):
    """Building is separate from solving: sizes and bounds are as documented."""
    pr = Problem(irb120, ProblemSpec(constraint_points=2))
    assert pr.nlp["x"].numel() == 36 and pr.n_p == 4 * 6 + 19
    assert pr.lbg.shape == pr.ubg.shape and np.all(pr.lbg <= pr.ubg)
    npts = 6 * 2 + 6
    assert len(pr.point_times) == npts and pr.point_times[-1] == 1.0
    labels = {n[0] for n in pr.constraint_names}
    assert {"position", "velocity", "torque", "target position", "target twist"} <= labels
