"""The exact distance rows of a capsule model at sampled configurations: one per link and
obstacle and per checked self pair, each the least over their capsules."""

from __future__ import annotations

from collections import OrderedDict
from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..robot.frames import link_frames_np
from ..robot.model import Robot
from .kernels import obstacle_distances, segment_distances
from .model import CollisionModel
from .smooth import obstacle_groups


class _Layout(NamedTuple):
    """What pair_rows needs of a model, independent of the samples: capsule owners and radii, the
    local end points per link, and the self pairs' capsule indices grouped by pair."""

    owner: np.ndarray  # (K,) link of each capsule
    radius: np.ndarray  # (K,)
    local: tuple[np.ndarray, ...]  # per link (3, 2 · capsules): a, b of each capsule
    pairs: tuple[tuple[int, int], ...]  # checked link pairs
    k1: np.ndarray  # capsule pairs, sorted by pair
    k2: np.ndarray
    pair_ids: np.ndarray  # pairs that have capsules on both links
    pair_first: np.ndarray  # first capsule pair of each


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
    local = tuple(np.array([x for c in cs for x in (c.a, c.b)], dtype=float).reshape(-1, 3).T
                  for cs in model.capsules)  # fmt: skip
    pairs = tuple(model.checked_pairs())
    k1, k2, pid = [], [], []
    for n, (i, j) in enumerate(pairs):
        for a in np.flatnonzero(owner == i):
            for b in np.flatnonzero(owner == j):
                k1.append(int(a))
                k2.append(int(b))
                pid.append(n)
    ids, first = np.unique(np.array(pid, dtype=int), return_index=True)
    out = _Layout(owner, r, local, pairs, np.array(k1, dtype=int), np.array(k2, dtype=int),
                  ids, first)  # fmt: skip
    _LAYOUTS[id(model)] = (model, out)
    while len(_LAYOUTS) > 32:
        _LAYOUTS.popitem(last=False)
    return out


def pair_rows(robot: Robot, model: CollisionModel, Q: np.ndarray, obstacles, floor,
          self_collision: bool) -> list[tuple[str, str, str, np.ndarray]]:  # fmt: skip
    """[(group key, body a, body b, distance (N,))]: one row per link and obstacle and per
    checked self pair, each the least over their capsules; exact at every row's minimum (box
    rows are +inf where screened out: only a row's minimum and its sample are meaningful)."""
    if len(model.links) != robot.dof:
        raise InputError(f"model: {len(model.links)} links for a robot with {robot.dof}")
    groups = obstacle_groups(model, obstacles, floor)
    lay = _layout(model)
    owner, r = lay.owner, lay.radius
    R, p = link_frames_np(robot, Q)
    N = Q.shape[0]
    ends = []  # per link (3, 2 · capsules, N): both ends of its capsules, one BLAS call
    for i, local in enumerate(lay.local):
        w = (R[:, i].reshape(N * 3, 3) @ local).reshape(N, 3, -1)
        ends.append((w + p[:, i, :, None]).transpose(1, 2, 0))
    W = np.concatenate(ends, axis=1)
    Aw, Bw = W[:, 0::2], W[:, 1::2]  # (3, K, N)
    out = []

    def least(d, ids):  # rows of d sorted by ids: (unique ids, least row per id)
        uniq, first = np.unique(ids, return_index=True)
        return uniq, np.minimum.reduceat(d, first, axis=0)

    for key, ob in groups:
        exempt = [model.links.index(x) for x in ob.exempt]
        ks = np.flatnonzero(~np.isin(owner, exempt)) if exempt else np.arange(len(r))
        if ks.size:
            uniq, d = least(obstacle_distances(Aw[:, ks], Bw[:, ks], r[ks], ob), owner[ks])
            out += [(key, model.links[u], key, d[row]) for row, u in enumerate(uniq)]
    if self_collision and lay.k1.size:
        k1, k2 = lay.k1, lay.k2
        d = segment_distances(Aw[:, k1], Bw[:, k1], Aw[:, k2], Bw[:, k2])
        d -= (r[k1] + r[k2])[:, None]
        d = np.minimum.reduceat(d, lay.pair_first, axis=0)
        for row, n in enumerate(lay.pair_ids):
            la, lb = model.links[lay.pairs[n][0]], model.links[lay.pairs[n][1]]
            out.append((f"self {la}/{lb}", la, lb, d[row]))
    return out
