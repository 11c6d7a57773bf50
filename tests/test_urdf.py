"""Tests for casadi_interp.urdf: URDF serial chains against Pinocchio as the oracle."""

from __future__ import annotations

import hashlib
import logging
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.errors import ModelError
from casadi_interp.robot import load_robot
from casadi_interp.robot.urdf import load_urdf

from .oracles import UR5, pin_q, pin_reduced, pin_v

pin = pytest.importorskip("pinocchio", reason="Pinocchio (pip package 'pin') is the test oracle")

TOL = 1e-9

# A tree with everything the loader folds away: a mount link in front of the first moving joint,
# a camera on a fixed joint of a moving link, a fixed joint between two moving joints, a side
# branch on a revolute joint, a prismatic and a continuous joint, unaligned and default axes,
# rotated and off-diagonal inertias, and two fingers (one a mimic) beyond the tip. Meshes refer
# to files that do not exist.
URDF_TREE = """<?xml version="1.0"?>
<robot name="tree_arm">
  <link name="world"/>
  <joint name="world_joint" type="fixed">
    <parent link="world"/><child link="base_link"/>
    <origin xyz="0.1 -0.2 0.3" rpy="0.2 -0.1 0.4"/>
  </joint>
  <link name="base_link">
    <visual><geometry><mesh filename="package://nowhere/base.dae"/></geometry></visual>
    <inertial><mass value="5.0"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="mount_joint" type="fixed">
    <parent link="base_link"/><child link="mount"/>
    <origin xyz="0 0 0.05" rpy="0 0 0.3"/>
  </joint>
  <link name="mount">
    <inertial><mass value="1.0"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="mount"/><child link="link1"/>
    <origin xyz="0.01 0.02 0.1" rpy="0.1 0.2 0.3"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2.5" upper="2.5" velocity="2.0" effort="50"/>
  </joint>
  <link name="link1">
    <collision><geometry><mesh filename="/does/not/exist.stl"/></geometry></collision>
    <inertial>
      <origin xyz="0.02 -0.01 0.15" rpy="0.3 -0.2 0.5"/>
      <mass value="2.5"/>
      <inertia ixx="0.03" iyy="0.025" izz="0.01" ixy="0.001" ixz="-0.002" iyz="0.0015"/>
    </inertial>
  </link>
  <joint name="camera_joint" type="fixed">
    <parent link="link1"/><child link="camera"/>
    <origin xyz="0.05 0.0 0.2" rpy="0 0.7 0"/>
  </joint>
  <link name="camera">
    <inertial>
      <origin xyz="0.01 0.0 0.02" rpy="0.1 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0004" iyy="0.0003" izz="0.0002" ixy="0" ixz="0.00001" iyz="0"/>
    </inertial>
  </link>
  <joint name="j2" type="continuous">
    <parent link="link1"/><child link="link2"/>
    <origin xyz="0.0 0.05 0.3" rpy="-0.4 0.0 0.1"/>
    <axis xyz="0 1 0"/>
    <limit velocity="3.0" effort="30"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.1 0.0 0.0" rpy="0 0 0"/>
      <mass value="1.8"/>
      <inertia ixx="0.004" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0.0005"/>
    </inertial>
  </link>
  <joint name="j2_ext" type="fixed">
    <parent link="link2"/><child link="link2_ext"/>
    <origin xyz="0.25 0.0 0.0" rpy="0 -0.3 0.2"/>
  </joint>
  <link name="link2_ext">
    <inertial>
      <origin xyz="0.02 0.01 0.0" rpy="0.2 0.1 0.0"/>
      <mass value="0.4"/>
      <inertia ixx="0.001" iyy="0.002" izz="0.0015" ixy="0.0001" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="j3" type="prismatic">
    <parent link="link2_ext"/><child link="link3"/>
    <origin xyz="0.0 0.0 0.05" rpy="0 0.5 0"/>
    <axis xyz="1 0 1"/>
    <limit lower="-0.1" upper="0.2" velocity="0.5" effort="200"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.0 0.03 -0.02" rpy="0 0 -0.6"/>
      <mass value="1.1"/>
      <inertia ixx="0.006" iyy="0.005" izz="0.004" ixy="-0.0003" ixz="0.0002" iyz="0.0001"/>
    </inertial>
  </link>
  <joint name="side_joint" type="revolute">
    <parent link="link3"/><child link="sensor_arm"/>
    <origin xyz="0.0 0.1 0.0" rpy="0.5 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/>
  </joint>
  <link name="sensor_arm">
    <inertial>
      <origin xyz="0.05 0 0" rpy="0 0.2 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0005" iyy="0.002" izz="0.002" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="link3"/><child link="link4"/>
    <origin xyz="0.2 0.0 0.0" rpy="0 0 0.9"/>
    <limit lower="-3" upper="3" velocity="4" effort="10"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0.04 0.0 0.0" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0003" iyy="0.0008" izz="0.0008" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="flange_joint" type="fixed">
    <parent link="link4"/><child link="flange"/>
    <origin xyz="0.08 0.0 0.01" rpy="1.5707963267949 0 0"/>
  </joint>
  <link name="flange"/>
  <joint name="finger_joint" type="prismatic">
    <parent link="flange"/><child link="finger"/>
    <origin xyz="0.0 0.02 0.03" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.1" effort="20"/>
  </joint>
  <link name="finger">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.2"/>
      <inertia ixx="0.0001" iyy="0.0001" izz="0.00005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="finger2_joint" type="prismatic">
    <parent link="flange"/><child link="finger2"/>
    <origin xyz="0.0 -0.02 0.03" rpy="0 0 3.14159265358979"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" velocity="0.1" effort="20"/>
    <mimic joint="finger_joint" multiplier="1" offset="0"/>
  </joint>
  <link name="finger2">
    <inertial>
      <origin xyz="0 0 0.025" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.0001" iyy="0.0001" izz="0.00005" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
"""

URDF_TREE_LEAVES = ("camera", "sensor_arm", "finger", "finger2")


def _write(tmp_path: Path, text: str, name: str = "robot.urdf") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _two_link(joint2: str = "", limit1: str = 'lower="-1" upper="1" velocity="1" effort="1"'):
    """A minimal chain base → l1 → l2 whose second joint's XML is ``joint2``."""
    return f"""<robot name="two">
  <link name="base"/><link name="l1"/><link name="l2"/>
  <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
    <limit {limit1}/></joint>
  {joint2}
</robot>"""


# ---------------------------------------------------------------------------------------------
# Pinocchio comparison
# ---------------------------------------------------------------------------------------------


def _compare(path: Path, robot, base: str, tip: str, n: int = 20, seed: int = 0) -> dict:
    """Max |ours − Pinocchio| of FK, Jacobian and RNEA over ``n`` seeded random states."""
    model = pin_reduced(path, robot)
    data = model.createData()
    fb, ft = model.getFrameId(base), model.getFrameId(tip)
    # the base link is fixed in Pinocchio's world: our gravity is [0, 0, -9.81] in base axes
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    R_wb = data.oMf[fb].rotation.copy()
    model.gravity.linear = R_wb @ robot.gravity
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(robot.q_min), robot.q_min, -np.pi)
    hi = np.where(np.isfinite(robot.q_max), robot.q_max, np.pi)
    err = {"fk": 0.0, "jacobian": 0.0, "rnea": 0.0}
    for _ in range(n):
        q = rng.uniform(lo, hi)
        qd = rng.uniform(-2.0, 2.0, robot.dof)
        qdd = rng.uniform(-5.0, 5.0, robot.dof)
        qp = pin_q(model, robot, q)
        pin.framesForwardKinematics(model, data, qp)
        T_ref = (data.oMf[fb].inverse() * data.oMf[ft]).homogeneous
        err["fk"] = max(err["fk"], np.abs(robot.fk(q) - T_ref).max())
        J = pin.computeFrameJacobian(model, data, qp, ft, pin.LOCAL_WORLD_ALIGNED)
        J_ref = np.vstack([R_wb.T @ J[:3], R_wb.T @ J[3:]])
        err["jacobian"] = max(err["jacobian"], np.abs(robot.jacobian(q) - J_ref).max())
        tau_ref = pin.rnea(model, data, qp, pin_v(model, robot, qd), pin_v(model, robot, qdd))
        tau = robot.inverse_dynamics(q, qd, qdd)
        err["rnea"] = max(err["rnea"], np.abs(tau - tau_ref).max())
    return err


@pytest.fixture(scope="module")
def ur5_path() -> Path:
    return UR5


def test_ur5_matches_pinocchio(ur5_path):
    robot = load_urdf(ur5_path, base="base_link", tip="tool0")
    assert robot.name == "ur5"
    assert robot.dof == 6
    assert robot.joint_names == (
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    )
    np.testing.assert_allclose(robot.v_max, [3.15, 3.15, 3.15, 3.2, 3.2, 3.2])
    np.testing.assert_allclose(robot.tau_max, [150, 150, 150, 28, 28, 28])
    np.testing.assert_allclose(robot.q_min[2], -np.pi, atol=1e-9)
    err = _compare(ur5_path, robot, "base_link", "tool0", n=25, seed=1)
    assert max(err.values()) < TOL, err


def test_ur5_source_and_dispatch(ur5_path):
    robot = ci.load_robot(str(ur5_path), base="base_link", tip="tool0")
    src = robot.source
    assert src["kind"] == "urdf"
    assert src["path"] == str(ur5_path.resolve())
    assert src["sha256"] == hashlib.sha256(ur5_path.read_bytes()).hexdigest()
    assert (src["base"], src["tip"]) == ("base_link", "tool0")
    again = load_robot(ur5_path, base="base_link", tip="tool0")
    assert again.fingerprint == robot.fingerprint
    np.testing.assert_array_equal(robot.gravity, [0.0, 0.0, -9.81])


def test_ur5_defaults(ur5_path):
    # the root is "world"; the tree below it has three leaves (ee_link, base, tool0), fixed
    # frames off one serial arm: the default tip is the flange tool0 (REP 199)
    robot = load_urdf(ur5_path)
    assert robot.source["tip"] == "tool0"
    assert robot.source["base"] == "world"
    q = np.random.default_rng(3).uniform(-2, 2, 6)
    ref = load_urdf(ur5_path, base="base_link", tip="tool0")
    np.testing.assert_allclose(robot.fk(q), ref.fk(q), atol=1e-12)  # world_joint is identity
    np.testing.assert_allclose(
        robot.inverse_dynamics(q, q, q), ref.inverse_dynamics(q, q, q), atol=1e-12
    )


@pytest.mark.parametrize("base", ["world", "base_link", "mount", "link1"])
def test_tree_matches_reduced_pinocchio(tmp_path, base):
    path = _write(tmp_path, URDF_TREE)
    robot = load_urdf(path, base=base, tip="flange")
    expected = ["j1", "j2", "j3", "j4"] if base != "link1" else ["j2", "j3", "j4"]
    assert list(robot.joint_names) == expected
    err = _compare(path, robot, base, "flange", n=20, seed=7)
    assert max(err.values()) < TOL, err


def test_tree_structure(tmp_path):
    path = _write(tmp_path, URDF_TREE)
    robot = load_urdf(path, base="world", tip="flange")
    assert robot.name == "tree_arm"
    assert [j.kind for j in robot.joints] == ["revolute", "revolute", "prismatic", "revolute"]
    np.testing.assert_allclose(robot.joints[0].axis, [0, 0.6, 0.8])
    np.testing.assert_allclose(robot.joints[2].axis, np.array([1, 0, 1]) / np.sqrt(2))
    np.testing.assert_allclose(robot.joints[3].axis, [1, 0, 0])  # no <axis>: URDF default
    # continuous: unlimited position; limits otherwise straight from <limit>
    assert robot.q_min[1] == -np.inf and robot.q_max[1] == np.inf
    np.testing.assert_allclose(robot.q_min[[0, 2, 3]], [-2.5, -0.1, -3])
    np.testing.assert_allclose(robot.q_max[[0, 2, 3]], [2.5, 0.2, 3])
    np.testing.assert_allclose(robot.v_max, [2, 3, 0.5, 4])
    np.testing.assert_allclose(robot.tau_max, [50, 30, 200, 10])
    # masses: camera → link1, link2_ext → link2, sensor_arm → link3, fingers → link4;
    # base_link and mount are not moved by any chain joint
    np.testing.assert_allclose(
        [li.mass for li in robot.links], [2.5 + 0.3, 1.8 + 0.4, 1.1 + 0.6, 0.5 + 0.2 + 0.25]
    )
    assert [li.name for li in robot.links] == ["link1", "link2", "link3", "link4"]
    # fixed joints in front of j1 end up in base, the flange joint in tool
    assert not np.allclose(robot.base, np.eye(4))
    np.testing.assert_allclose(robot.tool[:3, 3], [0.08, 0.0, 0.01])


def test_single_leaf_default_tip_and_fk(tmp_path):
    path = _write(
        tmp_path,
        """<robot name="planar2">
  <link name="b"/><link name="l1"/><link name="l2"/><link name="ee"/>
  <joint name="q1" type="revolute"><parent link="b"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" velocity="1" effort="5"/></joint>
  <joint name="q2" type="revolute"><parent link="l1"/><child link="l2"/><axis xyz="0 0 1"/>
    <origin xyz="1 0 0"/><limit lower="-3" upper="3" velocity="1" effort="5"/></joint>
  <joint name="e" type="fixed"><parent link="l2"/><child link="ee"/><origin xyz="0.5 0 0"/></joint>
</robot>""",
    )
    robot = load_urdf(path)
    assert (robot.source["base"], robot.source["tip"]) == ("b", "ee")
    q = np.array([0.3, -0.7])
    x = np.cos(q[0]) + 0.5 * np.cos(q.sum())
    y = np.sin(q[0]) + 0.5 * np.sin(q.sum())
    np.testing.assert_allclose(robot.fk(q)[:3, 3], [x, y, 0], atol=1e-12)
    # massless links: no torque at all
    np.testing.assert_allclose(robot.inverse_dynamics(q, q, q), 0, atol=1e-12)


def test_load_robot_dispatch_tree(tmp_path):
    path = _write(tmp_path, URDF_TREE, "tree.urdf")
    robot = ci.load_robot(path, base="base_link", tip="flange")
    direct = load_urdf(path, base="base_link", tip="flange")
    assert robot.fingerprint == direct.fingerprint
    assert robot.source["path"] == str(path.resolve())
    assert robot.source["sha256"] == hashlib.sha256(URDF_TREE.encode()).hexdigest()
    xml = _write(tmp_path, URDF_TREE, "tree.xml")
    assert load_robot(str(xml), base="base_link", tip="flange").dof == 4


# ---------------------------------------------------------------------------------------------
# Limits: defaults and warnings
# ---------------------------------------------------------------------------------------------


def test_missing_velocity_and_effort_become_inf_with_warning(tmp_path, caplog):
    joint2 = """<joint name="b" type="prismatic"><parent link="l1"/><child link="l2"/>
    <limit lower="0" upper="0.5" velocity="0"/></joint>"""
    path = _write(tmp_path, _two_link(joint2, limit1='lower="-1" upper="1"'))
    with caplog.at_level(logging.WARNING, logger="casadi_interp.robot.urdf"):
        robot = load_urdf(path)
    assert robot.v_max.tolist() == [np.inf, np.inf]
    assert robot.tau_max.tolist() == [np.inf, np.inf]
    text = caplog.text
    assert "'a' has no velocity limit" in text and "'a' has no effort limit" in text
    assert "'b' has no velocity limit" in text and "'b' has no effort limit" in text


def test_continuous_without_limit_element(tmp_path):
    joint2 = '<joint name="b" type="continuous"><parent link="l1"/><child link="l2"/></joint>'
    robot = load_urdf(_write(tmp_path, _two_link(joint2)))
    assert robot.q_min[1] == -np.inf and robot.q_max[1] == np.inf
    assert robot.v_max[1] == np.inf and robot.tau_max[1] == np.inf


# ---------------------------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------------------------


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.urdf"
    with pytest.raises(ModelError, match="does not exist") as ei:
        load_urdf(missing)
    assert str(missing) in str(ei.value)
    with pytest.raises(ModelError, match="does not exist"):
        ci.load_robot(str(missing))


def test_no_moving_joint(tmp_path):
    path = _write(tmp_path, URDF_TREE)
    with pytest.raises(ModelError, match="no moving joints"):
        load_urdf(path, base="world", tip="mount")
    with pytest.raises(ModelError, match="no moving joints"):
        load_urdf(path, base="link1", tip="link1")


@pytest.mark.parametrize("jtype", ["floating", "planar"])
def test_floating_joint_on_chain(tmp_path, jtype):
    joint2 = f'<joint name="free" type="{jtype}"><parent link="l1"/><child link="l2"/></joint>'
    with pytest.raises(ModelError, match=f"joint 'free' .* of type '{jtype}'"):
        load_urdf(_write(tmp_path, _two_link(joint2)), tip="l2")


def test_floating_joint_off_chain_is_locked(tmp_path):
    joint2 = """<joint name="free" type="floating"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 1"/></joint>"""
    text = _two_link(joint2).replace(
        '<link name="l2"/>', '<link name="l2"><inertial><mass value="2"/></inertial></link>'
    )
    robot = load_urdf(_write(tmp_path, text), tip="l1")
    assert robot.links[0].mass == 2.0
    np.testing.assert_allclose(robot.links[0].com, [0, 0, 1])


def test_mimic_joint_on_chain(tmp_path):
    joint2 = """<joint name="b" type="revolute"><parent link="l1"/><child link="l2"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/>
    <mimic joint="a" multiplier="2"/></joint>"""
    with pytest.raises(ModelError, match="joint 'b' .* mimics joint 'a'"):
        load_urdf(_write(tmp_path, _two_link(joint2)))


def test_lower_greater_than_upper(tmp_path):
    path = _write(tmp_path, _two_link(limit1='lower="1.5" upper="-1" velocity="1" effort="1"'))
    with pytest.raises(ModelError, match=r"joint 'a'.*lower=1\.5 upper=-1.*lower <= upper"):
        load_urdf(path, base="base", tip="l1")


def test_revolute_without_limit_element(tmp_path):
    text = _two_link().replace('<limit lower="-1" upper="1" velocity="1" effort="1"/>', "")
    with pytest.raises(ModelError, match="joint 'a' has no <limit>"):
        load_urdf(_write(tmp_path, text), base="base", tip="l1")


def test_negative_velocity_limit(tmp_path):
    path = _write(tmp_path, _two_link(limit1='lower="-1" upper="1" velocity="-2" effort="1"'))
    with pytest.raises(ModelError, match="velocity=-2> must be > 0"):
        load_urdf(path, base="base", tip="l1")


def test_bad_axis(tmp_path):
    joint2 = """<joint name="b" type="revolute"><parent link="l1"/><child link="l2"/>
    <axis xyz="0 0 0"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>"""
    with pytest.raises(ModelError, match="joint 'b'.*non-zero"):
        load_urdf(_write(tmp_path, _two_link(joint2)))


# ---------------------------------------------------------------------------------------------
# Collision elements
# ---------------------------------------------------------------------------------------------

URDF_COLLISION = """<robot name="col">
  <link name="base">
    <collision name="plate"><origin xyz="0 0 -0.01"/><geometry><box size="0.3 0.2 0.02"/></geometry>
    </collision>
  </link>
  <joint name="a" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <link name="l1">
    <collision><origin xyz="0.1 0.2 0.3" rpy="0.1 0.2 0.3"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry></collision>
    <collision><geometry><sphere radius="0.07"/></geometry></collision>
  </link>
  <joint name="f" type="fixed"><parent link="l1"/><child link="l1_cover"/>
    <origin xyz="0 0 0.5" rpy="0.4 0 0"/></joint>
  <link name="l1_cover">
    <collision><origin xyz="0.01 0 0" rpy="0 0.3 0"/>
      <geometry><mesh filename="package://x/cover.stl" scale="0.001 0.001 0.002"/></geometry>
    </collision>
    <collision><geometry><mesh filename="plain.dae"/></geometry></collision>
  </link>
</robot>"""


def _T(xyz=(0, 0, 0), rpy=(0, 0, 0)) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix()
    T[:3, 3] = xyz
    return T


def test_collision_primitives_and_frames(tmp_path):
    robot = load_urdf(_write(tmp_path, URDF_COLLISION), base="base", tip="l1_cover")
    shapes = robot.collision_shapes
    assert [(s.link, s.body, s.kind) for s in shapes] == [
        ("base", -1, "box"),
        ("l1", 0, "cylinder"),
        ("l1", 0, "sphere"),
        ("l1_cover", 0, "mesh"),
        ("l1_cover", 0, "mesh"),
    ]
    box, cyl, sph, mesh, mesh2 = shapes
    assert box.name == "plate" and box.params["size"] == (0.3, 0.2, 0.02)
    np.testing.assert_allclose(box.origin, _T((0, 0, -0.01)), atol=1e-15)
    assert dict(cyl.params) == {"radius": 0.05, "length": 0.4}
    np.testing.assert_allclose(cyl.origin, _T((0.1, 0.2, 0.3), (0.1, 0.2, 0.3)), atol=1e-15)
    assert dict(sph.params) == {"radius": 0.07}
    np.testing.assert_array_equal(sph.origin, np.eye(4))
    # a link on a fixed joint: its shapes move into the body frame of joint 'a'
    assert mesh.params["filename"] == "package://x/cover.stl"
    assert mesh.params["scale"] == (0.001, 0.001, 0.002)
    np.testing.assert_allclose(
        mesh.origin, _T((0, 0, 0.5), (0.4, 0, 0)) @ _T((0.01, 0, 0), (0, 0.3, 0)), atol=1e-15
    )
    assert mesh2.params["scale"] == (1.0, 1.0, 1.0)  # URDF's default
    # read-only, and not part of the fingerprint
    with pytest.raises(ValueError):
        cyl.origin[0, 0] = 2.0
    with pytest.raises(TypeError):
        cyl.params["radius"] = 1.0
    bare = load_urdf(
        _write(tmp_path, re.sub(r"<collision.*?</collision>", "", URDF_COLLISION, flags=re.S),
               "bare.urdf"),
        base="base", tip="l1_cover",
    )  # fmt: skip
    assert bare.collision_shapes == () and bare.fingerprint == robot.fingerprint


def test_collision_world_pose_from_fk(tmp_path):
    """Body frame of joint i = its joint frame after the motion: FK of a one-joint chain whose
    tip is the link itself places the sphere at the link origin."""
    robot = load_urdf(_write(tmp_path, URDF_COLLISION), base="base", tip="l1")
    sph = robot.collision_shapes[2]
    q = np.array([0.3])
    np.testing.assert_allclose(robot.fk(q) @ sph.origin, robot.fk(q), atol=1e-12)


def test_ur5_collision_meshes(ur5_path):
    robot = load_urdf(ur5_path, base="base_link", tip="tool0")
    kinds = {s.kind for s in robot.collision_shapes}
    assert kinds <= {"mesh", "box", "cylinder", "sphere"} and robot.collision_shapes
    assert {s.body for s in robot.collision_shapes} <= set(range(-1, 6))


# ---------------------------------------------------------------------------------------------
# The parser's own messages
# ---------------------------------------------------------------------------------------------




def continuous_ur5(tmp_path: Path) -> Path:
    """The UR5 URDF with every arm joint continuous (no position limits)."""
    text = (Path(__file__).parent / "data" / "ur5.urdf").read_text()
    text = text.replace('type="revolute"', 'type="continuous"')
    text = re.sub(r'\s(lower|upper)="[^"]*"', "", text)
    return _write(tmp_path, text, "ur5_continuous.urdf")


def test_continuous_joints_plan_without_a_numpy_warning(tmp_path):
    """inf ranges: no RuntimeWarning anywhere (an error under -W error), fixed T and "min";
    the plan reaches the target (checked by FK)."""
    robot = load_robot(continuous_ur5(tmp_path), base="base_link", tip="tool0")
    assert np.all(np.isinf(robot.q_min)) and np.all(np.isinf(robot.q_max))
    target = ci.Target((0.4, 0.1, 0.4), rpy=(np.pi, 0, 0))
    q0 = [0, -1.5, 1.5, -1.5, -1.5, 0]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for T in (2.0, "min"):
            res = ci.plan(robot, target, T, q0=q0, max_duration=3.0)
            assert res.success
            pose = robot.fk(res.trajectory.position(res.duration)[0])
            np.testing.assert_allclose(pose[:3, 3], target.position, atol=1e-6)
