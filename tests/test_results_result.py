"""result: JSON round trips (spliced, joint-target, format version 2)."""

from __future__ import annotations

import numpy as np

import casadi_interp as ci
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


def test_lazy_mapping_computes_once_on_first_read_and_acts_as_its_dict():
    import copy
    import pickle

    from casadi_interp.results.result import LazyMapping, _frozen

    made = []
    m = LazyMapping(lambda: made.append(1) or {"a": 1.0, "b": 2.0})
    assert _frozen(m) is m and made == []
    assert m == {"a": 1.0, "b": 2.0} and made == [1]
    assert list(m) == ["a", "b"] and m["b"] == 2.0 and len(m) == 2 and made == [1]
    assert repr(m) == "{'a': 1.0, 'b': 2.0}"
    assert pickle.loads(pickle.dumps(m)) == {"a": 1.0, "b": 2.0}
    assert copy.deepcopy(m) == m


def test_attempt_records_name_their_solver_and_round_trip(tmp_path):
    """Every record of a solver attempt names the engine that ran it ("sqp" for stage 1 and
    the reach SQP); it survives save/load, and a file written before the field existed loads
    with solver "" ."""
    import json

    robot = ci.load_robot("irb120")
    res = ci.plan(robot, ci.paper_target(), 2.0, q0=np.zeros(6))
    assert [a.solver for a in res.attempts][:2] == ["sqp", "sqp"], res.attempts
    res.save(tmp_path / "r.json")
    back = ci.load_result(tmp_path / "r.json")
    assert [a.solver for a in back.attempts] == [a.solver for a in res.attempts]
    d = json.loads((tmp_path / "r.json").read_text())
    for a in d["attempts"]:
        del a["solver"]
    (tmp_path / "old.json").write_text(json.dumps(d))
    old = ci.load_result(tmp_path / "old.json")
    assert [a.solver for a in old.attempts] == [""] * len(res.attempts)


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
