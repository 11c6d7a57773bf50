"""robot.home: loading a robot whose home cannot be held, or is in collision, warns."""

from __future__ import annotations

import warnings

import numpy as np

import casadi_interp as ci
from casadi_interp.robot.frames import link_frames_np

from .oracles import UR5, pin_q, pin_with_payload


def _model_warnings(fn):
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        out = fn()
    return out, [str(w.message) for w in rec if issubclass(w.category, ci.ModelWarning)]


def test_the_builtins_load_silently():
    for name in ci.list_robots():
        _, msgs = _model_warnings(lambda name=name: ci.load_robot(name))
        assert msgs == [], (name, msgs)


def test_a_payload_the_home_cannot_hold_warns_with_the_joint_and_its_torque():
    """A UR5 URDF arm at the built-in's home carrying 50 kg: the joint named is the worst
    gravity torque ratio by Pinocchio, and the torque given is Pinocchio's."""
    import pinocchio as pin

    robot = ci.load_robot("ur5")
    com, inertia = np.array([0.0, 0.0, 0.05]), np.zeros((3, 3))
    _, msgs = _model_warnings(lambda: robot.with_payload(50.0, com, inertia))
    assert len(msgs) == 1 and "cannot be held" in msgs[0] and "cannot_hold" in msgs[0]
    model, data = pin_with_payload(UR5, robot, 50.0, com, inertia)
    tau = pin.computeGeneralizedGravity(model, data, pin_q(model, robot, robot.home))
    i = int(np.argmax(np.abs(tau) / robot.tau_max))
    assert abs(tau[i]) > robot.tau_max[i]
    assert f"joint {i + 1} ({robot.joint_names[i]!r}) needs" in msgs[0]
    need = float(msgs[0].split("needs ")[1].split(" ")[0])
    assert abs(need - abs(tau[i])) <= 1e-3 * abs(tau[i])
    _, light = _model_warnings(lambda: robot.with_payload(1.0, com, inertia))
    assert light == []


def test_a_home_below_the_floor_warns_naming_the_floor(tmp_path):
    """A URDF's default home is zeros: on a UR5 description that is not the built-in's own
    file (one comment added), its wrist hangs below z = 0 there (link origins by a plain numpy
    FK)."""
    other = tmp_path / "ur5_copy.urdf"
    other.write_text(UR5.read_text() + "\n<!-- a copy -->\n")
    robot, msgs = _model_warnings(lambda: ci.load_robot(other, base="base_link", tip="tool0"))
    np.testing.assert_array_equal(robot.home, np.zeros(6))
    _, origins = link_frames_np(robot, np.zeros((1, 6)))
    assert origins[0, :, 2].min() < 0  # the last wrist origin is below the floor
    assert len(msgs) == 1 and "is in collision" in msgs[0] and "floor" in msgs[0]
    assert "wrist_2_link and floor" in msgs[0]


def test_the_builtins_own_urdf_file_starts_at_the_builtins_home():
    """The UR5's own URDF file (the same SHA-256 as the built-in's), on the built-in's joints,
    starts where load_robot("ur5") does, clear of the floor: no warning."""
    robot, msgs = _model_warnings(lambda: ci.load_robot(UR5))
    builtin = ci.load_robot("ur5")
    np.testing.assert_array_equal(robot.home, builtin.home)
    assert robot.joint_names == builtin.joint_names and msgs == []
    _, origins = link_frames_np(robot, robot.home[None])
    assert origins[0, :, 2].min() > 0
