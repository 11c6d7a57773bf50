"""Planning with a workspace: obstacles are avoided on the dense grid (checked here by brute
force on points along the link capsules), the floor on Table IV is refused with the reason,
self-collision on a folded 7-joint arm, and bad workspace input refused before solving."""

from __future__ import annotations

import json
import re
import shutil

import numpy as np
import pytest

import casadi_interp as ci

from .oracles import witnessed_targets


@pytest.fixture(scope="module")
def irb():
    return ci.load_robot("irb120")


def _capsule_points(robot, model, q, n=40):
    """Points along every link capsule's axis (base frame) with their radii, by the robot's
    own FK of each joint frame (independent of the collision module's numpy FK)."""
    from casadi_interp.robot.frames import link_frames_np

    R, p = link_frames_np(robot, np.atleast_2d(q))
    out = []
    for i, caps in enumerate(model.capsules):
        for c in caps:
            s = np.linspace(0.0, 1.0, n)[:, None]
            pts = (R[0, i] @ (c.a[:, None] * (1 - s.T) + c.b[:, None] * s.T)).T + p[0, i]
            out.append((model.links[i], pts, c.radius))
    return out


def test_a_sphere_on_the_straight_path_is_avoided(irb):
    """A random reachable case whose straight-line (joint-space) path passes through a sphere:
    the plan keeps every link at least the clearance from it on a 1 kHz grid."""
    ((target, q_star, _),) = witnessed_targets(irb, 1, seed=21)
    q_mid = 0.5 * q_star  # the straight joint-space path from q = 0 passes here
    model = irb.collision_model()
    flange_mid = irb.fk(q_mid)[:3, 3]
    sphere = ci.Sphere(center=flange_mid, radius=0.04)
    res = ci.plan(irb, target, 2.0, obstacles=[sphere], clearance=0.01, raise_on_failure=False)
    assert res.success, res.message
    t = np.linspace(0.0, 2.0, 2001)
    worst = np.inf
    for q in res.trajectory.position(t):
        for _, pts, r in _capsule_points(irb, model, q, n=25):
            d = np.linalg.norm(pts - sphere.center, axis=1).min() - r - sphere.radius
            worst = min(worst, d)
    assert worst >= 0.01 - 2e-3  # the sampled minimum (25 points per capsule) of ≥ clearance
    assert res.clearance["obstacle 0"] >= 0.01 - 1e-6
    unconstrained = ci.plan(irb, target, 2.0)
    assert ci.collision.check(irb, model, unconstrained.trajectory, None, [sphere],
                              clearance=0.01).violations  # fmt: skip  # it was in the way


def test_one_built_problem_serves_obstacles_of_the_same_structure(irb, monkeypatch):
    """The obstacles' numbers are NLP parameters: a second sphere elsewhere reuses the built
    problem (no back-end is made for it: counted, so a cache eviction cannot hide a build),
    and each plan keeps clear of its own sphere by brute force."""
    from casadi_interp.planning import attempt

    ((target, q_star, _),) = witnessed_targets(irb, 1, seed=21)
    model = irb.collision_model()
    planner = ci.Planner(irb)
    spheres = [ci.Sphere(center=irb.fk(f * q_star)[:3, 3], radius=r)
               for f, r in ((0.5, 0.04), (0.35, 0.05))]  # fmt: skip
    made = []
    make = attempt.make_backend
    monkeypatch.setattr(attempt, "make_backend", lambda *a, **kw: made.append(1) or make(*a, **kw))
    builds = []
    for sphere in spheres:
        res = planner.plan(target, 2.0, obstacles=[sphere], clearance=0.01)
        builds.append(len(made))
        worst = min(np.linalg.norm(pts - sphere.center, axis=1).min() - r - sphere.radius
                    for q in res.trajectory.position(np.linspace(0.0, 2.0, 1001))
                    for _, pts, r in _capsule_points(irb, model, q, n=25))  # fmt: skip
        assert worst >= 0.01 - 2e-3
        unconstrained = ci.plan(irb, target, 2.0)
        assert ci.collision.check(irb, model, unconstrained.trajectory, None, [sphere],
                                  clearance=0.01).violations  # fmt: skip  # in the way
    assert builds[1] == builds[0]  # the second sphere built nothing new


def test_floor_on_table4_says_the_target_itself_is_below_the_floor(irb):
    res = ci.plan(irb, ci.paper_target(), 2.0, floor=True, raise_on_failure=False)
    assert not res.success and res.status == "collision"
    assert "floor" in res.message and "The target itself is in collision" in res.message
    assert any(getattr(v, "body_b", "") == "floor" for v in res.violations)
    # reported without being asked, too: the plain plan dips below z = 0 (a warning only)
    plain = ci.plan(irb, ci.paper_target(), 2.0)
    assert plain.success and plain.clearance["floor"] < 0
    assert "below the base plane" in plain.summary()


def test_self_collision_on_a_folded_7_joint_arm_is_avoided_or_refused_naming_the_pair():
    panda = ci.load_robot("panda")
    q = np.array(panda.home)
    q_goal = q.copy()
    q_goal[3] = panda.q_min[3] + 0.05  # elbow folded as far as it goes
    q_goal[5] = panda.q_max[5] - 0.05
    res = ci.plan(panda, ci.JointTarget(q_goal), 2.0, self_collision=True, clearance=0.0,
                  raise_on_failure=False)  # fmt: skip
    if res.success:
        report = ci.collision.check(panda, panda.collision_model(), res.trajectory, None, (),
                                    self_collision=True, clearance=0.0)  # fmt: skip
        assert not report.violations
    else:
        assert "/" in res.message or " and " in res.message  # two bodies named


def test_bad_workspace_input_is_refused_before_solving(irb):
    with pytest.raises(ci.InputError, match="normal"):
        ci.Plane(normal=(0, 0, 0))
    with pytest.raises(ci.InputError, match="radius"):
        ci.Sphere(center=(0, 0, 0), radius=-0.1)
    with pytest.raises(ci.InputError, match="base"):
        ci.plan(irb, ci.paper_target(), 2.0, obstacles=[ci.Sphere((0, 0, 0.05), 0.2)])
    with pytest.raises(ci.InputError, match="start"):  # folded onto the floor at the start
        q0 = np.array([0.0, 1.6, 0.3, 0.0, 0.0, 0.0])
        ci.plan(irb, ci.paper_target(), 2.0, q0=q0, floor=True)
    with pytest.raises(ci.CasadiInterpError, match="nope"):
        ci.plan(irb, ci.paper_target(), 2.0, floor=True, radii={"nope": 0.1})


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_the_compiled_sqp_includes_the_collision_rows(irb, tmp_path, monkeypatch):
    """codegen=True on a floor + sphere case: the distance rows are in the generated C (the
    cache's manifests name the workspace), and the compiled SQP finds the in-memory SQP's
    plan, which avoids the sphere that the plain plan hits."""
    from casadi_interp.compiled import cache

    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    ((target, q_star, _),) = witnessed_targets(irb, 1, seed=21)
    sphere = ci.Sphere(center=irb.fk(0.5 * q_star)[:3, 3], radius=0.04)
    kw = {"obstacles": [sphere], "floor": True, "clearance": 0.01, "raise_on_failure": False}
    plain = ci.plan(irb, target, 2.0, **kw)
    compiled = ci.plan(irb, target, 2.0, codegen=True, **kw)
    assert plain.success and compiled.success, (plain.message, compiled.message)
    whats = [json.loads(m.read_text())["what"] for m in tmp_path.glob("*/manifest.json")]
    assert any("floor=True" in w and "CollisionSpec" in w for w in whats), whats
    t = np.linspace(0.0, 2.0, 401)
    assert np.abs(compiled.trajectory.position(t) - plain.trajectory.position(t)).max() < 1e-6
    assert compiled.clearance["obstacle 0"] >= 0.01 - 1e-6
    assert abs(compiled.clearance["obstacle 0"] - plain.clearance["obstacle 0"]) < 1e-6
    unconstrained = ci.plan(irb, target, 2.0, codegen=True)
    assert ci.collision.check(irb, None, unconstrained.trajectory, None, [sphere],
                              clearance=0.01).violations  # fmt: skip  # it was in the way


def test_a_target_closer_to_the_floor_than_the_clearance_is_not_called_in_collision(irb):
    """A target whose best IK configuration keeps link 3 ~1 mm above the floor (random_tasks
    "floor", seed 15), under a 10 mm clearance: the failure says the target is within the
    clearance, not in collision, with that positive distance."""
    R = np.array([[-0.6180741, -0.42568513, 0.66089074], [0.73429012, -0.61282953, 0.2919897],
                  [0.28071769, 0.66575682, 0.69135045]])  # fmt: skip
    R = np.linalg.qr(R)[0] * np.sign(np.diag(np.linalg.qr(R)[1]))  # exactly orthonormal
    target = ci.Target(position=[0.45460491, 0.3402116, 0.37787862], orientation=R)
    radii = {"link1": 0.07, "link2": 0.06, "link3": 0.06, "link4": 0.05, "link5": 0.05,
             "link6": 0.03}  # fmt: skip
    res = ci.plan(irb, target, 2.0, floor=True, radii=radii, raise_on_failure=False)
    assert not res.success and res.status == "collision"
    assert "target itself is within the clearance" in res.message, res.message
    assert "in collision" not in res.extras["goal_collision"]
    d = float(re.search(r"at best \S+ and floor are (\S+) m apart", res.message).group(1))
    assert 0.0 <= d < 0.01
