"""Tests for casadi_interp.motion.trajectory (paper eqs. 14-15)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from casadi_interp.errors import InputError
from casadi_interp.motion.trajectory import Trajectory


def random_plan(
    order: int = 4, dof: int = 6, intervals: int = 6, duration: float = 3.0, seed: int = 0
) -> Trajectory:
    rng = np.random.default_rng(seed)
    return Trajectory(
        duration=duration,
        start=rng.uniform(-1.0, 1.0, size=(order, dof)),
        controls=rng.uniform(-2.0, 2.0, size=(intervals, dof)),
    )


def _poly_end(state: np.ndarray, control: np.ndarray, h: float) -> np.ndarray:
    """Independent reference: derivatives 0..n-1 of one interval's polynomial at s = h.

    q^(d)(h) = sum_{j >= d} state[j] h^(j-d)/(j-d)! + control h^(n-d)/(n-d)!  (direct sum).
    """
    n = state.shape[0]
    out = np.zeros_like(state)
    for d in range(n):
        for j in range(d, n):
            out[d] += state[j] * h ** (j - d) / math.factorial(j - d)
        out[d] += control * h ** (n - d) / math.factorial(n - d)
    return out


class _FakeRobot:
    def __init__(self, dof: int) -> None:
        q = ca.SX.sym("q", dof)
        qd = ca.SX.sym("qd", dof)
        qdd = ca.SX.sym("qdd", dof)
        tau = 2 * qdd + qd * q
        self.symbolic = {"inverse_dynamics": ca.Function("id", [q, qd, qdd], [tau])}


# ----------------------------------------------------------------------------- construction


def test_properties_and_shapes() -> None:
    tr = random_plan(order=3, dof=2, intervals=5, duration=2.0)
    assert (tr.order, tr.dof, tr.intervals) == (3, 2, 5)
    assert tr.dt == pytest.approx(0.4)
    np.testing.assert_allclose(tr.knot_times, [0.0, 0.4, 0.8, 1.2, 1.6, 2.0], rtol=1e-15)
    assert tr.knot_times[-1] == 2.0
    assert tr.knots.shape == (6, 3, 2)
    assert tr.sample(0.3).shape == (1, 4, 2)
    assert tr.sample([0.1, 0.2, 1.9]).shape == (3, 4, 2)
    assert tr.sample(np.array([])).shape == (0, 4, 2)
    for f in (tr.position, tr.velocity, tr.acceleration, tr.jerk):
        assert f(np.linspace(0, 2, 7)).shape == (7, 2)


def test_arrays_are_read_only_copies() -> None:
    start = np.zeros((2, 3))
    controls = np.ones((4, 3), dtype=int)
    tr = Trajectory(1.0, start, controls)
    start[0, 0] = 9.0
    assert tr.start[0, 0] == 0.0
    assert tr.controls.dtype == float
    for arr in (tr.start, tr.controls, tr.knots, tr.knot_times):
        with pytest.raises(ValueError):
            arr[0] = 1.0
    with pytest.raises(AttributeError):
        tr.duration = 2.0  # type: ignore[misc]


def test_equality_and_with_robot() -> None:
    tr = random_plan()
    robot = _FakeRobot(tr.dof)
    bound = tr.with_robot(robot)
    assert bound.robot is robot
    assert tr.robot is None
    assert bound == tr
    assert bound is not tr
    assert random_plan(seed=1) != tr
    assert "robot" not in repr(bound)


# ----------------------------------------------------------------------------- exactness


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5])
def test_start_state_exact_at_zero(order: int) -> None:
    tr = random_plan(order=order, dof=3, intervals=4)
    values = tr.sample(0.0)[0]
    np.testing.assert_array_equal(values[:order], tr.start)
    np.testing.assert_array_equal(values[order], tr.controls[0])


@pytest.mark.parametrize("order", [1, 2, 3, 4, 6])
def test_continuity_at_interior_knots(order: int) -> None:
    tr = random_plan(order=order, dof=4, intervals=7, duration=2.1, seed=order)
    at_knots = tr.sample(tr.knot_times)
    for i in range(1, tr.intervals + 1):
        left_end = _poly_end(tr.knots[i - 1], tr.controls[i - 1], tr.dt)
        np.testing.assert_allclose(left_end, tr.knots[i], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(at_knots[i, :order], left_end, rtol=1e-12, atol=1e-12)
    # A knot time t_i (i < k) belongs to interval i, t = T to the last interval.
    np.testing.assert_array_equal(at_knots[:-1, :order], tr.knots[:-1])
    np.testing.assert_array_equal(at_knots[:-1, order], tr.controls)
    np.testing.assert_array_equal(at_knots[-1, order], tr.controls[-1])


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_highest_derivative_is_the_control(order: int) -> None:
    tr = random_plan(order=order, dof=3, intervals=5)
    frac = np.array([0.0, 1e-9, 0.25, 0.5, 0.999])
    for i in range(tr.intervals):
        t = tr.knot_times[i] + frac * tr.dt
        top = tr.sample(t)[:, order]
        np.testing.assert_array_equal(top, np.broadcast_to(tr.controls[i], top.shape))


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5])
def test_derivatives_by_central_differences(order: int) -> None:
    tr = random_plan(order=order, dof=3, intervals=4, duration=2.0, seed=7)
    h = 1e-5
    # interior points well inside intervals so t +- h stays in the same interval
    t = (np.arange(tr.intervals)[:, None] + np.array([0.2, 0.5, 0.8])).ravel() * tr.dt
    plus, minus, mid = tr.sample(t + h), tr.sample(t - h), tr.sample(t)
    fd = (plus[:, :-1] - minus[:, :-1]) / (2 * h)
    np.testing.assert_allclose(fd, mid[:, 1:], rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_against_numerical_integration(order: int) -> None:
    tr = random_plan(order=order, dof=3, intervals=5, duration=2.5, seed=11 + order)
    dof = tr.dof

    def rhs(_t: float, y: np.ndarray, u: np.ndarray) -> np.ndarray:
        x = y.reshape(order, dof)
        return np.vstack([x[1:], u[None, :]]).ravel()

    y = np.array(tr.start, dtype=float).ravel()
    t_check, ref = [], []
    for i in range(tr.intervals):
        t0, t1 = i * tr.dt, (i + 1) * tr.dt
        t_eval = np.linspace(t0, t1, 9)
        sol = solve_ivp(
            rhs,
            (t0, t1),
            y,
            method="DOP853",
            t_eval=t_eval,
            args=(tr.controls[i].copy(),),
            rtol=1e-12,
            atol=1e-12,
        )
        assert sol.success
        t_check.append(t_eval[:-1])
        ref.append(sol.y[:, :-1].T.reshape(-1, order, dof))
        y = sol.y[:, -1]
    t_check.append([tr.duration])
    ref.append(y.reshape(1, order, dof))
    got = tr.sample(np.concatenate(t_check))[:, :order]
    np.testing.assert_allclose(got, np.concatenate(ref), rtol=1e-9, atol=1e-9)


def test_named_derivatives_of_low_order_chains() -> None:
    t = np.linspace(0.0, 1.0, 11)
    first = random_plan(order=1, dof=2, intervals=3, duration=1.0)
    s1 = first.sample(t)
    np.testing.assert_array_equal(first.position(t), s1[:, 0])
    np.testing.assert_array_equal(first.velocity(t), s1[:, 1])
    np.testing.assert_array_equal(first.acceleration(t), 0.0)
    np.testing.assert_array_equal(first.jerk(t), 0.0)
    second = random_plan(order=2, dof=2, intervals=3, duration=1.0)
    s2 = second.sample(t)
    np.testing.assert_array_equal(second.acceleration(t), s2[:, 2])
    np.testing.assert_array_equal(second.jerk(t), 0.0)
    third = random_plan(order=3, dof=2, intervals=3, duration=1.0)
    np.testing.assert_array_equal(third.jerk(t), third.sample(t)[:, 3])
    idx = np.minimum((t / third.dt).astype(int), 2)
    np.testing.assert_array_equal(third.jerk(t), third.controls[idx])


def test_times_within_tolerance_are_clipped() -> None:
    tr = random_plan(duration=3.0)
    tol = 1e-12 * 3.0
    np.testing.assert_array_equal(tr.sample(3.0 + 0.5 * tol), tr.sample(3.0))
    np.testing.assert_array_equal(tr.sample(-0.5 * tol), tr.sample(0.0))


# ----------------------------------------------------------------------------- property test


@settings(max_examples=60, deadline=None)
@given(
    order=st.integers(1, 6),
    extra=st.integers(0, 10),
    dof=st.integers(1, 4),
    duration=st.floats(0.05, 5.0),
    seed=st.integers(0, 2**32 - 1),
)
def test_property_continuity_and_boundary(
    order: int, extra: int, dof: int, duration: float, seed: int
) -> None:
    intervals = min(order + extra, 10)
    rng = np.random.default_rng(seed)
    start = rng.uniform(-1.0, 1.0, size=(order, dof))
    controls = rng.uniform(-3.0, 3.0, size=(intervals, dof))
    tr = Trajectory(duration, start, controls)
    scale = max(1.0, float(np.abs(tr.knots).max()))
    tol = 1e-12 * scale
    at_knots = tr.sample(tr.knot_times)
    np.testing.assert_array_equal(at_knots[0, :order], start)
    for i in range(1, intervals + 1):
        left_end = _poly_end(tr.knots[i - 1], tr.controls[i - 1], tr.dt)
        np.testing.assert_allclose(left_end, tr.knots[i], rtol=0, atol=tol)
        np.testing.assert_allclose(at_knots[i, :order], left_end, rtol=0, atol=tol)
    mids = (np.arange(intervals) + 0.5) * tr.dt
    np.testing.assert_array_equal(tr.sample(mids)[:, order], controls)
    np.testing.assert_array_equal(tr.sample(duration)[0, order], controls[-1])


# ----------------------------------------------------------------------------- torques


@pytest.mark.parametrize("order", [1, 2, 4])
def test_torques_with_fake_robot(order: int) -> None:
    tr = random_plan(order=order, dof=3, intervals=4, duration=2.0).with_robot(_FakeRobot(3))
    t = np.linspace(0.0, 2.0, 37)
    tau = tr.torques(t)
    q, qd = tr.position(t), tr.velocity(t)
    qdd = tr.acceleration(t) if order >= 2 else np.zeros_like(q)
    assert tau.shape == (37, 3)
    np.testing.assert_allclose(tau, 2 * qdd + qd * q, rtol=1e-13, atol=1e-13)
    # repeated call (cached mapped function) and a different N
    np.testing.assert_allclose(tr.torques(t), tau, rtol=0, atol=0)
    assert tr.torques(0.5).shape == (1, 3)


def test_torques_without_robot_raises() -> None:
    with pytest.raises(InputError, match="robot"):
        random_plan().torques(0.1)


def test_torques_dof_mismatch_raises() -> None:
    tr = random_plan(dof=3).with_robot(_FakeRobot(2))
    with pytest.raises(InputError, match="3-joint"):
        tr.torques(0.1)


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("duration", [0.0, -1.0, float("nan"), float("inf"), "1.0", None])
def test_bad_duration_raises(duration: object) -> None:
    with pytest.raises(InputError, match="duration"):
        Trajectory(duration, np.zeros((2, 2)), np.zeros((3, 2)))  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("start", "controls", "name"),
    [
        (np.zeros(3), np.zeros((2, 3)), "start"),
        (np.zeros((2, 3, 1)), np.zeros((2, 3)), "start"),
        (np.zeros((2, 3)), np.zeros((2, 2)), "controls"),
        (np.zeros((2, 3)), np.zeros(3), "controls"),
        (np.zeros((2, 3)), np.zeros((0, 3)), "controls"),
        (np.zeros((0, 3)), np.zeros((2, 3)), "start"),
        (np.array([[0.0, np.nan]]), np.zeros((2, 2)), "start"),
        (np.zeros((1, 2)), np.array([[np.inf, 0.0]]), "controls"),
        (np.zeros((1, 2)), [["a", "b"]], "controls"),
    ],
)
def test_bad_arrays_raise(start: object, controls: object, name: str) -> None:
    with pytest.raises(InputError, match=name):
        Trajectory(1.0, start, controls)  # type: ignore[arg-type]


@pytest.mark.parametrize("t", [3.0 + 1e-9, -1e-9, 10.0, float("nan"), float("inf"), [0.1, 4.0]])
def test_sample_out_of_range_raises(t: object) -> None:
    tr = random_plan(duration=3.0)
    with pytest.raises(InputError, match=r"within \[0, 3\.0\]"):
        tr.sample(t)


def test_sample_bad_t_type_raises() -> None:
    tr = random_plan()
    with pytest.raises(InputError, match="t must"):
        tr.sample(np.zeros((2, 2)))
    with pytest.raises(InputError, match="t must"):
        tr.sample("0.5")
    with pytest.raises(InputError, match="t must"):
        tr.position(float("nan"))


def test_state_is_bit_for_bit_the_first_rows_of_sample():
    """Trajectory.state(t) (its own one-row Horner) equals sample(t)[0, :order] exactly, at
    random times, every knot, both ends and round-off beyond them, orders 1-5."""
    rng = np.random.default_rng(11)
    for n in (1, 2, 3, 4, 5):
        for k in (1, 2, 6, 11):
            T = float(rng.uniform(0.1, 5.0))
            traj = Trajectory(T, rng.normal(size=(n, 3)), rng.normal(size=(k, 3)))
            times = [*rng.uniform(0.0, T, 10), *traj.knot_times, T * (1 + 1e-13), -1e-13]
            for t in times:
                assert np.array_equal(traj.state(t), traj.sample(t)[0, :n]), (n, k, t)
    with pytest.raises(InputError):
        traj.state([0.1, 0.2])
