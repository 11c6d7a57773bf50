"""collision.distance: exact point/segment/box/capsule distances against brute-force references."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize

from casadi_interp.collision import (
    Box,
    Capsule,
    Plane,
    Sphere,
    capsule_distance,
    point_segment_distance,
    segment_box_sdf,
    segment_segment_distance,
)

from .conftest import random_rotation

GOLD = (np.sqrt(5) - 1) / 2


def project(p, a, b):
    """Closest point of segment a→b to p (textbook clamp, scalar)."""
    d = b - a
    t = 0.0 if d @ d == 0 else min(max((p - a) @ d / (d @ d), 0.0), 1.0)
    return a + t * d


def brute_min(f, samples: int = 401) -> float:
    """Minimum of a convex f on [0, 1]: the best of a dense grid, refined by golden-section
    search on the bracket around it (exact for convex f, kinks included)."""
    s = np.linspace(0, 1, samples)
    v = np.array([f(x) for x in s])
    i = int(np.argmin(v))
    lo, hi = s[max(i - 1, 0)], s[min(i + 1, samples - 1)]
    x1, x2 = hi - GOLD * (hi - lo), lo + GOLD * (hi - lo)
    f1, f2 = f(x1), f(x2)
    for _ in range(90):
        if f1 < f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - GOLD * (hi - lo)
            f1 = f(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + GOLD * (hi - lo)
            f2 = f(x2)
    return float(min(v[i], f1, f2))


def along_segment(a, b, sdf, ob) -> float:
    """Brute-force min over the segment a→b of sdf(x, ob) (convex along a line)."""
    return brute_min(lambda s: sdf(a + s * (b - a), ob))


def brute_segseg(a1, b1, a2, b2) -> float:
    """min over s of |P(s) − proj(P(s))| (convex in s), plus a 2-D scipy polish of |P − Q|²."""
    d = brute_min(lambda s: np.linalg.norm((p := a1 + s * (b1 - a1)) - project(p, a2, b2)))

    def sq(x):
        return float(np.sum((a1 + x[0] * (b1 - a1) - a2 - x[1] * (b2 - a2)) ** 2))

    S, T = (g.ravel() for g in np.meshgrid(np.linspace(0, 1, 41), np.linspace(0, 1, 41)))
    gap = a1 + S[:, None] * (b1 - a1) - a2 - T[:, None] * (b2 - a2)
    k = int(np.argmin(np.einsum("ij,ij->i", gap, gap)))
    x0 = (S[k], T[k])
    r = minimize(sq, x0, bounds=[(0, 1), (0, 1)], method="L-BFGS-B", options={"ftol": 1e-15})
    return min(d, float(np.sqrt(r.fun)))


def sdf_box_ref(x, box: Box) -> float:
    q = np.abs(box.rotation.T @ (x - box.center)) - box.size / 2
    return float(np.linalg.norm(np.maximum(q, 0)) + min(q.max(), 0))


def sdf_ref(x, ob) -> float:
    if isinstance(ob, Plane):
        return float(ob.normal @ x - ob.offset)
    if isinstance(ob, Sphere):
        return float(np.linalg.norm(x - ob.center) - ob.radius)
    if isinstance(ob, Capsule):
        return float(np.linalg.norm(x - project(x, ob.a, ob.b)) - ob.radius)
    return sdf_box_ref(x, ob)


def segment_cases(seed: int, count: int):
    """Random pairs of segments, with parallel, zero-length, crossing and touching ones."""
    rng = np.random.default_rng(seed)
    for k in range(count):
        a1, b1, a2, b2 = rng.normal(size=(4, 3))
        kind = k % 6
        if kind == 1:  # parallel (collinear when the offset is 0)
            b2 = a2 + (b1 - a1) * rng.uniform(-2, 2)
        elif kind == 2:
            b1 = a1.copy()
        elif kind == 3:  # crossing at an interior point
            m = a1 + rng.uniform(0.1, 0.9) * (b1 - a1)
            a2 = m - rng.normal(size=3)
            b2 = 2 * m - a2
        elif kind == 4:  # touching end to interior
            a2 = a1 + 0.4 * (b1 - a1)
        elif kind == 5:  # collinear overlapping
            a2, b2 = a1 + 0.2 * (b1 - a1), a1 + 1.7 * (b1 - a1)
        yield a1, b1, a2, b2


def random_box(rng) -> Box:
    return Box(rng.normal(size=3), rng.uniform(0.05, 1.5, 3), random_rotation(rng))


def test_point_segment_matches_projection():
    rng = np.random.default_rng(1)
    P, A, B = rng.normal(size=(3, 200, 3))
    B[::7] = A[::7]
    got = point_segment_distance(P, A, B)
    ref = [np.linalg.norm(p - project(p, a, b)) for p, a, b in zip(P, A, B)]
    np.testing.assert_allclose(got, ref, atol=1e-12)


def test_segment_segment_matches_brute_force_to_1e9():
    """Random, parallel, collinear, zero-length, crossing and touching segment pairs."""
    for a1, b1, a2, b2 in segment_cases(2, 120):
        got = float(segment_segment_distance(a1, b1, a2, b2))
        assert abs(got - brute_segseg(a1, b1, a2, b2)) < 1e-9
        assert abs(got - float(segment_segment_distance(b2, a2, b1, a1))) < 1e-12


def test_segment_segment_vectorised_equals_loop():
    cases = np.array(list(segment_cases(3, 60)))
    got = segment_segment_distance(*(cases[:, k] for k in range(4)))
    ref = [float(segment_segment_distance(*c)) for c in cases]
    np.testing.assert_allclose(got, ref, atol=0)


def test_box_distance_vectorised_equals_loop():
    rng = np.random.default_rng(16)
    box = random_box(rng)
    A, B = box.center + rng.normal(size=(2, 50, 3))
    got = capsule_distance(A, B, 0.1, box)
    ref = [float(capsule_distance(a, b, 0.1, box)) for a, b in zip(A, B)]
    np.testing.assert_allclose(got, ref, atol=0)


def test_segment_box_sdf_matches_brute_force_to_1e9():
    """Segments outside, through, touching and wholly inside random oriented boxes."""
    rng = np.random.default_rng(4)
    for k in range(150):
        box = random_box(rng)
        if k % 3 == 2:  # wholly inside
            a, b = box.center + (rng.uniform(-0.45, 0.45, (2, 3)) * box.size) @ box.rotation.T
        else:
            a, b = box.center + rng.normal(size=(2, 3))
        got = float(segment_box_sdf(a, b, box))
        ref = along_segment(a, b, sdf_box_ref, box)
        assert abs(got - ref) < 1e-9, (k, got, ref)
        if k % 3 == 2:
            assert got < 0


@pytest.mark.parametrize("kind", ["plane", "sphere", "capsule", "box"])
def test_capsule_obstacle_signed_distance_matches_brute_force(kind):
    """Signed capsule–obstacle distance = min over the segment of the obstacle SDF − radius,
    including penetrating instances (negative = depth)."""
    rng = np.random.default_rng({"plane": 5, "sphere": 6, "capsule": 7, "box": 8}[kind])
    signs = set()
    for _ in range(60):
        if kind == "plane":
            ob = Plane(rng.normal(size=3), rng.normal())
        elif kind == "sphere":
            ob = Sphere(rng.normal(size=3), rng.uniform(0, 0.8))
        elif kind == "capsule":
            ob = Capsule(*rng.normal(size=(2, 3)), rng.uniform(0, 0.4))
        else:
            ob = random_box(rng)
        a, b = rng.normal(size=(2, 3))
        r = rng.uniform(0, 0.4)
        got = float(capsule_distance(a, b, r, ob))
        ref = along_segment(a, b, sdf_ref, ob) - r
        assert abs(got - ref) < 1e-9
        signs.add(got > 0)
    assert signs == {True, False}  # both clear and penetrating cases were exercised
