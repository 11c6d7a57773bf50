"""The plan scene's numbers against independent references: the flange poses against Pinocchio,
the capsules posed by the page's own rule against the collision checker's world capsules, the
limit ratios against Pinocchio's torques and the limits, obstacle and target encodings."""

from __future__ import annotations

import json

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.collision import capsules_world
from casadi_interp.errors import InputError
from casadi_interp.results.result import result_from_dict
from casadi_interp.results.serialize import result_to_dict
from casadi_interp.rotation import rpy_to_matrix
from casadi_interp.viewer.scene import obstacle_dict, plan_scene, quat_xyzw, sample_count

from .oracles import PinIRB120


def quat_matrix(q) -> np.ndarray:
    """Rotation of a quaternion (x, y, z, w) — written out here, not the library's."""
    x, y, z, w = np.asarray(q, float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip


@pytest.fixture(scope="module")
def scene(planned_irb120):
    return plan_scene(planned_irb120)


def test_samples_span_the_plan_and_joint_values_are_the_trajectory(scene, planned_irb120):
    t = np.array(scene["t"])
    T = planned_irb120.duration
    assert t[0] == 0.0 and t[-1] == T and len(t) == sample_count(T) == 201
    assert np.all(np.diff(t) > 0)
    np.testing.assert_allclose(scene["q"], planned_irb120.trajectory.position(t), atol=1e-6)


def test_flange_poses_match_pinocchio(scene):
    pin = PinIRB120()
    for k in (0, 57, 133, 200):
        T, _ = pin.pose_twist(np.array(scene["q"][k]), np.zeros(6))
        f = np.array(scene["flange"][k])
        np.testing.assert_allclose(f[:3], T[:3, 3], atol=2e-6)
        np.testing.assert_allclose(quat_matrix(f[3:]), T[:3, :3], atol=5e-6)
    T0, _ = pin.pose_twist(np.array(scene["q"][0]), np.zeros(6))
    np.testing.assert_allclose(quat_matrix(scene["start"][3:]), T0[:3, :3], atol=5e-6)


def test_quaternions_are_unit_and_continuous(scene):
    Q = np.array(scene["links"])[..., 3:]
    np.testing.assert_allclose(np.linalg.norm(Q, axis=-1), 1.0, atol=1e-5)
    assert np.all(np.sum(Q[1:] * Q[:-1], axis=-1) > 0)  # neighbours interpolate the short way


def test_capsules_posed_as_the_page_does_match_the_world_capsules(scene, planned_irb120):
    robot = planned_irb120.robot
    ks = [0, 100, 200]
    world = capsules_world(robot, robot.collision_model(), np.array(scene["q"])[ks])
    for i, caps in enumerate(scene["capsules"]):
        for c, (a, b, r) in zip(caps, world[i]):
            assert c["radius"] == pytest.approx(r, abs=1e-6)
            for n, k in enumerate(ks):
                link = np.array(scene["links"][k][i])
                R_link, p_link = quat_matrix(link[3:]), link[:3]
                axis = quat_matrix(c["q"])[:, 1]  # three's capsule runs along its local y
                ends = [np.asarray(c["p"]) + s * 0.5 * c["length"] * axis for s in (-1, 1)]
                got = [R_link @ e + p_link for e in ends]
                np.testing.assert_allclose(got[0], a[n], atol=1e-5)
                np.testing.assert_allclose(got[1], b[n], atol=1e-5)


def test_limit_ratios_against_pinocchio_torques_and_the_limits(scene, planned_irb120):
    robot, traj = planned_irb120.robot, planned_irb120.trajectory
    pin = PinIRB120()
    lim = robot.limits
    for k in (10, 90, 170):
        t = scene["t"][k]
        S = traj.sample(t)[0]
        tau = pin.rnea(S[0], S[1], S[2])
        mid, half = 0.5 * (lim.q_min + lim.q_max), 0.5 * (lim.q_max - lim.q_min)
        fam = {"position": np.abs(S[0] - mid) / half, "velocity": np.abs(S[1]) / lim.v_max,
               "torque": np.abs(tau) / lim.tau_max}  # fmt: skip
        for name, bound in (("acceleration", lim.a_max), ("jerk", lim.j_max)):
            d = S[2] if name == "acceleration" else S[3]
            fam[name] = np.where(np.isfinite(bound), np.abs(d) / bound, 0.0)
        want = np.max(np.stack(list(fam.values())), axis=0)
        np.testing.assert_allclose(scene["ratio"][k], want, atol=1e-4)
        names = list(fam)
        which = [names[i] for i in np.argmax(np.stack(list(fam.values())), axis=0)]
        assert [scene["quantities"][w] for w in scene["which"][k]] == which
    # over the samples, no ratio exceeds the dense check's own maximum by more than rounding
    assert np.max(scene["ratio"]) <= max(planned_irb120.max_ratio.values()) + 1e-4


def test_target_frame_and_twist(scene, planned_irb120):
    tg, want = scene["target"], planned_irb120.target
    assert tg["kind"] == "full"
    np.testing.assert_allclose(tg["position"], want.position, atol=1e-6)
    np.testing.assert_allclose(quat_matrix(tg["pose"][3:]), want.orientation, atol=5e-6)
    np.testing.assert_allclose(tg["v"], want.linear_velocity, atol=1e-6)
    np.testing.assert_allclose(tg["w"], want.angular_velocity, atol=1e-6)
    # the flange at T is at the target (the plan reached it)
    np.testing.assert_allclose(scene["flange"][-1][:3], want.position, atol=1e-5)


def test_via_points_and_joint_targets_are_placed_by_forward_kinematics(planned_irb120):
    traj, robot = planned_irb120.trajectory, planned_irb120.robot
    q1 = traj.position(1.0)[0]
    p05 = robot.fk(traj.position(0.5)[0])[:3, 3]
    via = [ci.Waypoint(0.5, ci.Target(position=p05)), ci.Waypoint(1.0, q=q1)]
    s = plan_scene(planned_irb120, via=via, samples=11)
    assert len(s["t"]) == 11
    a, b = s["via"]
    assert a["kind"] == "position" and a["pose"] is None
    np.testing.assert_allclose(a["position"], p05, atol=1e-6)
    np.testing.assert_allclose(a["reached"], p05, atol=1e-6)  # the plan passes there at 0.5 s
    assert b["kind"] == "joint"
    np.testing.assert_allclose(b["position"], robot.fk(q1)[:3, 3], atol=1e-6)
    np.testing.assert_allclose(quat_matrix(b["pose"][3:]), robot.fk(q1)[:3, :3], atol=5e-6)


def test_obstacles_encode_their_geometry():
    R = rpy_to_matrix([0.3, -0.2, 0.9])
    box = obstacle_dict(ci.Box((0.1, 0.2, 0.3), (0.2, 0.4, 0.6), R))
    assert box["kind"] == "box" and box["size"] == [0.2, 0.4, 0.6]
    np.testing.assert_allclose(quat_matrix(box["q"]), R, atol=5e-6)
    plane = obstacle_dict(ci.Plane((1.0, 2.0, 2.0), 0.5))
    np.testing.assert_allclose(quat_matrix(plane["q"])[:, 2], np.array([1, 2, 2]) / 3, atol=5e-6)
    cap = obstacle_dict(ci.Capsule((0, 0, 0), (0, 0.3, 0.4), 0.05))
    np.testing.assert_allclose(quat_matrix(cap["q"])[:, 1], [0, 0.6, 0.8], atol=5e-6)
    assert cap["length"] == pytest.approx(0.5) and cap["p"] == [0.0, 0.15, 0.2]
    down = obstacle_dict(ci.Capsule((0, 0, 1), (0, 0, 0.5), 0.05))  # along −z: no singularity
    np.testing.assert_allclose(quat_matrix(down["q"])[:, 1], [0, 0, -1], atol=5e-6)
    back = obstacle_dict(ci.Capsule((0, 1, 0), (0, 0, 0), 0.1))  # along −y: half a turn
    np.testing.assert_allclose(quat_matrix(back["q"])[:, 1], [0, -1, 0], atol=5e-6)
    ball = obstacle_dict(ci.Sphere((1, 2, 3), 0.25))
    assert ball == {"kind": "sphere", "center": [1.0, 2.0, 3.0], "radius": 0.25}
    with pytest.raises(InputError, match="Sphere, Box, Capsule, Plane"):
        obstacle_dict("a rock")


def test_floor_obstacles_bounds_and_json(planned_irb120):
    s = plan_scene(planned_irb120, obstacles=[ci.Sphere((0.3, -0.3, 1.5), 0.05)], floor=True,
                   samples=5)  # fmt: skip
    assert s["floor"] == {"checked": True}
    lo, hi = np.array(s["bounds"]["lo"]), np.array(s["bounds"]["hi"])
    assert lo[2] <= 0.0 and hi[2] >= 1.5  # the floor and the obstacle are in view
    assert np.all(np.array(s["flange"])[:, :3] >= lo - 1e-9)
    json.dumps(s, allow_nan=False)


def test_quat_xyzw_round_trips_random_rotations():
    rng = np.random.default_rng(0)
    for _ in range(20):
        Q, Rr = np.linalg.qr(rng.normal(size=(3, 3)))
        Q = Q * np.sign(np.diag(Rr))
        if np.linalg.det(Q) < 0:
            Q[:, 0] *= -1
        np.testing.assert_allclose(quat_matrix(quat_xyzw(Q)), Q, atol=1e-12)


@pytest.mark.parametrize("bad", [1, 0, -3, 2.5, True, "10"])
def test_bad_sample_counts_are_refused(bad):
    with pytest.raises(InputError, match="samples"):
        sample_count(2.0, bad)


def test_default_sample_count_follows_the_duration():
    assert sample_count(0.1) == 101 and sample_count(2.0) == 201 and sample_count(60.0) == 1001


def test_the_plans_own_workspace_is_drawn_by_default(planned_irb120):
    """A plan made with obstacles and the floor shows them without being told again."""
    res = planned_irb120
    far = ci.Sphere((-0.5, -0.5, 0.3), 0.05)
    ws = ci.plan(res.robot, res.target, res.duration, obstacles=[far], floor=True)
    s = plan_scene(ws, samples=3)
    assert s["obstacles"] == [obstacle_dict(far)] and s["floor"] == {"checked": True}
    assert plan_scene(ws, samples=3, obstacles=(), floor=False)["obstacles"] == []
    assert plan_scene(res, samples=3)["obstacles"] == [] and not plan_scene(res)["floor"]["checked"]
    saved = result_from_dict(json.loads(json.dumps(result_to_dict(ws), default=repr)))
    assert plan_scene(saved, samples=3)["obstacles"] == [obstacle_dict(far)]  # kept in the file


def test_a_spliced_plan_is_drawn_over_its_whole_duration(planned_irb120):
    res = planned_irb120
    again = ci.plan(res.robot, res.target, 1.5, start=res.trajectory.state(0.8))
    spliced = ci.splice(res, 0.8, again)
    s = plan_scene(spliced, samples=23)
    assert s["t"][-1] == pytest.approx(2.3) and s["duration"] == pytest.approx(2.3)
    np.testing.assert_allclose(s["q"], spliced.trajectory.position(np.array(s["t"])), atol=1e-6)
    np.testing.assert_allclose(s["flange"][-1][:3], res.target.position, atol=1e-5)
