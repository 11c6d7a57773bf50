"""duration: bracketing and bisection of the shortest feasible duration, on a stand-in rule."""

from __future__ import annotations

import pytest

from casadi_interp import duration


@pytest.fixture
def rule(monkeypatch):
    """A plan "works" from T* = 1.37 s on; every tried T is recorded."""
    tried = []

    def feasible(planner, case, T):
        tried.append(T)
        return f"plan at {T}" if T >= 1.37 else None

    monkeypatch.setattr(duration, "feasible", feasible)
    return tried


def test_shortest_duration_brackets_then_bisects_to_the_tolerance(rule):
    T, cand = duration.shortest_duration(None, None, lower=0.5, upper=10.0, rel_tol=0.01,
                                         budget=30.0)  # fmt: skip
    assert cand == f"plan at {T}"
    assert 1.37 <= T <= 1.37 * 1.011  # works, and within 1 % of the shortest that works
    assert rule[0] == pytest.approx(0.5 * 1.25)  # grows from lower by 1.25x
    assert all(t <= 10.0 for t in rule)


def test_shortest_duration_is_none_when_nothing_up_to_upper_works(rule):
    assert duration.shortest_duration(None, None, lower=0.2, upper=1.3, budget=30.0) is None
    assert max(rule) == pytest.approx(1.3)  # it did try the upper bound itself
