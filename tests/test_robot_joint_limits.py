"""robot.joint_limits: a ROS-style joint_limits.yaml overrides the UR5 URDF's limits by joint
name (has_* flags gate each value), and bad files raise ModelError naming what is wrong."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

import casadi_interp as ci

from .oracles import UR5

pytest.importorskip("yaml")

YAML = """\
# ROS (ros_control / MoveIt) joint_limits.yaml
joint_limits:
  shoulder_pan_joint:
    has_velocity_limits: true
    max_velocity: 2.0
    has_acceleration_limits: true
    max_acceleration: 8.0
    has_jerk_limits: true
    max_jerk: 400.0
    has_effort_limits: true
    max_effort: 120.0
  elbow_joint:
    has_position_limits: true
    min_position: -2.5
    max_position: 2.5
    has_acceleration_limits: true
    max_acceleration: 6.0
    has_deceleration_limits: false
  wrist_3_joint:
    has_velocity_limits: false
    max_velocity: 0.01        # ignored: its flag is false
    has_acceleration_limits: true
    max_acceleration: 12
"""


def _write(tmp_path, text, name="joint_limits.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_yaml_overrides_the_urdf_limits(tmp_path):
    urdf = ci.load_robot(UR5, tip="tool0")
    robot = ci.load_robot(UR5, tip="tool0", joint_limits=_write(tmp_path, YAML))
    inf = math.inf
    assert robot.v_max.tolist() == [2.0, *urdf.v_max[1:]]
    assert robot.a_max.tolist() == [8.0, inf, 6.0, inf, inf, 12.0]
    assert robot.j_max.tolist() == [400.0, inf, inf, inf, inf, inf]
    assert robot.tau_max.tolist() == [120.0, *urdf.tau_max[1:]]
    assert robot.q_min[2] == -2.5 and robot.q_max[2] == 2.5
    assert np.array_equal(np.delete(robot.q_min, 2), np.delete(urdf.q_min, 2))
    assert robot.source["joint_limits"]["sha256"]
    assert robot.source["kind"] == "urdf" and robot != urdf
    # the built-in ur5 takes the same file
    builtin = ci.load_robot("ur5", joint_limits=_write(tmp_path, YAML))
    base = ci.load_robot("ur5").a_max  # the built-in's own, where the file gives none
    assert builtin.a_max.tolist() == [8.0, base[1], 6.0, base[3], base[4], 12.0]
    assert np.array_equal(builtin.home, ci.load_robot("ur5").home)


@pytest.mark.parametrize(
    "text, words",
    [
        ("joint_limits:\n  shoulder_pan:\n    has_velocity_limits: true\n    max_velocity: 1\n"
         "  wrist_4_joint: {}\n",
         ["shoulder_pan", "wrist_4_joint", "not joints", "shoulder_pan_joint", "wrist_3_joint"]),
        ("joint_limits:\n  elbow_joint:\n    has_acceleration_limits: true\n",
         ["elbow_joint", "max_acceleration is missing"]),
        ("joint_limits:\n  elbow_joint:\n    has_jerk_limits: true\n    max_jerk: fast\n",
         ["elbow_joint.max_jerk", "'fast'"]),
        ("joint_limits:\n  elbow_joint:\n    has_jerk_limits: true\n    max_jerk: -3\n",
         ["j_max", "elbow_joint", "-3", "> 0"]),
        ("joint_limits:\n  elbow_joint:\n    has_position_limits: true\n    min_position: 1\n"
         "    max_position: -1\n", ["elbow_joint", "q_min = 1", "q_max = -1"]),
        ("joint_limits:\n  elbow_joint:\n    max_accel: 3\n", ["unknown key", "max_accel"]),
        ("joint_limits:\n  elbow_joint:\n    has_velocity_limits: yes please\n",
         ["has_velocity_limits", "true or false"]),
        ("limits: {}\n", ["joint_limits:"]),
        ("joint_limits: [1, 2\n", ["not valid YAML"]),
    ],
)  # fmt: skip
def test_bad_yaml_raises_model_error(tmp_path, text, words):
    with pytest.raises(ci.ModelError) as e:
        ci.load_robot(UR5, tip="tool0", joint_limits=_write(tmp_path, text))
    msg = str(e.value)
    assert "joint_limits" in msg
    for w in words:
        assert w in msg, (w, msg)


def test_missing_file_is_a_model_error(tmp_path):
    with pytest.raises(ci.ModelError, match="cannot read"):
        ci.load_robot(UR5, tip="tool0", joint_limits=tmp_path / "nope.yaml")


def test_without_pyyaml_says_how_to_install(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "yaml", None)  # import yaml now raises ModuleNotFoundError
    with pytest.raises(ci.InputError, match="pip install pyyaml"):
        ci.load_robot(UR5, tip="tool0", joint_limits=_write(tmp_path, YAML))


def test_plan_honours_yaml_acceleration_limit(tmp_path):
    """The yaml's a_max binds in a plan: |q̈| stays within it on a fine grid (finite
    differences of the sampled velocity, independent of the library's own acceleration)."""
    text = "joint_limits:\n" + "".join(
        f"  {nm}:\n    has_acceleration_limits: true\n    max_acceleration: 0.8\n"
        for nm in ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint")
    )
    robot = ci.load_robot("ur5", joint_limits=_write(tmp_path, text))
    p = robot.fk(robot.home)[:3, 3] + [0.15, 0.1, -0.1]
    t = np.linspace(0.0, 1.5, 3001)
    peaks = []
    for r in (ci.load_robot("ur5"), robot):
        res = ci.plan(r, ci.Target(position=p), duration=1.5, raise_on_failure=False)
        assert res.success, res.message
        a_fd = np.diff(res.trajectory.velocity(t), axis=0) / np.diff(t)[:, None]
        peaks.append(np.abs(a_fd[:, :3]).max())
    assert peaks[1] <= 0.8 * (1 + 1e-3)
    assert peaks[0] > 1.0  # without the file the plan goes beyond it: the limit binds


def test_position_limits_and_the_home(tmp_path):
    """A URDF's default home (zeros) is re-decided under the file's position limits; a stated
    home (the built-in UR5's) outside them is a ModelError naming the joint."""
    text = ("joint_limits:\n  elbow_joint:\n    has_position_limits: true\n"
            "    min_position: 0.5\n    max_position: 2.5\n")  # fmt: skip
    copy = tmp_path / "ur5_copy.urdf"  # not the built-in's own file: its home is zeros
    copy.write_text(UR5.read_text() + "\n<!-- a copy -->\n")
    robot = ci.load_robot(copy, tip="tool0", joint_limits=_write(tmp_path, text))
    assert robot.q_min[2] == 0.5 and robot.home is None  # zeros are outside: no default home
    text = text.replace("0.5", "-0.5").replace("2.5", "1.0")
    assert ci.load_robot(copy, tip="tool0", joint_limits=_write(tmp_path, text)).home is not None
    text = ("joint_limits:\n  elbow_joint:\n    has_position_limits: true\n"
            "    min_position: -1.0\n    max_position: 1.0\n")  # fmt: skip
    with pytest.raises(ci.ModelError, match="elbow_joint.*home"):
        ci.load_robot("ur5", joint_limits=_write(tmp_path, text))  # its home has q3 = pi/2
