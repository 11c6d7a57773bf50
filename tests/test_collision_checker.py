"""collision.checker: dense checks against brute force, box screening."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp import collision as col
from casadi_interp.collision import Box, Capsule, Sphere
from casadi_interp.symbolic.kinematics import link_frames


def dipping_trajectory(n: int = 301):
    """IRB-120: the shoulder swings the arm down through the floor and back, the wrist turns."""
    t = np.linspace(0.0, 2.0, n)
    Q = np.zeros((n, 6))
    Q[:, 1] = 1.9 * np.sin(np.pi * t / 2.0)  # rad, peak at t = 1
    Q[:, 4] = 0.5 * t
    return t, Q


def brute_force(robot, model, Q, obstacles, self_collision):
    """(report, worst sample per pair): the symbolic FK and 201 points per capsule axis."""
    qs = ca.SX.sym("q", robot.dof)
    frames = link_frames(robot, qs)
    f = ca.Function("f", [qs], [ca.vertcat(*[ca.vec(ca.horzcat(R, p)) for R, p in frames])])
    s = np.linspace(0, 1, 201)[:, None]
    dist: dict[tuple[str, str], np.ndarray] = {}
    groups = col.obstacle_groups(model, obstacles, True)
    for n, q in enumerate(Q):
        F = np.array(f(q)).reshape(robot.dof, 4, 3).transpose(0, 2, 1)
        pts = {}
        for i, caps in enumerate(model.capsules):
            R, p = F[i, :, :3], F[i, :, 3]
            pts[model.links[i]] = [((c.a + s * (c.b - c.a)) @ R.T + p, c.radius) for c in caps]
        for key, ob in groups:
            for link, caps in pts.items():
                if link in ob.exempt:
                    continue
                d = min(float(np.min(col.capsule_distance(x, x, 0.0, ob))) - r for x, r in caps)
                dist.setdefault((link, key), np.full(len(Q), np.inf))[n] = d
        if self_collision:
            for i, j in model.checked_pairs():
                la, lb = model.links[i], model.links[j]
                d = min(float(np.min(np.linalg.norm(x[:, None] - y[None], axis=-1))) - r1 - r2
                        for x, r1 in pts[la] for y, r2 in pts[lb])  # fmt: skip
                dist.setdefault((la, lb), np.full(len(Q), np.inf))[n] = d
    return dist


def test_check_reports_the_floor_dip_like_brute_force():
    """A trajectory dipping below z = 0: collision.check names the links under the floor, the
    time of their deepest point and its depth, as a brute-force sampled check does (to the
    sampling error), and its clearances equal min_clearance's exact ones."""
    robot = ci.load_robot("irb120")
    model = robot.collision_model()
    t, Q = dipping_trajectory()
    obstacles = [Sphere((0.3, 0.3, 0.5), 0.1)]
    res = col.check(robot, model, Q, t, obstacles, floor=True, self_collision=True,
                    clearance=0.01)  # fmt: skip
    ref = brute_force(robot, model, Q, obstacles, True)
    by_pair = {(v.body_a, v.body_b): v for v in res.violations}
    floor = {a for (a, b) in by_pair if b == "floor"}
    assert {"link3", "link4"} <= floor and "link1" not in floor
    for (a, b), d in ref.items():
        k = int(np.argmin(d))
        if d[k] < 0.01 - 1e-3:  # clearly violated: reported, same depth, same worst sample
            v = by_pair[(a, b)]
            assert v.distance == pytest.approx(d[k], abs=1e-4)
            assert abs(v.time - t[k]) <= 2 * (t[1] - t[0])
            assert v.clearance == 0.01
        elif d[k] > 0.01 + 1e-3:
            assert (a, b) not in by_pair
    v = by_pair[("link4", "floor")]
    assert v.distance < 0 and 0.9 < v.time < 1.1
    assert str(v).startswith("link4 and floor penetrate by") and "t = " in str(v)
    exact = col.min_clearance(robot, model, obstacles, Q, self_collision=True, floor=True)
    assert res.clearance.keys() == exact.keys()
    for key, c in exact.items():
        assert res.clearance[key] == pytest.approx(c.distance, abs=1e-12)
    assert [v.distance for v in res.violations] == sorted(v.distance for v in res.violations)


def test_check_samples_a_trajectory_on_the_dense_grid():
    """A trajectory-like object is sampled at its dense_times(), the grid verify.check uses."""
    t_ref, Q_ref = dipping_trajectory(401)

    class Traj:
        def dense_times(self, points_per_interval=50, rate=1000.0):
            return t_ref

        def sample(self, t):
            out = np.zeros((len(t), 2, 6))
            out[:, 0] = np.array([np.interp(t, t_ref, Q_ref[:, j]) for j in range(6)]).T
            return out

    robot = ci.load_robot("irb120")
    a = col.check(robot, None, Traj(), floor=True, self_collision=True)
    b = col.check(robot, None, Q_ref, t_ref, floor=True, self_collision=True)
    assert a == b and not a.ok


def test_screened_obstacle_distances_are_exact_minima():
    """Box rows are screened by a subgradient lower bound: every obstacle group's minimum and
    its sample still equal the unscreened exact min_clearance (random boxes, capsules, spheres
    and trajectories)."""
    robot = ci.load_robot("irb120")
    model = robot.collision_model()
    rng = np.random.default_rng(11)
    for _ in range(12):
        t = np.linspace(0, 1, 200)
        Q = np.sin(np.outer(t, rng.uniform(0.5, 4, 6)) + rng.uniform(0, 6, 6)) * 1.5
        R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        R *= np.sign(np.linalg.det(R))
        obs = [Box(rng.uniform(-0.5, 0.5, 3), rng.uniform(0.05, 0.4, 3), R),
               Box(rng.uniform(-0.5, 0.5, 3), rng.uniform(0.05, 0.4, 3)),
               Capsule(rng.uniform(-0.5, 0.5, 3), rng.uniform(-0.5, 0.5, 3), 0.05),
               Sphere(rng.uniform(-0.5, 0.5, 3), 0.1)]  # fmt: skip
        res = col.check(robot, model, Q, t, obs, floor=True, self_collision=True, clearance=0.0)
        exact = col.min_clearance(robot, model, obs, Q, self_collision=True, floor=True)
        for key, c in exact.items():
            assert res.clearance[key] == pytest.approx(c.distance, abs=1e-12), key
        worst = {(v.body_a, v.body_b): v for v in res.violations}
        by_link = col.min_clearance(robot, model, obs, Q, self_collision=False, floor=True,
                                    by_link=True)  # fmt: skip
        for c in by_link.values():  # per link and obstacle: the same depth, at its sample
            if c.distance < -1e-6:
                v = worst[c.pair]
                assert v.distance == pytest.approx(c.distance, abs=1e-12)
                k = int(np.flatnonzero(t == v.time)[0])
                d = col.min_clearance(robot, model, obs, Q[k : k + 1], False, True, True)
                assert d[f"{c.pair[1]} {c.pair[0]}"].distance == pytest.approx(
                    v.distance, abs=1e-12
                )
