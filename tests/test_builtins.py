"""Built-in robots (irb120, panda, ur5): Pinocchio oracles, home configurations, plans from home."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp._util import read_toml
from casadi_interp.errors import InputError, ModelError
from casadi_interp.results.serialize import robot_from_dict, robot_to_dict
from casadi_interp.robot.dh import robot_from_toml_dict

from .oracles import DATA as TEST_DATA
from .oracles import UR5, pin_dh, tr

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip package 'pin') is the test oracle")

DATA = resources.files("casadi_interp.robot") / "data"
TOL = 1e-9


def _states(robot, n: int, seed: int):
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
    for _ in range(n):
        yield (rng.uniform(lo, hi), rng.uniform(-2, 2, robot.dof), rng.uniform(-5, 5, robot.dof))


def _max_errors(robot, model, frame: int, n: int = 20, seed: int = 0) -> dict:
    """Max |ours − Pinocchio| of flange pose, Jacobian (world-aligned) and RNEA."""
    data = model.createData()
    err = {"fk": 0.0, "jacobian": 0.0, "rnea": 0.0}
    for q, qd, qdd in _states(robot, n, seed):
        pin.framesForwardKinematics(model, data, q)
        err["fk"] = max(err["fk"], np.abs(robot.fk(q) - data.oMf[frame].homogeneous).max())
        J = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        err["jacobian"] = max(err["jacobian"], np.abs(robot.jacobian(q) - J).max())
        tau = pin.rnea(model, data, q, qd, qdd)
        err["rnea"] = max(err["rnea"], np.abs(robot.inverse_dynamics(q, qd, qdd) - tau).max())
    return err


def test_list_robots_has_the_new_builtins():
    assert {"irb120", "panda", "ur5"} <= set(ci.list_robots())
    assert ci.load_robot("panda").dof == 7 and ci.load_robot("ur5").dof == 6


# ---- ur5: Pinocchio reads the same URDF ------------------------------------------------------
def test_ur5_builtin_matches_pinocchio_from_urdf():
    robot = ci.load_robot("ur5")
    assert (robot.source["base"], robot.source["tip"]) == ("base_link", "tool0")
    with resources.as_file(DATA / "ur5.urdf") as path:
        model = pin.buildModelFromUrdf(str(path))
    assert [model.names[i] for i in range(1, model.njoints)] == list(robot.joint_names)
    # base_link is the root's only child through an identity joint: Pinocchio's world = base
    model.gravity.linear = robot.gravity
    err = _max_errors(robot, model, model.getFrameId("tool0"), n=25, seed=11)
    assert max(err.values()) < TOL, err


def test_ur5_builtin_equals_the_test_file_and_keeps_base_tip():
    builtin = ci.load_robot("ur5")
    urdf = ci.load_robot(UR5, base="base_link", tip="tool0")
    # the same arm, plus the acceleration and jerk limits the built-in states (a URDF has none)
    assert builtin.fingerprint == urdf.with_limits(a_max=5.0, j_max=100.0).fingerprint
    assert np.all(np.isinf(urdf.a_max)) and "ur_moveit_config" in builtin.source["limits"]
    assert (DATA / "LICENSE-example-robot-data").is_file()
    explicit = ci.load_robot("ur5", base="base_link", tip="tool0")
    np.testing.assert_array_equal(explicit.home, builtin.home)
    shorter = ci.load_robot("ur5", base="base_link", tip="wrist_3_link")
    assert shorter.dof == 6 and shorter.source["tip"] == "wrist_3_link"
    assert np.array_equal(shorter.a_max, builtin.a_max)  # per joint, whatever the chain
    with pytest.raises(ModelError, match="unknown tip link 'hand'"):
        ci.load_robot("ur5", tip="hand")
    with pytest.raises(ModelError, match="base/tip apply to URDF robots only"):
        ci.load_robot("panda", tip="x")


# ---- panda: Pinocchio built by hand from the modified-DH rows -------------------------------


def test_panda_matches_pinocchio_built_from_dh_rows():
    with resources.as_file(DATA / "panda.toml") as path:
        data, _ = read_toml(path, "panda", ModelError)
    assert data["convention"] == "modified" and data["angle_unit"] == "rad"
    # Franka's published table, checked here against the file
    a = [r["a"] for r in data["joints"]]
    d = [r["d"] for r in data["joints"]]
    alpha = [r["alpha"] for r in data["joints"]]
    np.testing.assert_allclose(a, [0, 0, 0, 0.0825, -0.0825, 0, 0.088])
    np.testing.assert_allclose(d, [0.333, 0, 0.316, 0, 0.384, 0, 0])
    np.testing.assert_allclose(np.array(alpha) / (np.pi / 2), [0, -1, 1, 1, -1, 1, 1])
    assert np.asarray(data["tool"])[2, 3] == 0.107
    model, flange = pin_dh(data["joints"], "modified", np.eye(4), tr(z=0.107), [0, 0, -9.81])
    robot = ci.load_robot("panda")
    err = _max_errors(robot, model, flange, n=25, seed=5)
    assert max(err.values()) < TOL, err


def test_panda_limits_and_masses():
    robot = ci.load_robot("panda")
    np.testing.assert_allclose(robot.tau_max, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_allclose(robot.q_max[3], -0.0698)
    assert robot.q_min[3] < robot.q_max[3] < 0  # joint 4 never reaches 0
    np.testing.assert_allclose(sum(li.mass for li in robot.links), 16.062132, atol=1e-6)
    assert robot.check() == []  # the identified tensors are physically feasible
    # the "ready" pose: flange 0.307 m in front of the base, 0.59 m up, pointing down
    T = robot.fk(robot.home)
    np.testing.assert_allclose(T[:3, 3], [0.30689, 0, 0.59028], atol=1e-4)
    np.testing.assert_allclose(T[:3, 2], [0, 0, -1], atol=1e-12)


# ---- home configurations ---------------------------------------------------------------------
@pytest.mark.parametrize("name", ci.list_robots())
def test_every_builtin_has_a_home_within_limits(name):
    robot = ci.load_robot(name)
    assert robot.home is not None and robot.home.shape == (robot.dof,)
    assert np.all(robot.q_min <= robot.home) and np.all(robot.home <= robot.q_max)
    assert not robot.home.flags.writeable


def test_home_defaults_to_zeros_only_when_inside_the_limits():
    arm7 = ci.load_robot(TEST_DATA / "arm7_modified_dh.toml")  # joint 4 in [-176, -4] deg
    assert arm7.home is None
    irb = ci.load_robot("irb120")
    np.testing.assert_array_equal(irb.home, np.zeros(6))


def _dh_dict(**top) -> dict:
    row = {"d": 0.1, "a": 0.2, "alpha": 0.0, "q_min": -90.0, "q_max": 90.0, "v_max": 90.0,
           "tau_max": 1.0}  # fmt: skip
    prism = {**row, "type": "prismatic", "q_min": 0.0, "q_max": 0.5, "v_max": 1.0}
    return {"name": "rp", "angle_unit": "deg", "joints": [row, prism], **top}


def test_dh_home_key_uses_angle_unit_for_revolute_joints_only():
    robot = robot_from_toml_dict(_dh_dict(home=[45, 0.25]))
    np.testing.assert_allclose(robot.home, [np.pi / 4, 0.25])
    assert robot.fingerprint == robot_from_toml_dict(_dh_dict()).fingerprint


@pytest.mark.parametrize(
    "home, match",
    [
        ([45], r"home must be an array of 2 numbers"),
        ("45 0", r"home must be an array of 2 numbers"),
        ([45, "x"], r"home\[1\]: expected a number"),
        ([100, 0.1], r"home of joint 1 \('joint1'\) is 1\.74533, outside its limits"),
        ([0, 0.6], r"home of joint 2 \('joint2'\) is 0\.6, outside its limits \[0, 0\.5\]"),
    ],
)
def test_dh_home_errors(home, match):
    with pytest.raises(ModelError, match=match):
        robot_from_toml_dict(_dh_dict(home=home))


# ---- planning from home ------------------------------------------------------------------------
def test_plan_without_q0_starts_at_home():
    robot = ci.load_robot("panda")
    q_goal = robot.home + np.array([0.15, -0.1, 0.1, 0.15, -0.1, 0.1, 0.1])
    target = ci.Target.from_pose(robot.fk(q_goal))
    res = ci.plan(robot, target, 2.0)
    assert res.success, res.message
    np.testing.assert_array_equal(res.trajectory.start[0], robot.home)
    np.testing.assert_array_equal(res.trajectory.start[1:], 0)  # from rest
    T = robot.fk(res.trajectory.state(2.0)[0])
    np.testing.assert_allclose(T[:3, 3], target.position, atol=1e-4)


def test_plan_without_home_and_zero_outside_limits_asks_for_q0():
    robot = ci.robot_from_dh(
        "offset1",
        [{"d": 0.0, "a": 0.5, "alpha": 0.0, "q_min": 0.2, "q_max": 1.0, "v_max": 2.0,
          "tau_max": 10.0}],  # fmt: skip
    )
    assert robot.home is None
    target = ci.Target.from_pose(robot.fk([0.5]))
    with pytest.raises(InputError, match=r"no home configuration .* joint 1 \('joint1'\)"
                       r" \[0\.2, 1\]: pass the start configuration as q0"):  # fmt: skip
        ci.plan(robot, target, 1.0)


def test_home_survives_the_result_json_round_trip():
    for name in ("panda", "ur5"):
        robot = ci.load_robot(name)
        again = robot_from_dict(robot_to_dict(robot))
        np.testing.assert_array_equal(again.home, robot.home)
        assert again.fingerprint == robot.fingerprint


def test_builtins_carry_acceleration_and_jerk_limits_with_their_source():
    """Every built-in has finite a_max and j_max; the Panda's are Franka's published ones."""
    for name in ci.list_robots():
        r = ci.load_robot(name)
        assert np.all(np.isfinite(r.a_max)) and np.all(np.isfinite(r.j_max)), name
    panda = ci.load_robot("panda")
    np.testing.assert_array_equal(panda.a_max, [15, 7.5, 10, 12.5, 15, 20, 20])
    np.testing.assert_array_equal(panda.j_max, [7500, 3750, 5000, 6250, 7500, 10000, 10000])
    with resources.as_file(DATA / "irb120.toml") as path:
        assert "ABB publishes none" in path.read_text()


def test_ur5_minimum_time_keeps_its_acceleration_and_jerk_limits():
    """duration="min" on the built-in UR5: the move keeps |q̈| <= 5 rad/s² and |q⃛| <= 100
    rad/s³ (finite differences of the sampled velocity and acceleration, 0.1 ms apart)."""
    robot = ci.load_robot("ur5")
    p = robot.fk(robot.home)[:3, 3] + [0.1, 0.1, -0.05]
    res = ci.plan(robot, ci.Target(position=p), "min")
    T = res.trajectory.duration
    t = np.linspace(0.0, T, int(T * 1e4) + 1)
    dt = t[1] - t[0]
    acc = np.diff(res.trajectory.velocity(t), axis=0) / dt
    jerk = np.diff(res.trajectory.acceleration(t), axis=0) / dt
    assert np.abs(acc).max() <= 5.0 * (1 + 1e-3)
    assert np.abs(jerk).max() <= 100.0 * (1 + 1e-3)
    assert np.abs(acc).max() > 4.0  # the limit is what bounds T
