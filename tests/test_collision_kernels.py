"""collision.kernels: the batched distances against the one-pair reference functions."""

from __future__ import annotations

import numpy as np

from casadi_interp import collision as col
from casadi_interp.collision import Box, Capsule, Plane, Sphere
from casadi_interp.collision.kernels import (
    obstacle_distances,
    segment_distances,
    segment_distances_robust,
)


def test_fast_segment_distance_equals_robust_one():
    """The closed-form segment distance equals segment_segment_distance to 1e-12:
    random, zero-length, parallel and near-parallel segments."""
    rng = np.random.default_rng(7)
    n = 4000
    a1, b1, a2, b2 = (rng.normal(size=(n, 3)) for _ in range(4))
    b1[:500] = a1[:500]
    b2[500:1000] = a2[500:1000]
    b1[1000:1100], b2[1000:1100] = a1[1000:1100], a2[1000:1100]
    d = b1 - a1
    for k, eps in enumerate((0.0, 1e-9, 1e-6, 1e-4, 1e-2)):
        sl = slice(1500 + 400 * k, 1900 + 400 * k)
        jitter = eps * rng.normal(size=(400, 3))
        b2[sl] = a2[sl] + (d[sl] + jitter) * rng.uniform(-2, 2, (400, 1))
    fast = segment_distances(*(x.T[:, None] for x in (a1, b1, a2, b2)))[0]
    np.testing.assert_allclose(fast, col.segment_segment_distance(a1, b1, a2, b2), atol=1e-12)


def test_robust_segment_distance_coordinates_first_equals_the_reference():
    """The five-candidate fallback on (3, M) columns equals segment_segment_distance on
    (M, 3) rows to 1e-15: random, crossing, zero-length, parallel and near-parallel pairs."""
    rng = np.random.default_rng(11)
    n = 3000
    a1, b1, a2, b2 = (rng.normal(size=(n, 3)) for _ in range(4))
    b1[:300], b2[300:600] = a1[:300], a2[300:600]
    b1[600:700], b2[600:700] = a1[600:700], a2[600:700]
    d = b1 - a1
    for k, eps in enumerate((0.0, 1e-9, 1e-6, 1e-3)):
        sl = slice(1000 + 400 * k, 1400 + 400 * k)
        b2[sl] = a2[sl] + (d[sl] + eps * rng.normal(size=(400, 3))) * rng.uniform(-2, 2, (400, 1))
    got = segment_distances_robust(*(x.T for x in (a1, b1, a2, b2)))
    np.testing.assert_allclose(got, col.segment_segment_distance(a1, b1, a2, b2), atol=1e-15,
                               rtol=0)  # fmt: skip



def test_obstacle_distances_equal_capsule_distance_for_every_shape():
    """Plane, sphere and capsule rows equal capsule_distance minus the radius everywhere; a
    box row (screened) holds its exact minimum at the same sample."""
    rng = np.random.default_rng(3)
    K, N = 4, 60
    a, b = rng.normal(size=(3, K, N)) * 0.4, rng.normal(size=(3, K, N)) * 0.4
    r = rng.uniform(0.01, 0.05, K)
    R = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    R *= np.sign(np.linalg.det(R))
    shapes = [Plane((0.0, 0.0, 1.0), -0.1), Sphere((0.1, 0.0, 0.2), 0.1),
              Capsule((0.0, 0.2, 0.0), (0.3, -0.1, 0.1), 0.05),
              Box((0.0, 0.1, 0.0), (0.3, 0.2, 0.25), R)]  # fmt: skip
    A, B = a.transpose(1, 2, 0), b.transpose(1, 2, 0)
    for ob in shapes:
        got = obstacle_distances(a, b, r, ob)
        want = col.capsule_distance(A, B, r[:, None], ob)
        if isinstance(ob, Box):
            np.testing.assert_allclose(got.min(axis=1), want.min(axis=1), atol=1e-12)
            k = got.argmin(axis=1)
            np.testing.assert_allclose(got[np.arange(K), k], want[np.arange(K), k], atol=1e-12)
        else:
            np.testing.assert_allclose(got, want, atol=1e-12)
