"""segments: spliced trajectories are continuous up to q^(n-1), refuse jumps and bad times."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci


def random_trajectory(seed: int, order: int = 4, dof: int = 3, intervals: int = 5,
                      duration: float = 2.0, start=None) -> ci.Trajectory:  # fmt: skip
    rng = np.random.default_rng(seed)
    X0 = rng.normal(size=(order, dof)) if start is None else start
    return ci.Trajectory(duration, X0, rng.normal(size=(intervals, dof)))


@pytest.mark.parametrize("order", [1, 2, 4])
def test_splice_is_continuous_up_to_order_minus_one(order):
    """At the splice time q … q^(n-1) agree from both sides to 1e-12; before it the old
    trajectory, after it the new one shifted by t."""
    a = random_trajectory(1, order)
    t = 0.77
    b = random_trajectory(2, order, intervals=4, duration=1.3, start=a.state(t))
    s = a.splice(t, b)
    assert isinstance(s, ci.SegmentedTrajectory)
    assert s.duration == pytest.approx(t + 1.3) and (s.order, s.dof) == (order, 3)
    eps = 1e-9
    left = a.sample(t - eps)[0, :order]
    np.testing.assert_allclose(s.state(t), b.state(0.0), rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.state(t), a.state(t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(s.sample(t - eps)[0, :order], left, rtol=0, atol=1e-12)
    ts = np.linspace(0, t, 7, endpoint=False)
    np.testing.assert_array_equal(s.sample(ts), a.sample(ts))
    tb = np.array([0.0, 0.1, 0.3, 0.5, 0.7, 0.9, 1.2, 1.3])  # off b's knots (u jumps there)
    np.testing.assert_allclose(s.sample(t + tb), b.sample(tb), rtol=0, atol=1e-12)
    assert s.segments[0][1] is a and s.segments[1] == (t, b)
    np.testing.assert_array_equal(s.start, a.start)


def test_splice_of_a_splice_and_dense_grid():
    a = random_trajectory(3)
    b = random_trajectory(4, start=a.state(0.5))
    c = random_trajectory(5, duration=1.0, start=b.state(0.7))
    s = a.splice(0.5, b).splice(1.2, c)
    assert [t0 for t0, _ in s.segments] == [0.0, 0.5, 1.2]
    assert s.duration == pytest.approx(2.2)
    g = s.dense_times(10, 100.0)
    assert g[0] == 0.0 and g[-1] == s.duration and np.all(np.diff(g) > 0)
    for t0 in (0.5, 1.2):
        assert np.any(g == t0)
    assert set(np.round(s.knot_times, 12)) >= {0.0, 0.5, 1.2, 2.2}
    assert s.knots.shape == (len(s.knot_times), 4, 3)
    t, D = s.dense_samples(10, 100.0)
    assert np.array_equal(t, g) and D.shape == (5, 3, g.size)
    for top in (0, 2, 4, 9):  # the leading rows alone
        t2, D2 = s.dense_samples(10, 100.0, top=top)
        assert np.array_equal(t2, g) and np.array_equal(D2, D[: top + 1])


@pytest.mark.parametrize("row, what", [(0, "position"), (1, "velocity"), (3, "jerk")])
def test_splice_refuses_a_jump_naming_derivative_joint_and_size(row, what):
    a = random_trajectory(6)
    X = a.state(1.0)
    X[row, 2] += 1e-6
    with pytest.raises(ci.InputError, match=rf"{what}.* joint 3 jumps by 1e-06"):
        a.splice(1.0, random_trajectory(7, start=X))


@pytest.mark.parametrize("t", [0.0, 2.0, -1.0, 3.0, float("nan")])
def test_splice_refuses_a_time_outside_the_open_interval(t):
    a = random_trajectory(8)
    with pytest.raises(ci.InputError, match=r"outside \(0, 2"):
        a.splice(t, random_trajectory(9, start=a.state(1.0)))


def test_spliced_trajectory_refuses_per_interval_data():
    a = random_trajectory(10)
    s = a.splice(1.0, random_trajectory(11, start=a.state(1.0)))
    for name in ("controls", "intervals", "dt"):
        with pytest.raises(ci.InputError, match="segments"):
            getattr(s, name)
