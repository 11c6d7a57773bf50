"""results.serialize: a result's and a robot's JSON form round-trips exactly, and a file
that is no result is refused with its name."""

from __future__ import annotations

import json

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.errors import InputError
from casadi_interp.results.serialize import (
    SCHEMA,
    read_result_file,
    result_to_dict,
    robot_from_dict,
    robot_to_dict,
)
from casadi_interp.viewer import plan_scene


def test_joint_target_result_round_trips(tmp_path):
    """A plan to a JointTarget saves and loads (target_from_dict), exactly."""
    robot = ci.load_robot("irb120")
    res = ci.plan(robot, ci.JointTarget(q=[0.3, 0.2, -0.1, 0.0, 0.4, 0.1]), 1.5)
    res.save(tmp_path / "j.json")
    back = ci.load_result(tmp_path / "j.json")
    assert isinstance(back.target, ci.JointTarget)
    np.testing.assert_array_equal(back.target.q, res.target.q)
    assert back.trajectory == res.trajectory


def test_a_result_records_its_via_points_and_workspace_and_reads_them_back(tmp_path):
    """result.json keeps the via-points and the workspace a plan was made in; the loaded
    result has them (so a figure or a re-plan from the file sees the obstacles), and the
    summary states the least distance to each obstacle and to the floor, which the dense
    check's independent distances (``clearance``) give."""
    robot = ci.load_robot("irb120")
    obs = (ci.Sphere((-0.4, -0.4, 0.3), 0.05), ci.Box((0.0, -0.5, 0.2), (0.1, 0.1, 0.1)))
    via = (ci.Waypoint(1.0, q=[0.2, 0.1, 0.0, 0.0, 0.3, 0.0]),)
    res = ci.plan(robot, ci.JointTarget(q=[0.3, 0.2, -0.1, 0.0, 0.4, 0.1]), 2.0, via=via,
                  obstacles=obs, floor=True, clearance=0.02)  # fmt: skip
    assert res.success and [w.time for w in res.via] == [1.0]
    assert all(a is b for a, b in zip(res.workspace["obstacles"], obs, strict=True))
    assert res.workspace["floor"] is True
    res.save(tmp_path / "w.json")
    back = ci.load_result(tmp_path / "w.json")
    assert [w.time for w in back.via] == [1.0]
    np.testing.assert_array_equal(back.via[0].target.q, via[0].target.q)
    b_sph, b_box = back.workspace["obstacles"]
    np.testing.assert_array_equal(b_sph.center, obs[0].center)
    np.testing.assert_array_equal(b_box.size, obs[1].size)
    assert back.workspace["clearance"] == 0.02 and back.workspace["floor"] is True
    line = next(s for s in res.summary().splitlines() if s.startswith("least distance"))
    assert "clearance 0.02 m required" in line
    for key, label in (("obstacle 0", "obstacle 0 (sphere)"), ("obstacle 1", "obstacle 1 (box)"),
                       ("floor", "floor")):  # fmt: skip
        assert res.clearance[key] >= 0.02 - 1e-9
        assert f"{label} {res.clearance[key]:.4g} m" in line
    assert "below the base plane" not in res.summary()  # the floor was planned with
    assert back.summary() == res.summary()
    scene = plan_scene(back)  # the page of a loaded result draws them too
    assert len(scene["via"]) == 1 and [o["kind"] for o in scene["obstacles"]] == ["sphere", "box"]


def test_a_robot_with_a_tool_and_payload_round_trips_through_its_dict():
    """Every field robot_to_dict writes comes back: joints, links, limits, tool, home; the
    fingerprint (a hash of the description) is the same."""
    robot = ci.load_robot("ur5").with_payload(1.5, [0.0, 0.0, 0.05]).with_tool(np.eye(4))
    back = robot_from_dict(json.loads(json.dumps(robot_to_dict(robot))))
    assert back.fingerprint == robot.fingerprint and back.name == robot.name
    np.testing.assert_array_equal(back.limits.tau_max, robot.limits.tau_max)
    np.testing.assert_array_equal(back.tool, robot.tool)
    q = np.array([0.1, -0.5, 0.4, 0.2, -0.3, 0.6])
    np.testing.assert_array_equal(back.fk(q), robot.fk(q))


def test_a_file_that_is_no_result_is_refused_with_its_name(tmp_path):
    bad = tmp_path / "other.json"
    bad.write_text(json.dumps({"schema": "something-else"}))
    with pytest.raises(InputError, match=rf"other.json.*not a casadi-interp result .*{SCHEMA}"):
        read_result_file(bad)
    (tmp_path / "broken.json").write_text("{")
    with pytest.raises(InputError, match="broken.json.*not valid JSON"):
        ci.load_result(tmp_path / "broken.json")
    with pytest.raises(InputError, match="missing.json.*cannot read"):
        ci.load_result(tmp_path / "missing.json")


def test_a_wire_dict_leaves_an_unread_clearance_report_unread():
    """result_to_dict(wire=True), a batch worker's answer: no robot; a clearance report nobody
    read goes as its recipe (the dense check's exact distances), unread; once read, as itself."""
    robot = ci.load_robot("irb120")
    res = ci.plan(robot, ci.paper_target(), 2.0)
    d = result_to_dict(res, wire=True)
    assert "robot" not in d and d["clearance"] == {} and res.clearance.pending
    assert d["clearance_recipe"] == {}  # no workspace given: no exact distances
    full = dict(res.clearance)
    d = result_to_dict(res, wire=True)
    assert "clearance_recipe" not in d and d["clearance"] == full and "floor" in full
    assert "robot" in result_to_dict(res)
