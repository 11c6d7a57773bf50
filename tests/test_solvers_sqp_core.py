"""solvers.sqp_core: the numpy SQP core on small problems with known answers."""

from __future__ import annotations

import numpy as np

from casadi_interp.solvers import sqp_core


def test_elastic_mode_on_an_infeasible_linearisation_does_not_crash():
    """x ≥ 2 and x ≤ 1: no step satisfies the linearisation; the elastic QP takes over."""

    def evaluate(x, jac=True):
        g = np.array([x[0], x[0] ** 2])
        J = np.array([[1.0], [2 * x[0]]])
        return float(x @ x), 2 * x, 2 * np.eye(1), g, J, float(x @ x)

    res = sqp_core.solve(evaluate, np.array([1.5]), np.array([2.0, -np.inf]),
                         np.array([np.inf, 1.0]), sqp_core.Options(max_iter=20))  # fmt: skip
    assert not res.solved
    assert res.elastic_steps >= 1
    assert "elastic" in res.message and "infeasible" in res.message
    assert np.all(np.isfinite(res.x))
