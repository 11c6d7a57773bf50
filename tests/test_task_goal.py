"""casadi_interp.task.goal: GoalSpec rows/counts/residual, the goal_params layout, goal_errors
for each kind of target and check_counts' messages, against a plain-numpy DH forward kinematics (the
reference JSON's rows) and central finite differences for the twist."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.errors import TargetError
from casadi_interp.task.goal import (
    GoalSpec,
    check_counts,
    goal_errors,
    goal_params,
    goal_spec,
)

from .oracles import numpy_fk

DOF = 6


@pytest.fixture(scope="module")
def irb():
    return ci.load_robot("irb120")


def numpy_twist(q, qd, h=1e-6):
    """[v; ω] of the flange in the base frame by central differences of the numpy FK along q̇."""
    Tp, Tm, T = numpy_fk(q + h * qd), numpy_fk(q - h * qd), numpy_fk(q)
    v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
    W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T[:3, :3].T  # Ṙ Rᵀ = [ω]×
    return np.r_[v, 0.5 * (W[2, 1] - W[1, 2]), 0.5 * (W[0, 2] - W[2, 0]),
                 0.5 * (W[1, 0] - W[0, 1])]  # fmt: skip


def state(seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, DOF), rng.uniform(-0.5, 0.5, DOF)


def rows_fn(spec, robot):
    """Numeric rows(q, q̇, gp) → (values, lower, upper, labels)."""
    q, qd, gp = ca.SX.sym("q", DOF), ca.SX.sym("qd", DOF), ca.SX.sym("gp", spec.n_params)
    expr, lo, hi, lab = spec.rows(robot, q, qd, gp)
    f = ca.Function("rows", [q, qd, gp], [expr])
    return (lambda a, b, g: np.asarray(f(a, b, g)).ravel()), lo, hi, lab


def residual_fn(spec, robot):
    q, qd, gp = ca.SX.sym("q", DOF), ca.SX.sym("qd", DOF), ca.SX.sym("gp", spec.n_params)
    f = ca.Function("res", [q, qd, gp], [spec.residual(robot, q, qd, gp)])
    return lambda a, b, g: np.asarray(f(a, b, g)).ravel()


def targets_at(q, qd):
    """One target of each kind that the state (q, q̇) meets exactly (numpy FK and twist)."""
    T, tw = numpy_fk(q), numpy_twist(q, qd)
    z = T[:3, :3] @ np.array([0.0, 0.0, 1.0])
    return {
        "full": ci.Target(T[:3, 3], T[:3, :3], tw[:3], tw[3:]),
        "position": ci.Target(T[:3, 3], linear_velocity=tw[:3]),
        "axis": ci.Target(T[:3, 3], axis=z, linear_velocity=tw[:3], angular_velocity=tw[3:]),
        "joint": ci.JointTarget(q, qd),
    }


def test_the_numpy_reference_is_the_robot():
    """Precondition: the library's FK/twist equal the independent references used below."""
    robot = ci.load_robot("irb120")
    q, qd = state(0)
    np.testing.assert_allclose(robot.fk(q), numpy_fk(q), atol=1e-12)
    np.testing.assert_allclose(robot.twist(q, qd), numpy_twist(q, qd), atol=1e-8)


@pytest.mark.parametrize(
    "kind, expected",
    [("full", (6, 6)), ("position", (3, 3)), ("axis", (5, 5)), ("joint", (DOF, DOF))],
)
def test_counts_match_the_equality_rows(irb, kind, expected):
    q, qd = state(1)
    spec = goal_spec(targets_at(q, qd)[kind], DOF)
    assert spec.kind == kind and spec.counts() == expected
    _, lo, hi, lab = rows_fn(spec, irb)
    assert len(lo) == len(hi) == len(lab)
    assert int(np.sum(lo == hi)) == sum(expected)  # every counted row is an equality
    # the only inequality rows are the branch rows (which half of the rotation group)
    assert {name for (name, _), a, b in zip(lab, lo, hi) if a != b} <= {
        "orientation branch", "axis branch",
    }  # fmt: skip


def test_counts_follow_free_twist_parts():
    assert GoalSpec("full", DOF, linear=False).counts() == (6, 3)
    assert GoalSpec("full", DOF, angular=False).counts() == (6, 3)
    assert GoalSpec("axis", DOF, linear=False).counts() == (5, 2)
    assert GoalSpec("joint", 7).counts() == (7, 0)
    assert GoalSpec("joint", 7, joint_velocity=True).counts() == (7, 7)


def test_goal_params_layout():
    rng = np.random.default_rng(2)
    R = ci.Target([0, 0, 0], rpy=rng.normal(size=3)).orientation
    t = ci.Target([0.1, 0.2, 0.3], R, [1, 2, 3], [4, 5, 6], position_tolerance=0.01,
                  orientation_tolerance=0.02)  # fmt: skip
    gp = goal_params(t, DOF)
    assert gp.shape == (GoalSpec("full", DOF).n_params,) == (29 + 2 * DOF,)
    np.testing.assert_array_equal(gp[0:3], [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(gp[3:12], R.ravel())  # row-major
    np.testing.assert_array_equal(gp[12:15], [1, 2, 3])
    np.testing.assert_array_equal(gp[15:18], [4, 5, 6])
    np.testing.assert_array_equal(gp[27:29], [0.01, 0.02])
    assert not gp[29:].any()

    a = np.array([1.0, 2.0, -2.0]) / 3.0
    gp = goal_params(ci.Target([0, 0, 0], axis=a), DOF)
    basis = np.stack([gp[18:21], gp[21:24], gp[24:27]])  # a, e₁, e₂
    np.testing.assert_allclose(basis[0], a, atol=1e-15)
    np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-12)
    np.testing.assert_array_equal(gp[3:12], np.eye(3).ravel())  # no orientation: identity

    q, qd = np.arange(DOF) * 0.1, -np.arange(DOF) * 0.2
    gp = goal_params(ci.JointTarget(q, qd), DOF)
    np.testing.assert_array_equal(gp[29:29 + DOF], q)
    np.testing.assert_array_equal(gp[29 + DOF:], qd)
    assert not goal_params(ci.JointTarget(q), DOF)[29 + DOF:].any()


@pytest.mark.parametrize("kind", ["full", "position", "axis", "joint"])
def test_rows_vanish_at_a_state_that_meets_the_goal(irb, kind):
    q, qd = state(3)
    target = targets_at(q, qd)[kind]
    spec = goal_spec(target, DOF)
    f, lo, hi, _ = rows_fn(spec, irb)
    val = f(q, qd, goal_params(target, DOF))
    eq = lo == hi
    np.testing.assert_allclose(val[eq], 0.0, atol=1e-7)  # 1e-7: the finite-difference twist
    assert np.all(val[~eq] >= lo[~eq]) and np.all(val[~eq] <= hi[~eq])
    res = residual_fn(spec, irb)(q, qd, goal_params(target, DOF))
    np.testing.assert_allclose(res, 0.0, atol=1e-7)


def test_rows_measure_the_position_and_twist_error(irb):
    q, qd = state(4)
    q2, qd2 = state(5)
    target = targets_at(q, qd)["full"]
    spec = goal_spec(target, DOF)
    f, _, _, lab = rows_fn(spec, irb)
    val = f(q2, qd2, goal_params(target, DOF))
    names = [n for n, _ in lab]
    pos = val[[i for i, n in enumerate(names) if n == "position"]]
    tw = val[[i for i, n in enumerate(names) if n == "twist"]]
    np.testing.assert_allclose(pos, numpy_fk(q2)[:3, 3] - target.position, atol=1e-12)
    np.testing.assert_allclose(tw, numpy_twist(q2, qd2) - target.twist, atol=1e-7)
    R, Rs = numpy_fk(q2)[:3, :3], target.orientation
    E = Rs.T @ R
    vee = 0.5 * np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    np.testing.assert_allclose(val[[i for i, n in enumerate(names) if n == "orientation"]], vee,
                               atol=1e-12)  # fmt: skip


def test_tolerance_rows_are_scaled_to_the_box(irb):
    """With a position tolerance the rows are (p − p*) / (tol/√3) in [−1, 1]."""
    q, qd = state(6)
    T = numpy_fk(q)
    offset = np.array([0.003, -0.002, 0.001])
    target = ci.Target(T[:3, 3] + offset, T[:3, :3], None, None, position_tolerance=0.01)
    spec = goal_spec(target, DOF)
    assert spec.position_tol and not spec.is_full
    f, lo, hi, lab = rows_fn(spec, irb)
    val = f(q, qd, goal_params(target, DOF))
    i = [k for k, (n, _) in enumerate(lab) if n == "position within tolerance"]
    np.testing.assert_allclose(val[i], -offset / (0.01 / np.sqrt(3)), atol=1e-12)
    assert np.all(lo[i] == -1.0) and np.all(hi[i] == 1.0)


def test_goal_errors_full_and_position(irb):
    q, qd = state(7)
    q2, qd2 = state(8)
    ts = targets_at(q, qd)
    T2, tw2 = numpy_fk(q2), numpy_twist(q2, qd2)
    e = goal_errors(irb, ts["full"], q2, qd2)
    assert e.position == pytest.approx(np.linalg.norm(T2[:3, 3] - ts["full"].position), abs=1e-12)
    assert e.rotation == pytest.approx(
        np.linalg.norm(T2[:3, :3] - ts["full"].orientation), abs=1e-12
    )
    assert e.twist == pytest.approx(np.linalg.norm(tw2 - ts["full"].twist), abs=1e-6)
    assert e.worst == max(e.position, e.rotation, e.twist)
    e = goal_errors(irb, ts["position"], q2, qd2)  # angular velocity free
    assert e.rotation == 0.0
    assert e.twist == pytest.approx(np.linalg.norm(tw2[:3] - ts["position"].linear_velocity),
                                    abs=1e-6)  # fmt: skip
    for t in ts.values():
        assert goal_errors(irb, t, q, qd).worst < 1e-6


def test_goal_errors_within_tolerance_are_zero_and_beyond_it_the_excess(irb):
    q, qd = state(9)
    T = numpy_fk(q)
    d = np.array([0.0, 0.02, 0.0])
    t = ci.Target(T[:3, 3] + d, T[:3, :3], None, None, position_tolerance=0.05)
    assert goal_errors(irb, t, q, qd).position == 0.0
    t = ci.Target(T[:3, 3] + d, T[:3, :3], None, None, position_tolerance=0.005)
    assert goal_errors(irb, t, q, qd).position == pytest.approx(0.015, abs=1e-12)
    # rotated by 0.1 rad about the flange z axis, tolerance 0.04 rad: 0.06 rad beyond
    c, s = np.cos(0.1), np.sin(0.1)
    Rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    t = ci.Target(T[:3, 3], T[:3, :3] @ Rz, None, None, orientation_tolerance=0.04)
    assert goal_errors(irb, t, q, qd).rotation == pytest.approx(0.06, abs=1e-9)


def test_goal_errors_axis_and_joint(irb):
    q, qd = state(10)
    q2, qd2 = state(11)
    ts = targets_at(q, qd)
    z2 = numpy_fk(q2)[:3, :3] @ np.array([0.0, 0.0, 1.0])
    e = goal_errors(irb, ts["axis"], q2, qd2)
    assert e.rotation == pytest.approx(np.linalg.norm(z2 - ts["axis"].axis), abs=1e-12)
    # only the angular velocity across the axis counts: a spin about it is free
    tw, a = numpy_twist(q, qd), ts["axis"].axis
    spin = ci.Target(ts["axis"].position, axis=a, linear_velocity=tw[:3],
                     angular_velocity=tw[3:] + 0.7 * a)  # fmt: skip
    assert goal_errors(irb, spin, q, qd).twist < 1e-6
    e = goal_errors(irb, ts["joint"], q2, qd2)
    assert e.position == pytest.approx(np.linalg.norm(q2 - q))
    assert e.twist == pytest.approx(np.linalg.norm(qd2 - qd))
    assert e.rotation == 0.0
    assert goal_errors(irb, ci.JointTarget(q), q2, qd2).twist == 0.0


@pytest.mark.parametrize(
    "spec, dof, match",
    [
        (GoalSpec("full", 5), 5, "fixes 6 pose components but the robot has 5 joints; free some:"
                                 " give axis="),
        (GoalSpec("axis", 4), 4, "fixes 5 pose components.*give the position only"),
        (GoalSpec("position", 2), 2, "the position alone needs 3 joints: give a joint target"
                                     r" \(JointTarget\(q\), 2 values\)"),
        (GoalSpec("full", 4), 4, "robot has 4 joints; free some: give the position only"
                                 r" \(3 constraints\)$"),
        (GoalSpec("full", 2), 2, "robot has 2 joints; free some: even the position alone"),
        (GoalSpec("axis", 2), 2, "fixes 5 pose components.*give a joint target"),
        (GoalSpec("position", 3, angular=True), 3, "fixes 6 twist components but the robot has 3"
                                                   " joints; set angular_velocity=None"),
    ],
)  # fmt: skip
def test_check_counts_refuses_too_many_rows(spec, dof, match):
    with pytest.raises(TargetError, match=match) as info:
        check_counts(spec, dof, "target")
    assert str(info.value).startswith("target: ")


def test_check_counts_accepts_what_fits():
    check_counts(GoalSpec("full", 6), 6, "target")
    check_counts(GoalSpec("axis", 5, angular=False), 5, "target")
    check_counts(GoalSpec("joint", 2, joint_velocity=True), 2, "target")  # joint goals: never


def test_goal_spec_refuses_a_joint_target_of_the_wrong_size():
    with pytest.raises(TargetError, match="expected 6 values"):
        goal_spec(ci.JointTarget(np.zeros(5)), 6)


def test_the_axis_residual_of_stage_1_rules_out_the_reversed_axis(irb):
    """Stage 1's least squares on an axis goal: zero at z = a, |z − a| = 2 at the reversed
    axis z = −a (where the rows e₁·z = e₂·z = 0 also vanish, so they alone let stage 1 end
    with the tool pointing the wrong way)."""
    q, qd = state(4)
    T = numpy_fk(q)
    z = T[:3, :3] @ np.array([1.0, 0.0, 0.0])
    for a, norm in ((z, 0.0), (-z, 2.0)):
        target = ci.Target(T[:3, 3], axis=a, tool_axis=(1, 0, 0), linear_velocity=None,
                           angular_velocity=None)  # fmt: skip
        spec = goal_spec(target, DOF)
        res = residual_fn(spec, irb)(q, qd, goal_params(target, DOF))
        assert np.linalg.norm(res) == pytest.approx(norm, abs=1e-9)
        f, lo, hi, lab = rows_fn(spec, irb)
        val = f(q, qd, goal_params(target, DOF))
        across = [i for i, (name, _) in enumerate(lab) if name == "axis"]
        np.testing.assert_allclose(val[across], 0.0, atol=1e-12)  # blind to the reversal


def test_the_full_pose_residual_of_stage_1_rules_out_a_half_turn(irb):
    """A full pose with a tolerance (not the paper's goal, whose residual is eq. 12): the
    vee rows vanish at R*·Rx(π) too; stage 1's residual does not (|R − R*|/√2 = 2 there)."""
    q, qd = state(5)[0], np.zeros(DOF)  # at rest: the target's twist (zero) is met
    T = numpy_fk(q)
    flip = T[:3, :3] @ np.diag([1.0, -1.0, -1.0])  # a half turn about the tool x axis
    for R, norm in ((T[:3, :3], 0.0), (flip, 2.0)):
        target = ci.Target(T[:3, 3], R, position_tolerance=0.001, orientation_tolerance=0.01)
        spec = goal_spec(target, DOF)
        res = residual_fn(spec, irb)(q, qd, goal_params(target, DOF))
        assert np.linalg.norm(res[:3]) == pytest.approx(0.0, abs=1e-12)  # the position
        assert np.linalg.norm(res) == pytest.approx(norm, abs=1e-9)
        exact = goal_spec(ci.Target(T[:3, 3], R), DOF)
        f, lo, hi, lab = rows_fn(exact, irb)
        val = f(q, qd, goal_params(ci.Target(T[:3, 3], R), DOF))
        rot = [i for i, (name, _) in enumerate(lab) if name == "orientation"]
        np.testing.assert_allclose(val[rot], 0.0, atol=1e-12)  # blind to the half turn
