"""robot.derived: Robot.with_payload against Pinocchio, Robot.with_tool's FK, their validation
and records."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.results.serialize import robot_from_dict, robot_to_dict
from casadi_interp.robot.urdf import load_urdf

from .oracles import UR5, pin_q, pin_v, pin_with_payload

pin = pytest.importorskip("pinocchio")


def _ur5():
    return load_urdf(UR5, base="base_link", tip="tool0")


@pytest.mark.parametrize("point_mass", [False, True])
def test_payload_torques_match_pinocchio(point_mass):
    """with_payload: RNEA torques equal Pinocchio's with the payload as an extra inertia."""
    rng = np.random.default_rng(7)
    robot = _ur5()
    mass, com = 2.5, np.array([0.02, -0.03, 0.08])
    A = rng.normal(size=(3, 3))
    inertia = None if point_mass else 0.01 * (A @ A.T + np.eye(3))
    loaded = robot.with_payload(mass, com, inertia)
    model, data = pin_with_payload(UR5,
        robot, mass, com, np.zeros((3, 3)) if point_mass else inertia
    )
    worst = 0.0
    for _ in range(20):
        q = rng.uniform(-np.pi, np.pi, robot.dof)
        qd = rng.uniform(-2, 2, robot.dof)
        qdd = rng.uniform(-5, 5, robot.dof)
        ref = pin.rnea(model, data, pin_q(model, robot, q), pin_v(model, robot, qd),
                       pin_v(model, robot, qdd))  # fmt: skip
        worst = max(worst, np.abs(loaded.inverse_dynamics(q, qd, qdd) - ref).max())
    assert worst < 1e-9
    # and the payload changes them: the test is not vacuous
    q = rng.uniform(-1, 1, robot.dof)
    assert np.abs(loaded.gravity_torque(q) - robot.gravity_torque(q)).max() > 0.1


def test_payload_records_and_fingerprint():
    robot = _ur5()
    loaded = robot.with_payload(1.0, [0, 0, 0.05])
    assert loaded.fingerprint != robot.fingerprint
    assert loaded.source["path"] == robot.source["path"]
    assert loaded.source["added"][-1] == {
        "kind": "payload",
        "mass": 1.0,
        "com": [0.0, 0.0, 0.05],
        "inertia": None,
    }
    assert loaded.links[-1].mass == pytest.approx(robot.links[-1].mass + 1.0)
    assert robot.with_payload(0.0, [0, 0, 0]).fingerprint == robot.fingerprint


@pytest.mark.parametrize(
    "args, field",
    [((-1.0, [0, 0, 0]), "mass"), ((float("nan"), [0, 0, 0]), "mass"),
     ((1.0, [0, 0]), "com"), ((1.0, [0, 0, np.inf]), "com"),
     ((1.0, [0, 0, 0], [[1, 0.1, 0], [0, 1, 0], [0, 0, 1]]), "inertia"),
     ((1.0, [0, 0, 0], np.diag([1.0, -1.0, 1.0])), "inertia"),
     ((1.0, [0, 0, 0], np.eye(2)), "inertia")],
)  # fmt: skip
def test_payload_refused(args, field):
    with pytest.raises(ci.ModelError, match=f"payload {field}"):
        _ur5().with_payload(*args)


def test_with_tool_fk_is_fk_times_T():
    """with_tool(T): FK = FK @ T, the Jacobian follows the TCP, a record is kept."""
    rng = np.random.default_rng(3)
    robot = _ur5()
    c, s = np.cos(0.3), np.sin(0.3)
    T = np.array([[c, -s, 0, 0.01], [s, c, 0, -0.02], [0, 0, 1, 0.15], [0, 0, 0, 1.0]])
    tcp = robot.with_tool(T)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, robot.dof)
        np.testing.assert_allclose(tcp.fk(q), robot.fk(q) @ T, atol=1e-12)
        J, J0 = tcp.jacobian(q), robot.jacobian(q)
        r = robot.fk(q)[:3, :3] @ T[:3, 3]
        np.testing.assert_allclose(J[:3], J0[:3] - np.cross(r, J0[3:].T).T, atol=1e-12)
    assert tcp.fingerprint != robot.fingerprint
    assert tcp.source["added"][-1]["kind"] == "tool"
    both = tcp.with_payload(1.0, [0, 0, 0])  # com at the TCP: tool transform applied
    q = rng.uniform(-1, 1, robot.dof)
    ref = robot.with_payload(1.0, T[:3, 3]).gravity_torque(q)
    np.testing.assert_allclose(both.gravity_torque(q), ref, atol=1e-10)
    assert [a["kind"] for a in both.source["added"]] == ["tool", "payload"]


@pytest.mark.parametrize(
    "T, what",
    [(np.eye(3), "shape"), (np.diag([1.0, 1, -1, 1]), "rotation"),
     (np.full((4, 4), np.nan), "non-finite")],
)  # fmt: skip
def test_with_tool_refused(T, what):
    with pytest.raises(ci.ModelError, match="tool transform"):
        _ur5().with_tool(T)


def test_derived_robot_round_trips_through_json():
    robot = _ur5().with_tool(np.eye(4)).with_payload(0.5, [0, 0, 0.1])
    back = robot_from_dict(robot_to_dict(robot))
    assert back.fingerprint == robot.fingerprint
