"""robot.ik (Robot.ik over robot.ik.ik_solutions): every returned configuration reaches the pose
by an independent FK (the numpy DH oracle for the IRB-120, Pinocchio for the UR5 URDF), is within
the limits, comes nearest to q_ref first, and the configuration the pose came from is among
them (up to whole turns); no solution is an empty (0, dof) array; bad poses raise InputError."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci

from .oracles import UR5, numpy_fk, pin_q, pin_reduced


def _wrap(d):
    return (d + np.pi) % (2 * np.pi) - np.pi


def _check(robot, fk_ref, seed, n=6):
    rng = np.random.default_rng(seed)
    lo, hi = np.maximum(robot.q_min, -np.pi), np.minimum(robot.q_max, np.pi)
    for _ in range(n):
        q = rng.uniform(lo, hi)
        T = fk_ref(q)
        sols = robot.ik(T)
        assert sols.ndim == 2 and sols.shape[1] == robot.dof and len(sols) >= 1
        for s in sols:
            assert np.abs(fk_ref(s) - T).max() < 1e-9
            assert np.all(s >= robot.q_min) and np.all(s <= robot.q_max)
        # the original, or the same angles up to whole turns, is one of them
        assert min(np.abs(_wrap(s - q)).max() for s in sols) < 1e-6
        dist = np.linalg.norm(sols - robot.home, axis=1)
        assert np.all(np.diff(dist) >= -1e-12)  # nearest to q_ref (home) first
        # a given q_ref changes the order: q itself comes first
        near = robot.ik(T, q_ref=q)
        assert np.abs(_wrap(near[0] - q)).max() < 1e-6


def test_irb120_ik_against_numpy_dh_oracle():
    _check(ci.load_robot("irb120"), numpy_fk, seed=3)


def test_ur5_ik_against_pinocchio():
    pin = pytest.importorskip("pinocchio")
    robot = ci.load_robot(UR5, base="base_link", tip="tool0")
    model = pin_reduced(UR5, robot)
    data = model.createData()
    tip, base = model.getFrameId("tool0"), model.getFrameId("base_link")

    def fk(q):
        pin.framesForwardKinematics(model, data, pin_q(model, robot, q))
        return data.oMf[base].inverse().homogeneous @ data.oMf[tip].homogeneous

    _check(robot, fk, seed=4)


def test_ik_of_an_unreachable_pose_is_empty():
    robot = ci.load_robot("irb120")
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.0, 0.5]  # 2 m away: beyond the 0.58 m reach
    sols = robot.ik(T)
    assert sols.shape == (0, 6)


def test_ik_respects_narrowed_limits():
    """A pose with elbow branches at q3 = 1.0 and 1.77: with joint 3's upper limit at 1.5 the
    solutions are exactly the full robot's with q3 <= 1.5 (the others are gone)."""
    robot = ci.load_robot("irb120")
    T = robot.fk([0.2, -0.2, 1.0, 1.0, 0.4, 0.3])
    full = robot.ik(T)
    q_max = robot.q_max.copy()
    q_max[2] = 1.5
    narrow = robot.with_limits(q_max=q_max).ik(T)
    kept = full[full[:, 2] <= 1.5]
    assert len(narrow) == len(kept) >= 1 and len(full) > len(kept)
    for s in kept:
        assert min(np.abs(s - t).max() for t in narrow) < 1e-6


@pytest.mark.parametrize(
    "pose, words",
    [
        (np.eye(3), ["pose", "(4, 4)", "(3, 3)"]),
        ("home", ["pose", "'home'"]),
        (np.diag([1.0, 1.0, np.nan, 1.0]), ["pose[2, 2]", "nan", "finite"]),
        (np.diag([1.0, 1.0, -1.0, 1.0]), ["not a rotation", "det"]),
        (np.diag([2.0, 1.0, 1.0, 1.0]), ["not a rotation"]),
        (np.r_[np.eye(4)[:3], [[0, 0, 1, 1]]], ["last row"]),
    ],
)
def test_ik_rejects_bad_poses(pose, words):
    robot = ci.load_robot("irb120")
    with pytest.raises(ci.InputError) as e:
        robot.ik(pose)
    for w in words:
        assert w in str(e.value), (w, str(e.value))
    with pytest.raises(ci.InputError, match="q_ref"):
        robot.ik(np.eye(4), q_ref=[0.0, 1.0])


def test_a_5_joint_arm_with_an_off_axis_tool_finds_its_axis_goals():
    """Position + tool axis (the tool's x axis, an offset tool) on a 5-joint arm: IK solves
    the 5 numbers the goal fixes (not 6, which pin the roll the arm cannot hold while turning
    the axis) and finds the witness's solution set on every seeded target; each solution's
    pose is checked by the arm's numpy FK."""
    from pathlib import Path

    from casadi_interp.robot.ik import ik_solutions

    arm = ci.load_robot(Path(__file__).parent / "data" / "arm5.urdf")
    tool = np.eye(4)
    tool[:3, 3] = [0.05, 0.0, 0.1]
    arm = arm.with_tool(tool)
    ta = np.array([1.0, 0.0, 0.0])
    rng = np.random.default_rng(11)
    for _ in range(8):
        q = rng.uniform(0.7 * arm.q_min, 0.7 * arm.q_max)
        F = arm.fk(q)
        target = ci.Target(position=F[:3, 3], axis=F[:3, :3] @ ta, tool_axis=ta)
        sols = ik_solutions(arm, target, np.random.default_rng(7), q_ref=np.zeros(5))
        assert sols
        for s in sols:
            Fs = arm.fk(s)
            np.testing.assert_allclose(Fs[:3, 3], target.position, atol=1e-8)
            np.testing.assert_allclose(Fs[:3, :3] @ ta, target.axis, atol=1e-8)


def test_stalled_starts_are_dropped_not_iterated(monkeypatch, irb120):
    """A pose 3 m out of reach: every start stalls (its error stops falling), so the damped
    least squares ends long before its 150 iterations instead of iterating 65 hopeless starts,
    and finds nothing; a reachable pose is still solved (to the independent DH oracle)."""
    from casadi_interp.robot import ik

    sizes: list[int] = []
    real = ik.flange_jacobian_np

    def counting(robot, Q):
        sizes.append(len(Q))
        return real(robot, Q)

    monkeypatch.setattr(ik, "flange_jacobian_np", counting)
    far = ik.PoseGoal(np.array([3.0, 0.0, 0.5]), np.eye(3))
    assert ik.ik_solutions(irb120, far) == []
    assert len(sizes) < 60  # iterations (+1 final evaluation), against 151 without the rule
    q = np.array([0.3, -0.4, 0.5, 0.2, 0.6, -0.3])
    T = numpy_fk(q)
    sols = ik.ik_solutions(irb120, ik.PoseGoal(T[:3, 3], T[:3, :3]), q_ref=q)
    assert sols and np.abs(numpy_fk(sols[0]) - T).max() < 1e-9
