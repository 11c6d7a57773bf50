"""collision.shapes: primitives become containing capsules, the sphere cover, shape validation."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.collision import (
    Box,
    Capsule,
    Plane,
    Sphere,
    collision_model,
    point_segment_distance,
    sphere_cover,
)
from casadi_interp.errors import InputError

from .conftest import random_rotation


def test_shapes_give_containing_capsules():
    """Sphere, cylinder and box primitives → capsules that contain every sampled point."""
    robot = ci.load_robot("irb120")
    rng = np.random.default_rng(10)
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = random_rotation(rng), [0.1, 0.0, 0.05]
    shapes = [
        {"link": "link2", "type": "box", "size": [0.3, 0.08, 0.1], "origin": T},
        {"link": "link2", "type": "cylinder", "radius": 0.04, "length": 0.2, "origin": T},
        {"link": "link3", "type": "sphere", "radius": 0.06},
        {"link": "link4", "type": "mesh", "filename": "x.stl"},
    ]
    m = collision_model(robot, shapes=shapes)
    assert m.sources[:4] == ("segment", "shapes", "shapes", "segment")
    box, cyl = m.capsules[1]
    u = rng.uniform(-0.5, 0.5, (500, 3))
    pts_box = (u * [0.3, 0.08, 0.1]) @ T[:3, :3].T + T[:3, 3]
    ang, rad, z = rng.uniform(0, 2 * np.pi, 500), 0.04 * np.sqrt(rng.uniform(0, 1, 500)), u[:, 2]
    local = np.stack([rad * np.cos(ang), rad * np.sin(ang), 0.2 * z], axis=1)
    pts_cyl = local @ T[:3, :3].T + T[:3, 3]
    for cap, pts in ((box, pts_box), (cyl, pts_cyl)):
        assert np.all(point_segment_distance(pts, cap.a, cap.b) <= cap.radius + 1e-12)
    np.testing.assert_allclose(box.radius, 0.5 * np.hypot(0.08, 0.1))
    assert m.capsules[2][0].length == 0 and m.capsules[2][0].radius == 0.06
    with pytest.raises(InputError, match="shapes: unknown link.*'nope'.*valid"):
        collision_model(robot, shapes={"nope": []})


def test_sphere_cover_contains_capsule_within_tolerance():
    rng = np.random.default_rng(12)
    for _ in range(20):
        cap = Capsule(*rng.normal(size=(2, 3)) * 0.3, rng.uniform(0, 0.1))
        tol = rng.uniform(1e-3, 1e-2)
        centres, R = sphere_cover(cap, tol)
        assert R - cap.radius <= tol + 1e-15
        d = rng.normal(size=(400, 3))
        d *= (cap.radius * rng.uniform(0, 1, 400) ** (1 / 3) / np.linalg.norm(d, axis=1))[:, None]
        pts = cap.a + rng.uniform(0, 1, (400, 1)) * (cap.b - cap.a) + d
        gaps = np.linalg.norm(pts[:, None] - centres[None], axis=2).min(axis=1)
        assert np.all(gaps <= R + 1e-12)


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: Plane([0, 0, 0]), "Plane normal"),
        (lambda: Plane([0, 0, np.nan]), "Plane normal"),
        (lambda: Plane([0, 0, 1], np.inf), "Plane offset"),
        (lambda: Sphere([0, 0], 1.0), "Sphere center"),
        (lambda: Sphere([0, 0, 0], -1.0), "Sphere radius"),
        (lambda: Sphere([0, 0, 0], np.nan), "Sphere radius"),
        (lambda: Box([0, 0, 0], [1, 0, 1]), r"Box size\[1\]"),
        (lambda: Box([0, 0, 0], [1, 1, 1], np.diag([1, 1, -1])), "Box rotation"),
        (lambda: Box([0, 0, 0], [1, 1, 1], 2 * np.eye(3)), "Box rotation"),
        (lambda: Capsule([0, 0, 0], [1, 1, 1], -0.1), "Capsule radius"),
        (lambda: Capsule([0, 0, np.nan], [1, 1, 1], 0.1), "Capsule a"),
    ],
)
def test_bad_shapes_raise_input_error_naming_the_field(make, field):
    with pytest.raises(InputError, match=field):
        make()


def test_plane_normal_is_normalised():
    p = Plane([0, 0, 2.0], 1.0)
    np.testing.assert_allclose(p.normal, [0, 0, 1])
    assert p.offset == 0.5
    with pytest.raises(ValueError):
        p.normal[0] = 1.0
