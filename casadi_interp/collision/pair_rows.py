"""The exact distance rows of a capsule model at sampled configurations: one per link and
obstacle and per checked self pair, each the least over their capsules."""

from __future__ import annotations

from collections import OrderedDict
from typing import NamedTuple

import numpy as np

from .._util import evict_lru
from ..errors import InputError
from ..robot.frames import link_transforms_cols
from ..robot.model import Robot
from .kernels import obstacle_distances, segment_distances_stacked
from .model import CollisionModel
from .shapes import Plane
from .smooth import default_floor, obstacle_groups


class _Layout(NamedTuple):
    """What pair_rows needs of a model, independent of the samples: capsule owners and radii, the
    local end points per link, and the self pairs' capsule indices grouped by pair."""

    owner: np.ndarray  # (K,) link of each capsule
    radius: np.ndarray  # (K,)
    ends: np.ndarray  # (2K, 4 · dof): [a; 1] then [b; 1] of each capsule in its link's columns
    pairs: tuple[tuple[int, int], ...]  # checked link pairs
    k1: np.ndarray  # capsule pairs, sorted by pair
    k2: np.ndarray
    pair_ids: np.ndarray  # pairs that have capsules on both links
    pair_first: np.ndarray  # first capsule pair of each
    radii: np.ndarray  # (P, 1): r[k1] + r[k2]
    #: (3P,) each: the capsule pairs' differences d1 = b1 − a1, d2 = b2 − a2, r = a1 − a2 as
    #: end rows plus − end rows minus (all d1, then all d2, then all r)
    plus: np.ndarray
    minus: np.ndarray
    floor: Plane  # the model's default floor (smooth.default_floor)
    #: per exempt tuple, made on first use: (capsules checked, their links, each link's first)
    kept: dict[tuple[str, ...], tuple[np.ndarray, np.ndarray, np.ndarray]]


_LAYOUTS: OrderedDict[int, tuple[CollisionModel, _Layout]] = OrderedDict()


def _layout(model: CollisionModel) -> _Layout:
    """The model's :class:`_Layout`, cached per model object (the entry holds the model, so
    its id stays unique while cached)."""
    hit = _LAYOUTS.get(id(model))
    if hit is not None and hit[0] is model:
        _LAYOUTS.move_to_end(id(model))
        return hit[1]
    owner = np.array([i for i, caps in enumerate(model.capsules) for _ in caps], dtype=int)
    r = np.array([c.radius for cs in model.capsules for c in cs], dtype=float)
    caps = [(i, c) for i, cs in enumerate(model.capsules) for c in cs]
    K = len(caps)
    ends = np.zeros((2 * K, 4 * len(model.capsules)))
    for k, (i, c) in enumerate(caps):  # world end = [R_i | p_i] [x; 1]
        ends[k, 4 * i : 4 * i + 4] = (*c.a, 1.0)
        ends[K + k, 4 * i : 4 * i + 4] = (*c.b, 1.0)
    pairs = tuple(model.checked_pairs())
    k1, k2, pid = [], [], []
    for n, (i, j) in enumerate(pairs):
        for a in np.flatnonzero(owner == i):
            for b in np.flatnonzero(owner == j):
                k1.append(int(a))
                k2.append(int(b))
                pid.append(n)
    i1, i2 = np.array(k1, dtype=int), np.array(k2, dtype=int)
    ends.setflags(write=False)
    ids, first = np.unique(np.array(pid, dtype=int), return_index=True)
    plus, minus = np.concatenate([K + i1, K + i2, i1]), np.concatenate([i1, i2, i2])
    out = _Layout(owner, r, ends, pairs, i1, i2, ids, first, (r[i1] + r[i2])[:, None], plus,
                  minus, default_floor(model), {})  # fmt: skip
    _LAYOUTS[id(model)] = (model, out)
    evict_lru(_LAYOUTS, 32)
    return out


def pair_rows(robot: Robot, model: CollisionModel, Q: np.ndarray, obstacles, floor,
          self_collision: bool) -> list[tuple[str, str, str, np.ndarray]]:  # fmt: skip
    """[(group key, body a, body b, distance (N,))]: one row per link and obstacle and per
    checked self pair, each the least over their capsules; exact at every row's minimum (box
    rows are +inf where screened out: only a row's minimum and its sample are meaningful)."""
    if len(model.links) != robot.dof:
        raise InputError(f"model: {len(model.links)} links for a robot with {robot.dof}")
    lay = _layout(model)
    groups = obstacle_groups(model, obstacles, lay.floor if floor is True else floor)
    owner, r = lay.owner, lay.radius
    T = link_transforms_cols(robot, Q)  # (3, dof, 4, N)
    K = r.size
    W = np.matmul(lay.ends, T.reshape(3, 4 * robot.dof, -1))  # every capsule end, one product
    Aw, Bw = W[:, :K], W[:, K:]  # (3, K, N)
    out = []

    for key, ob in groups:
        kept = lay.kept.get(ob.exempt)
        if kept is None:  # capsules sorted by link: each link's least row by one reduceat
            exempt = [model.links.index(x) for x in ob.exempt]
            ks = np.flatnonzero(~np.isin(owner, exempt))
            kept = lay.kept[ob.exempt] = (ks, *np.unique(owner[ks], return_index=True))
        ks, uniq, first = kept
        if ks.size:
            d = np.minimum.reduceat(obstacle_distances(Aw[:, ks], Bw[:, ks], r[ks], ob), first,
                                    axis=0)  # fmt: skip
            out += [(key, model.links[u], key, d[row]) for row, u in enumerate(uniq)]
    if self_collision and lay.k1.size:
        V = np.subtract(np.take(W, lay.plus, axis=1), np.take(W, lay.minus, axis=1))
        d = segment_distances_stacked(V.reshape(3, 3, lay.k1.size, -1))
        d -= lay.radii
        d = np.minimum.reduceat(d, lay.pair_first, axis=0)
        for row, n in enumerate(lay.pair_ids):
            la, lb = model.links[lay.pairs[n][0]], model.links[lay.pairs[n][1]]
            out.append((f"self {la}/{lb}", la, lb, d[row]))
    return out
