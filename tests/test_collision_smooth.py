"""collision.smooth: smooth CasADi distance rows against the exact ones and finite differences."""

from __future__ import annotations

import casadi as ca
import numpy as np

import casadi_interp as ci
from casadi_interp.collision import (
    Box,
    Capsule,
    Plane,
    Sphere,
    collision_model,
    distance_rows,
    min_clearance,
)

from .conftest import random_rotation


def irb120_scene():
    robot = ci.load_robot("irb120")
    model = collision_model(robot)
    obstacles = [
        Sphere([0.3, 0.2, 0.35], 0.08),
        Box([0.35, -0.25, 0.25], [0.1, 0.2, 0.3], random_rotation(np.random.default_rng(13))),
        Capsule([0.2, 0.3, 0.1], [0.4, -0.1, 0.5], 0.03),
        Plane([1.0, 0.0, 0.0], -0.3),
    ]
    return robot, model, obstacles


def test_smooth_rows_agree_with_exact_within_bound():
    """Per group: exact min x ≥ 0 ⇒ x − τ − ε ≤ min row ≤ x; x < 0 ⇒ min row ≤ 0; and for every
    x, min row ≥ x − τ − ε. Plane and sphere groups are exact to ε."""
    robot, model, obstacles = irb120_scene()
    tol, eps = 0.005, 1e-6
    q = ca.SX.sym("q", robot.dof)
    rows, labels = distance_rows(robot, model, obstacles, True, q, tolerance=tol, eps=eps)
    assert rows.shape == (len(labels), 1)
    f = ca.Function("rows", [q], [rows])
    groups = np.array([lab.split(":")[0] for lab in labels])
    rng = np.random.default_rng(14)
    Q = rng.uniform(robot.q_min, robot.q_max, (150, robot.dof))
    seen = set()
    for qn in Q:
        v = np.array(f(qn)).ravel()
        exact = min_clearance(robot, model, obstacles, qn)
        assert set(exact) == set(groups)
        for key, c in exact.items():
            rmin = v[groups == key].min()
            assert rmin >= c.distance - tol - eps - 1e-12, key
            if c.distance >= 0:
                assert rmin <= c.distance + 1e-12, key
            else:
                assert rmin <= 0, key
            if key in ("floor", "obstacle 0", "obstacle 3"):
                assert abs(rmin - c.distance) <= eps + 1e-12, key
            seen.add((key, c.distance >= 0))
    assert ("self link1/link4", True) in seen and ("obstacle 1", False) in seen


def test_smooth_rows_jacobian_matches_finite_differences():
    robot, model, obstacles = irb120_scene()
    q = ca.SX.sym("q", robot.dof)
    rows, _ = distance_rows(robot, model, obstacles, True, q)
    f = ca.Function("f", [q], [rows, ca.jacobian(rows, q)])
    rng = np.random.default_rng(15)
    h = 1e-6
    for qn in rng.uniform(robot.q_min, robot.q_max, (8, robot.dof)):
        J = np.array(f(qn)[1])
        fd = np.column_stack([
            (np.array(f(qn + h * e)[0]) - np.array(f(qn - h * e)[0])).ravel() / (2 * h)
            for e in np.eye(robot.dof)
        ])  # fmt: skip
        assert np.all(np.isfinite(J))
        np.testing.assert_allclose(J, fd, atol=2e-6)


def test_rows_skip_exempt_links_and_allowed_pairs():
    robot = ci.load_robot("irb120")
    model = collision_model(robot)
    q = ca.SX.sym("q", robot.dof)
    _, labels = distance_rows(robot, model, [Sphere([1, 1, 1], 0.1, exempt=("link6",))], True, q)
    assert not any(lab.startswith("floor: link1") for lab in labels)
    assert not any(lab.startswith("obstacle 0: link6") for lab in labels)
    assert not any(lab.startswith("self link1/link2") for lab in labels)
    assert any(lab.startswith("self link1/link4") for lab in labels)
    _, none = distance_rows(robot, model, [], False, q, floor=False)
    assert none == []
