"""seeding: the planner's initial guesses. Stage 1 (eq. 12 at the knots, no IK) ends at the
paper target's pose, checked by plain-numpy FK; the paper seed and the IK seeds steer the chain
from the start to a joint-space goal that reaches the target."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.motion.trajectory import Trajectory
from casadi_interp.planning.attempt import Case

from .oracles import numpy_fk

T = 2.0


@pytest.fixture(scope="module")
def planner():
    return ci.Planner(ci.load_robot("irb120"), solver="sqp")


def test_stage1_end_state_reaches_the_paper_target(planner):
    target, X0 = ci.paper_target(), np.zeros((4, 6))
    end, loss, rep, _ = planner.stage1(target, T, X0)
    assert loss < 1e-10 and rep.iterations > 0
    assert end.shape == (4, 6)
    np.testing.assert_allclose(numpy_fk(end[0]), target.pose, atol=1e-5)
    np.testing.assert_array_equal(end[2:], 0.0)  # derivatives above q̇ zeroed
    # each joint at its nearest turn to the start: within π of it
    assert np.all(np.abs(end[0] - X0[0]) <= np.pi + 1e-9)


def test_paper_and_ik_seeds_steer_to_the_target(planner):
    target, X0 = ci.paper_target(), np.zeros((4, 6))
    case = Case(X0, target, T, planner.spec)
    (x0,), _, rec, why = planner._paper_seed(case, None)
    assert why == "" and rec.success and rec.name.startswith("stage 1")
    assert case.stage1 is not None and planner._paper_seed(case, None)[2] is None  # once a call
    k = planner.spec.intervals
    q_T = Trajectory(T, X0, x0.reshape(k, 6)).knots[-1][0]
    np.testing.assert_allclose(numpy_fk(q_T), target.pose, atol=1e-5)
    guesses, _, _, why = planner._ik_seed(case, None)
    assert why == "" and 1 <= len(guesses) <= 3
    robot = planner.robot
    for g in guesses:
        q = Trajectory(T, X0, g.reshape(k, 6)).knots[-1][0]
        np.testing.assert_allclose(numpy_fk(q), target.pose, atol=1e-6)
        assert np.all(q >= robot.q_min - 1e-9) and np.all(q <= robot.q_max + 1e-9)
    assert planner._previous_seed(case, None) == ([], 0.0, None, None)


def test_a_moving_start_is_seeded_at_the_turn_its_velocity_carries_it_to():
    """A tight UR5 problem from a moving start (a witness plan exists: the controls below, at
    0.885 of the velocity limit): the reachable IK branch ends joint 6 a whole turn ahead in
    the direction it moves, not at the turn nearest its start. Planned, within the limits
    on a 2 kHz grid (plain numpy on the exact polynomial), at the target's pose."""
    robot = ci.load_robot("ur5")
    T = 2.1076097039649255
    X0 = np.array([
        [-0.71966217315688441, -2.2731580908550528, -1.5428246704644581, 0.60569192078795142,
         -1.5177954006607917, 1.2968108281027377],
        [-0.53748096071344920, 0.79081395236135354, -0.12063967166847604, -0.70565615398933601,
         0.23093757044258792, 0.76405736982953165],
        [-0.067468673822071334, 0.51441050146518541, -5.8948145558634704e-05,
         -0.084610613553207023, 0.13603245776661857, 0.56024673869451236],
        [0.24104112414775763, -0.021452055288311157, 0.069188245727067998,
         -0.0013837735368952987, 0.015737911990870865, 0.15344042117301257]])  # fmt: skip
    U = np.array([
        [-0.7694653958699353, -2.223729697678526, -1.3019408144566713, 1.284763544627625,
         1.1844020296361895, 2.6382799202586114],
        [-1.5378685594613817, 3.442360600397592, -0.29284463844141323, 3.2086064271361803,
         -0.8820072083606799, -1.498897363898866],
        [0.5090566147021967, 2.102076724234705, 0.16406683374990277, -1.1932937431797397,
         -2.7333737078328415, -2.8562646867212274],
        [1.024455628563701, 2.017011497139586, -0.16741422568868017, -2.1895298922912287,
         1.7792390320245077, -2.6094122442574905],
        [-1.4532157277983817, 1.265619536564803, -2.2928669546864935, 0.7874120014860788,
         -1.185370117183319, 0.22270941050953594],
        [-0.15427790036419642, 0.4119043044099783, 0.7073529044480908, -1.5455394192058218,
         2.8959273848464355, 1.4797617804901257]])  # fmt: skip
    q1, qd1 = Trajectory(T, X0, U).sample(np.array([T]))[0][:2]
    tw = robot.twist(q1, qd1)
    target = ci.Target.from_pose(robot.fk(q1), tw[:3], tw[3:])
    res = ci.plan(robot, target, T, start=X0)
    assert res.success, res.message
    t = np.linspace(0.0, T, int(2000 * T) + 1)
    S = res.trajectory.sample(t)
    lim = robot.limits
    assert np.all(np.abs(S[:, 1]) <= lim.v_max * (1 + 1e-6))
    assert np.all((S[:, 0] >= lim.q_min - 1e-9) & (S[:, 0] <= lim.q_max + 1e-9))
    qT = res.trajectory.sample(np.array([T]))[0][0]
    np.testing.assert_allclose(robot.fk(qT), target.pose, atol=1e-7)


def test_a_moving_start_adds_stage_1s_end_at_the_turn_ahead_as_a_second_guess(planner):
    """IRB-120, joint 6 (±400°) moving at 3 rad/s towards +: stage 1's end at its nearest turn
    to the start comes first (at rest the only guess), the same end a whole turn ahead —
    nearest q₀ + q̇₀·T/2 — second; both steer to the target's pose (plain-numpy FK). The
    plan takes the first (it is within the limits) and ends within π of the start."""
    robot = planner.robot
    X0 = np.zeros((4, 6))
    X0[1, 5] = 3.0
    q = np.array([0.3, 0.2, -0.3, 0.4, 0.6, -1.0])
    tw = robot.twist(q, np.r_[0.0, 0.0, 0.0, 0.0, 0.0, 0.6])
    target = ci.Target.from_pose(robot.fk(q), tw[:3], tw[3:])
    case = Case(X0, target, T, planner.spec)
    guesses, _, rec, why = planner._paper_seed(case, None)
    assert why == "" and rec.success and len(guesses) == 2
    k = planner.spec.intervals
    ends = [Trajectory(T, X0, g.reshape(k, 6)).knots[-1][0] for g in guesses]
    for e in ends:
        np.testing.assert_allclose(numpy_fk(e), target.pose, atol=1e-5)
    assert abs(ends[0][5] - X0[0, 5]) <= np.pi  # the turn nearest the start
    assert abs(ends[1][5] - (X0[0, 5] + 0.5 * T * X0[1, 5])) <= np.pi  # the turn ahead
    np.testing.assert_allclose(ends[1][5] - ends[0][5], 2 * np.pi, atol=1e-6)
    rest = Case(np.zeros((4, 6)), target, T, planner.spec)
    assert len(planner._paper_seed(rest, None)[0]) == 1
    res = planner.plan(target, T, start=X0)
    assert res.success and abs(res.trajectory.state(T)[0][5] - X0[0, 5]) <= np.pi
