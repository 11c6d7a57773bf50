"""min_time: duration="min" with T a decision variable, on Table IV (the paper's example)."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.check import verify
from casadi_interp.planning import min_time

from .oracles import PinIRB120, numpy_fk


@pytest.fixture(scope="module")
def table4(irb120):
    return ci.plan(irb120, ci.paper_target(), "min")


def test_table_iv_minimum_time_is_under_0_97_s_and_dense_safe(irb120, table4):
    """T* <= 0.97 s, and the plan at T* holds every limit between the constraint points: on a
    2 kHz grid the torques by Pinocchio's RNEA (built from the DH table, not the NLP's CasADi
    RNEA), velocities and positions; the target met by the numpy FK; and the independent
    dense check (numpy, 50 points per interval) passes."""
    res = table4
    T = res.trajectory.duration
    assert res.success and T <= 0.97 and res.problem["duration"] == pytest.approx(T)
    t = np.linspace(0.0, T, int(T * 2000) + 1)
    S = res.trajectory.sample(t)
    pin = PinIRB120()
    tau = np.array([pin.rnea(s[0], s[1], s[2]) for s in S])
    assert np.all(np.abs(tau) <= irb120.tau_max * (1 + 1e-9))
    assert np.max(np.abs(tau) / irb120.tau_max) > 0.97  # at its limit: the torque binds at T*
    assert np.all(np.abs(S[:, 1]) <= irb120.v_max * (1 + 1e-9))
    assert np.all((S[:, 0] >= irb120.q_min - 1e-12) & (S[:, 0] <= irb120.q_max + 1e-12))
    np.testing.assert_allclose(numpy_fk(S[-1, 0]), ci.paper_target().pose, atol=1e-8)
    _, twist = pin.pose_twist(S[-1, 0], S[-1, 1])
    np.testing.assert_allclose(twist, ci.paper_target().twist, atol=1e-8)
    chk = verify.check(res.trajectory, irb120, ci.paper_target())
    assert chk.ok and not chk.violations


@pytest.mark.parametrize("factor", [0.97, 0.98])
def test_a_plain_plan_shorter_than_t_star_fails(irb120, table4, factor):
    """The full fixed-T planner (every attempt, Ipopt included) fails at 0.97·T* and 0.98·T*,
    on T*'s intervals and on the default ones: T* is not a loose answer."""
    T, k = table4.problem["duration"], table4.problem["intervals"]
    for intervals in (k, None):
        short = ci.plan(irb120, ci.paper_target(), factor * T, intervals=intervals,
                        raise_on_failure=False)  # fmt: skip
        assert not short.success


def test_the_search_descends_then_tries_fresh_plans_below_t_star(table4):
    """The record says how T* was found: the free-time descent, then fresh fixed-T plans at
    0.99·T* until one failed (each success moved T* below it)."""
    how = table4.attempts[0].status
    assert how.startswith(f"T* = {table4.problem['duration']:.6g} s (free-time SQP")
    assert f"a fresh plan at {min_time.TIGHT:g}·T* failed" in how


def test_the_bracketing_fallback_plans_when_the_descent_from_a_guess_finds_nothing(
        irb120, monkeypatch):  # fmt: skip
    """Where the descent from the minimum-jerk guess finds nothing (forced here), the search
    brackets a duration the fast attempts plan and descends from that plan: the answer still
    passes the independent dense check."""
    monkeypatch.setattr(min_time, "_descend_from", lambda *a, **k: None)
    res = ci.plan(irb120, ci.paper_target(), "min")
    assert res.success and "from the plan at" in res.attempts[0].status
    assert verify.check(res.trajectory, irb120, ci.paper_target()).ok
    assert res.trajectory.duration < 1.1
