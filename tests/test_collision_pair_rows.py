"""collision.pair_rows: one row per link and obstacle and per self pair, each the least
capsule distance (against a loop over capsules with the reference distance functions)."""

from __future__ import annotations

import numpy as np

import casadi_interp as ci
from casadi_interp import collision as col
from casadi_interp.collision.pair_rows import pair_rows
from casadi_interp.robot.frames import link_frames_np


def test_rows_are_the_least_capsule_distance_per_link_and_pair():
    robot = ci.load_robot("irb120")
    model = robot.collision_model()
    rng = np.random.default_rng(5)
    Q = rng.uniform(-1.5, 1.5, (7, 6))
    obs = [col.Sphere((0.3, 0.2, 0.4), 0.1)]
    rows = pair_rows(robot, model, Q, obs, True, True)
    R, p = link_frames_np(robot, Q)
    world = [[(R[n, i] @ c.a + p[n, i], R[n, i] @ c.b + p[n, i], c.radius) for c in caps]
             for n in range(len(Q)) for i, caps in enumerate(model.capsules)]  # fmt: skip
    L = len(model.capsules)

    def caps(n, link):
        return world[n * L + model.links.index(link)]

    groups = dict(col.obstacle_groups(model, obs, True))
    seen = set()
    for key, la, lb, d in rows:
        seen.add(key)
        for n in range(len(Q)):
            if key.startswith("self "):
                want = min(float(col.capsule_capsule_distance(a1, b1, r1, a2, b2, r2))
                           for a1, b1, r1 in caps(n, la) for a2, b2, r2 in caps(n, lb))  # fmt: skip
            else:
                want = min(float(col.capsule_distance(a, b, r, groups[key]))
                           for a, b, r in caps(n, la))  # fmt: skip
            assert abs(d[n] - want) < 1e-12, (key, la, lb, n)
    assert {"floor", "obstacle 0"} <= seen and any(k.startswith("self ") for k in seen)
