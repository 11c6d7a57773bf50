"""Exact capsule distances at many samples at once: segment–segment (closed form), screened
segment–box and plane, sphere, capsule, on a coordinates-first (3, K, N) layout."""

from __future__ import annotations

import numpy as np

from .distance import box_sdf, capsule_distance, segment_box_sdf
from .shapes import Box, Capsule, Plane


# Layout: coordinates first, (3, K, N) for K capsules at N samples, so that picking capsules
# copies contiguous rows and dot products are three contiguous multiply-adds (~10x faster
# than fancy indexing and einsum over (N, K, 3) at N = 2000).
def _dot(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]


def _norm(x: np.ndarray) -> np.ndarray:
    return np.sqrt(_dot(x, x))


def _last(x: np.ndarray) -> np.ndarray:
    """(3, K, N) → (K, N, 3) view for the functions of :mod:`.distance`."""
    return x.transpose(1, 2, 0)


def segment_distances_robust(a1, b1, a2, b2) -> np.ndarray:
    """(M,) segment–segment distances of (3, M) end points by the five candidates of
    :func:`~.distance.segment_segment_distance` (the interior stationary point where it lies
    inside, and four exact point–segment distances), coordinates first: robust for parallel
    and zero-length segments, without its per-call overhead on a few pairs (the
    near-parallel fallback of :func:`segment_distances`)."""
    d1, d2, r = b1 - a1, b2 - a2, a1 - a2
    G = np.stack((_dot(d1, d1), _dot(d2, d2), _dot(d1, d2), _dot(d1, r), _dot(d2, r)))
    ends = np.concatenate((a1, b1, a2, b2), axis=1) - np.concatenate((a2, a2, a1, a1), axis=1)
    return _robust_differences(d1, d2, r, G, ends)


def segment_distances(a1, b1, a2, b2) -> np.ndarray:
    """(P, N) segment–segment distances of (3, P, N) end points by the closed-form clamping
    of Ericson (Real-Time Collision Detection, 5.1.9): the optimal s, then t for it, then s
    again where t was clamped; near-parallel pairs (sin² of the angle ≤ 1e-8) go to the
    five-candidate fallback (:func:`segment_distances_robust`'s). About 3x cheaper than that
    function; the tests check that both agree to 1e-12, near-parallel and degenerate segments
    included."""
    return segment_distances_stacked(np.stack((b1 - a1, b2 - a2, a1 - a2), axis=1))


def segment_distances_stacked(V: np.ndarray) -> np.ndarray:
    """:func:`segment_distances` of the differences d1 = b1 − a1, d2 = b2 − a2, r = a1 − a2
    stacked (3, 3, P, N) (a caller whose end points are linear in its data, as
    collision.pair_rows', makes them by one product): the five dot products by three
    multiplications and two sums, every derivation after them in place."""
    X = np.empty((3, 5) + V.shape[2:])
    np.multiply(V[:, 0:2], V[:, 0:2], out=X[:, 0:2])  # d1·d1, d2·d2
    np.multiply(V[:, 0:1], V[:, 1:3], out=X[:, 2:4])  # d1·d2, d1·r
    np.multiply(V[:, 1], V[:, 2], out=X[:, 4])  # d2·r
    G = X[0] + X[1]
    G += X[2]  # (5, P, N): x0 y0 + x1 y1 + x2 y2, as _dot
    d1, d2, r = V[:, 0], V[:, 1], V[:, 2]
    A, E, B, C, F = G
    AE = A * E
    den = B * B
    np.subtract(AE, den, out=den)
    # divide(..., where=) and copyto(where=) rather than np.where: no 0/0 and ~5x faster
    s, t, s_t = np.zeros_like(den), np.zeros_like(den), np.zeros_like(den)
    num = B * F
    num -= C * E
    # (near-)parallel: every s is as good on the lines; start from s = 0
    np.divide(num, den, out=s, where=den > 1e-12 * AE)
    _unit(s)
    np.multiply(B, s, out=num)
    num += F
    e_pos = E > 0
    np.divide(num, E, out=t, where=e_pos)
    tc = np.maximum(t, 0.0)
    np.minimum(tc, 1.0, out=tc)
    np.multiply(B, tc, out=num)
    num -= C
    a_pos = A > 0
    np.divide(num, A, out=s_t, where=a_pos)
    _unit(s_t)
    redo = t != tc
    redo |= ~e_pos  # a point segment 2: s from t = 0
    np.copyto(s, s_t, where=redo)
    Y = d1 * s
    Y += r
    Z = d2 * tc
    Y -= Z
    Y *= Y
    out = Y[0] + Y[1]
    out += Y[2]
    np.sqrt(out, out=out)
    near = den <= 1e-8 * AE  # s = 0 is off by up to sin(angle)·length
    near &= a_pos
    near &= e_pos
    if near.any():  # the few pairs by their flat indices (cheaper than a boolean mask)
        idx = np.flatnonzero(near)
        g = np.take(G.reshape(5, -1), idx, axis=1)
        f1, f2, fr = (np.take(x.reshape(3, -1), idx, axis=1) for x in (d1, d2, r))
        out.reshape(-1)[idx] = _robust_differences(f1, f2, fr, g)
    return out


def _unit(x: np.ndarray) -> None:
    """x clipped to [0, 1] in place (np.clip's bounds, without its wrapper's cost)."""
    np.maximum(x, 0.0, out=x)
    np.minimum(x, 1.0, out=x)


def _robust_differences(d1, d2, r, G, ends=None) -> np.ndarray:
    """:func:`segment_distances_robust` of (3, M) differences d1 = b1 − a1, d2 = b2 − a2,
    r = a1 − a2 and their dot products G = (A, E, B, C, F) (5, M); ``ends`` (3, 4M): the end
    points a1, b1, a2, b2 less the other segment's start (default r, r + d1, −r, d2 − r)."""
    A, E, B, C, F = G
    AE = A * E
    den = AE - B * B
    ok = den > 1e-14 * np.maximum(AE, 1e-300)
    s, t = np.zeros_like(den), np.zeros_like(den)
    np.divide(B * F - C * E, den, out=s, where=ok)
    np.divide(A * F - B * C, den, out=t, where=ok)
    inside = ok & (s > 0) & (s < 1) & (t > 0) & (t < 1)
    out = np.full_like(den, np.inf)
    if inside.any():
        s, t = np.where(inside, s, 0.0), np.where(inside, t, 0.0)
        np.copyto(out, _norm(r + s * d1 - t * d2), where=inside)
    # the four ends against the other segment, in one pass over (3, 4M)
    M = den.shape[0]
    pa = np.concatenate((r, r + d1, -r, d2 - r), axis=1) if ends is None else ends
    d = np.concatenate((d2, d2, d1, d1), axis=1)
    dd = np.concatenate((E, E, A, A))
    u = np.zeros_like(dd)
    np.divide(_dot(pa, d), dd, out=u, where=dd > 0)
    _unit(u)
    pa -= u * d
    np.minimum(out, _norm(pa).reshape(4, M).min(axis=0), out=out)
    return out


def _box_bounds(a, b, box: Box, pieces: int) -> tuple[np.ndarray, np.ndarray]:
    """(lb, ub) of the box SDF's minimum over the segments a→b (…, 3): the segment cut into
    ``pieces``; on each, f ≥ f(m) − |g·d| / 2 with g a subgradient of the convex SDF at the
    piece's midpoint m and d the piece (tight when the piece runs along the box); ub: the
    least SDF at the midpoints and ends."""
    pa = (a - box.center) @ box.rotation  # box frame
    d = (b - a) @ box.rotation / pieces
    lb = ub = np.full(pa.shape[:-1], np.inf)
    for j in range(pieces):
        m = pa + (j + 0.5) * d
        q = np.abs(m) - box.half
        out = np.maximum(q, 0.0)
        no = np.sqrt(np.einsum("...i,...i->...", out, out))
        fm = no + np.minimum(q.max(axis=-1), 0.0)
        face = np.eye(3)[np.argmax(q, axis=-1)]  # inside: the nearest face's normal
        with np.errstate(invalid="ignore", divide="ignore"):
            g = np.sign(m) * np.where(no[..., None] > 0, out / no[..., None], face)
        lb = np.minimum(lb, fm - 0.5 * np.abs(np.einsum("...i,...i->...", g, d)))
        ub = np.minimum(ub, fm)
    ends = np.minimum(box_sdf(pa, box.half), box_sdf(pa + pieces * d, box.half))
    return lb, np.minimum(ub, ends)


def obstacle_distances(a, b, r, ob) -> np.ndarray:
    """Exact capsule–obstacle distances (K, N) of (3, K, N) ends, at least at every row's
    minimum (box rows: +inf where a sample's lower bound is above the row's least upper bound,
    so that it cannot hold the minimum; the exact SDF runs on the few that can)."""
    if isinstance(ob, Plane):
        n = ob.normal
        ha, hb = (n[0] * x[0] + n[1] * x[1] + n[2] * x[2] for x in (a, b))
        return np.minimum(ha, hb) - (ob.offset + r[:, None])
    if isinstance(ob, Capsule):
        pa, pb = (np.broadcast_to(x[:, None, None], a.shape) for x in (ob.a, ob.b))
        return segment_distances(a, b, pa, pb) - r[:, None] - ob.radius
    a, b = _last(a), _last(b)
    if isinstance(ob, Box):  # the exact segment–box SDF costs ~100x a point's: screen first
        K = a.shape[0]
        lb, ub = _box_bounds(a, b, ob, 1)
        rows = np.arange(K)
        # threshold per row: the exact distance at the samples of least ub and least lb
        picks = np.stack([ub.argmin(axis=1), lb.argmin(axis=1)], axis=1)
        k0, n0 = np.repeat(rows, 2), picks.reshape(-1)
        d0 = segment_box_sdf(a[k0, n0], b[k0, n0], ob).reshape(K, 2)
        thresh = d0.min(axis=1, keepdims=True) + 1e-12
        out = np.full(lb.shape, np.inf)
        k, n = np.nonzero(lb <= thresh)
        lb8, ub8 = _box_bounds(a[k, n], b[k, n], ob, 8)  # finer bounds on the candidates
        lb, ub = np.maximum(lb[k, n], lb8), np.minimum(ub[k, n], ub8)
        keep = lb <= thresh[k, 0]
        k, n, lb, ub = k[keep], n[keep], lb[keep], ub[keep]
        tight = ub - lb <= 1e-12  # where the bounds meet, ub is the distance
        out[k[tight], n[tight]] = ub[tight]
        k, n = k[~tight], n[~tight]
        out[k, n] = segment_box_sdf(a[k, n], b[k, n], ob)
        out[k0, n0] = d0.reshape(-1)
        return out - r[:, None]
    return capsule_distance(a, b, r[:, None], ob)
