"""solvers.slsqp: SciPy SLSQP on the tiny convex NLP with a closed-form answer; its CPU budget."""

from __future__ import annotations

import numpy as np
import pytest

from casadi_interp.solvers import CPU_BUDGET_STATUS
from casadi_interp.solvers.slsqp import ScipyBackend

from .test_solvers_nlpsol import X_STAR, tiny_problem


def test_slsqp_solves_the_tiny_nlp_to_its_closed_form_and_records_the_loss():
    rep = ScipyBackend(tiny_problem()).solve(np.zeros(3), np.array([3.0]))
    assert rep.solved, rep.message
    np.testing.assert_allclose(rep.x, X_STAR, atol=1e-7)
    assert len(rep.loss_history) == rep.iterations
    assert rep.loss_history[-1] == pytest.approx(1.8**2 + 0.6**2 + 0.36, abs=1e-8)


def test_a_problem_without_inequalities_drops_the_empty_constraint_set():
    prob = tiny_problem()
    prob.ubg = np.array([1.0, np.inf])  # x0 ≤ 1.2 removed: the optimum is (2, 0, −1)
    rep = ScipyBackend(prob).solve(np.zeros(3), np.array([3.0]))
    assert rep.solved
    np.testing.assert_allclose(rep.x, [2.0, 0.0, -1.0], atol=1e-7)


def test_slsqp_stops_at_its_cpu_budget_and_says_so():
    rep = ScipyBackend(tiny_problem(), max_cpu_time=0.0).solve(np.zeros(3), np.array([3.0]))
    assert rep.status == CPU_BUDGET_STATUS and not rep.solved
    assert rep.iterations <= 1 and rep.extras["cpu_budget"] == 0.0
    assert "CPU budget" in rep.message


def test_a_scipy_older_than_1_11_is_refused_with_the_version_it_needs(monkeypatch):
    """Before SciPy 1.11 a callback's StopIteration (the CPU budget's stop) escaped minimize:
    the back-end refuses such a SciPy up front, naming the version found and the one needed."""
    import scipy

    from casadi_interp.errors import SolverError

    monkeypatch.setattr(scipy, "__version__", "1.9.3")
    with pytest.raises(SolverError, match=r"SciPy >= 1\.11, found 1\.9\.3"):
        ScipyBackend(tiny_problem())
