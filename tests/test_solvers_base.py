"""solvers.base: SolveReport is frozen, its x a read-only flat float copy, histories tuples."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from casadi_interp.solvers.base import SolveReport


def test_solve_report_is_frozen_with_a_read_only_flat_x():
    x = np.array([[1, 2], [3, 4]])
    rep = SolveReport(x, "converged", True, 3, 0.1, loss_history=[np.float64(2), 1])
    assert rep.x.dtype == float and rep.x.tolist() == [1.0, 2.0, 3.0, 4.0]
    x[0, 0] = 9  # a copy, not a view
    assert rep.x[0] == 1.0
    with pytest.raises(ValueError):
        rep.x[0] = 5.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        rep.status = "other"
    assert rep.loss_history == (2.0, 1.0) and all(type(v) is float for v in rep.loss_history)
    assert rep.objective_history == () and rep.extras == {} and rep.message == ""


def test_solve_reports_do_not_share_extras():
    a, b = SolveReport([0.0], "s", True, 0, 0.0), SolveReport([0.0], "s", True, 0, 0.0)
    a.extras["k"] = 1
    assert b.extras == {}
