"""duration: bracketing and bisection of the shortest feasible duration, on a stand-in rule."""

from __future__ import annotations

import pytest

from casadi_interp.planning import duration


@pytest.fixture
def rule(monkeypatch):
    """A plan "works" from T* = 1.37 s on; every tried T is recorded."""
    tried = []

    def feasible(planner, case, T, engine=None):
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


def test_minimum_time_on_ipopt_takes_t_as_a_decision_variable(irb120):
    """duration="min" with solver="ipopt": Ipopt on the free-time form of the same NLP; the
    plan at T* meets every limit on a dense grid (Pinocchio torques, independent of the NLP)."""
    import numpy as np

    import casadi_interp as ci

    from .oracles import PinIRB120, numpy_fk

    res = ci.plan(irb120, ci.paper_target(), "min", solver="ipopt")
    T = res.trajectory.duration
    assert "decision variable" in res.attempts[0].message or "decision variable" in \
        res.attempts[0].status  # fmt: skip
    assert 0.9 < T < 1.2 and res.problem["duration"] == pytest.approx(T)
    pin, lim = PinIRB120(), irb120.limits
    S = res.trajectory.sample(np.linspace(0, T, 400))
    tau = np.array([pin.rnea(s[0], s[1], s[2]) for s in S])
    assert np.all(np.abs(tau) <= lim.tau_max * (1 + 1e-6))
    assert np.all(np.abs(S[:, 1]) <= lim.v_max * (1 + 1e-6))
    tgt = ci.paper_target()
    np.testing.assert_allclose(numpy_fk(S[-1, 0])[:3, 3], tgt.position, atol=1e-7)


def test_an_engine_without_free_time_plans_at_the_minimum_time_itself(irb120):
    """duration="min" on sqp-gn (no T variable): T* is searched on the dense SQP (the same
    NLP), then sqp-gn plans at T* itself — the answer is its own plan, within every limit on
    a dense grid (Pinocchio torques) and at the target (numpy FK)."""
    import numpy as np

    import casadi_interp as ci

    from .oracles import PinIRB120, numpy_fk

    res = ci.plan(irb120, ci.paper_target(), "min", solver="sqp-gn")
    assert res.success and res.winner.endswith("(sqp-gn at T*)")
    assert res.attempts[-1].solver == "sqp-gn" and "sqp-gn planned at T*" in res.attempts[0].status
    T = res.trajectory.duration
    assert 0.9 < T < 1.3
    pin, lim = PinIRB120(), irb120.limits
    S = res.trajectory.sample(np.linspace(0, T, 400))
    tau = np.array([pin.rnea(s[0], s[1], s[2]) for s in S])
    assert np.all(np.abs(tau) <= lim.tau_max * (1 + 1e-6))
    assert np.all(np.abs(S[:, 1]) <= lim.v_max * (1 + 1e-6))
    np.testing.assert_allclose(numpy_fk(S[-1, 0])[:3, 3], ci.paper_target().position, atol=1e-7)
