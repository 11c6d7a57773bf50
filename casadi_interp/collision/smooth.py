"""Differentiable CasADi distance rows for the NLP: every row is a conservative signed distance.

Formulations (x the exact signed distance, ε = ``eps``, τ = ``tolerance``; all rows ≤ x
wherever x ≥ 0, i.e. a row ≥ m implies a true clearance ≥ m):

* capsule–plane: one row per capsule end, n·x_end − offset − r. Linear in the end points, and
  the minimum of a linear function over a segment is at an end, so the rows are exact.
* capsule–sphere and point–segment in general: |c − (a + t(b − a))| with t clamped to [0, 1].
  The clamp has kinks but the distance does not: by the envelope theorem ∂d/∂t = 0 wherever t is
  free and dt = 0 where it is clamped, so AD through fmin/fmax gives the exact gradient of a C¹
  function. The norm is √(|v|² + ε²) − ε ∈ [|v| − ε, |v|], smooth even on the segment.
* capsule–box and capsule–capsule (self): the capsule (length L, radius r) is covered by n balls
  of radius R = √(r² + (h/2)²) centred at spacing h = L/(n − 1) along its axis, n the least with
  R − r ≤ τ. The balls contain the capsule (a point within r of the axis is within h/2 along the
  axis from a centre), and lie inside the capsule dilated by R − r, so each pair's minimum row
  lies in [x − τ − ε, x]. Ball–box uses the box SDF with its outside part smoothed,
  √(|max(|p| − h, 0)|² + ε²) − ε + min(maxₖ(|pₖ| − hₖ), 0); ball–capsule is point–segment
  (above) against the other capsule's exact segment, so only the shorter capsule is split.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import casadi as ca
import numpy as np

from ..errors import InputError
from ..robot.model import Robot
from ..symbolic.kinematics import const, link_frames
from .model import CollisionModel
from .shapes import Box, Capsule, Obstacle, Plane, Sphere

__all__ = ["distance_rows", "sphere_cover", "default_floor", "obstacle_groups",
           "obstacle_numbers", "obstacle_structure"]


def default_floor(model: CollisionModel) -> Plane:
    """The plane z = 0 of the base frame, solid below, exempting the links that touch it by
    construction (:attr:`CollisionModel.floor_exempt`)."""
    return Plane((0.0, 0.0, 1.0), 0.0, exempt=model.floor_exempt)


def obstacle_groups(model: CollisionModel, obstacles: Sequence[Obstacle], floor) -> list:
    """[(group key, obstacle)]: "floor" first (``floor`` True, a Plane, or False), then
    "obstacle <i>"; every exempt name is checked against the model."""
    out: list[tuple[str, Obstacle]] = []
    if floor is True:
        out.append(("floor", default_floor(model)))
    elif isinstance(floor, Plane):
        out.append(("floor", floor))
    elif floor not in (False, None):
        raise InputError(f"floor: {floor!r} must be True, False or a Plane")
    for i, ob in enumerate(obstacles):
        if not isinstance(ob, (Plane, Sphere, Box, Capsule)):
            raise InputError(
                f"obstacles[{i}]: {type(ob).__name__} is not an obstacle; valid: Plane, Sphere,"
                " Box, Capsule"
            )
        out.append((f"obstacle {i}", ob))
    for key, ob in out:
        model.check_names(ob.exempt, f"{key} exempt")
    return out


def sphere_cover(capsule: Capsule, tolerance: float) -> tuple[np.ndarray, float]:
    """(centres (n, 3), R): the fewest balls along the axis with R − r ≤ ``tolerance`` whose
    union contains the capsule."""
    L, r = capsule.length, capsule.radius
    if L == 0:
        return capsule.a[None], r
    h_max = 2 * math.sqrt(tolerance * (2 * r + tolerance))
    n = max(2, math.ceil(L / h_max - 1e-12) + 1)
    h = L / (n - 1)
    s = np.linspace(0.0, 1.0, n)[:, None]
    return capsule.a + s * (capsule.b - capsule.a), math.sqrt(r * r + h * h / 4)


def _norm(v, eps: float):
    return ca.sqrt(ca.sumsqr(v) + eps * eps) - eps


def _point_segment(c, a, b, degenerate: bool, eps: float):
    if degenerate:
        return _norm(c - a, eps)
    d = b - a
    t = ca.fmin(ca.fmax(ca.dot(c - a, d) / ca.dot(d, d), 0), 1)
    return _norm(c - a - t * d, eps)


def _box_sdf(p, half, eps: float):
    q = ca.fabs(p) - half
    outside = ca.sqrt(ca.sumsqr(ca.fmax(q, 0)) + eps * eps) - eps
    return outside + ca.fmin(ca.mmax(q), 0)


def _to_world(R, p, x: np.ndarray):
    return p + ca.mtimes(R, const(x)) if np.any(x) else p


def obstacle_numbers(ob: Obstacle) -> np.ndarray:
    """The obstacle's numbers as NLP parameters: a Plane (normal, offset), a Sphere (center,
    radius), a Capsule (a, b, radius), a Box (center, half sizes, rotation row-major)."""
    if isinstance(ob, Plane):
        return np.r_[ob.normal, ob.offset]
    if isinstance(ob, Sphere):
        return np.r_[ob.center, ob.radius]
    if isinstance(ob, Capsule):
        return np.r_[ob.a, ob.b, ob.radius]
    return np.r_[ob.center, ob.half, ob.rotation.ravel()]


def obstacle_structure(ob: Obstacle) -> tuple:
    """What shapes an obstacle's rows besides its numbers: its kind, exempt links, and for a
    capsule whether it is a point (a = b)."""
    deg = isinstance(ob, Capsule) and ob.length == 0
    return (type(ob).__name__, ob.exempt, deg)


def _obstacle_rows(ob, P, caps_w, caps, link, key, tol, eps):
    """Rows of one obstacle whose numbers are the symbols P (laid out as
    :func:`obstacle_numbers`) against one link's capsules."""
    rows, labels = [], []
    for k, ((a, b), cap) in enumerate(zip(caps_w, caps)):
        tag = f"{key}: {link}[{k}]"
        L0 = cap.length == 0
        if isinstance(ob, Plane):
            for end, x in (("a", a),) if L0 else (("a", a), ("b", b)):
                rows.append(ca.dot(P[0:3], x) - P[3] - cap.radius)
                labels.append(f"{tag} end {end}")
        elif isinstance(ob, Sphere):
            rows.append(_point_segment(P[0:3], a, b, L0, eps) - P[3] - cap.radius)
            labels.append(tag)
        elif isinstance(ob, Capsule):
            deg = ob.length == 0
            centres, R = sphere_cover(cap, tol)
            for j, c in enumerate(_ball_centres(a, b, centres, cap)):
                d = _point_segment(c, P[0:3], P[3:6], deg, eps)
                rows.append(d - P[6] - R)
                labels.append(f"{tag} ball {j}")
        else:  # Box: rotation row-major, so reshape (column-major) gives Rᵀ
            centres, R = sphere_cover(cap, tol)
            Rt, c0 = ca.reshape(P[6:15], 3, 3), P[0:3]
            for j, c in enumerate(_ball_centres(a, b, centres, cap)):
                rows.append(_box_sdf(ca.mtimes(Rt, c - c0), P[3:6], eps) - R)
                labels.append(f"{tag} ball {j}")
    return rows, labels


def _ball_centres(a, b, centres: np.ndarray, cap: Capsule):
    """World ball centres as affine combinations of the world end points."""
    if cap.length == 0:
        return [a]
    s = (centres - cap.a) @ (cap.b - cap.a) / cap.length**2
    return [a + float(si) * (b - a) for si in s]


def distance_rows(
    robot: Robot,
    model: CollisionModel,
    obstacles: Sequence[Obstacle] = (),
    self_collision: bool = True,
    q_sym: ca.SX | None = None,
    *,
    floor: bool | Plane = True,
    tolerance: float = 0.005,
    eps: float = 1e-6,
    params: ca.SX | None = None,
) -> tuple[ca.SX, list[str]]:
    """Signed-distance rows [m] (column SX) of the arm against the floor, each obstacle and
    itself, as functions of ``q_sym`` (dof SX), with one label per row
    ("<group>: <link>[<capsule>] <part>"; groups as in :func:`min_clearance`).

    ``params``: symbols for the obstacles' numbers (:func:`obstacle_numbers` of each group in
    order, floor first), so one built problem serves any obstacles of the same structure;
    None: the numbers are constants.

    A constraint row ≥ m guarantees a true clearance ≥ m; rows underestimate it by at most
    ``tolerance`` + ``eps`` [m] (exact for planes). See the module docstring."""
    if q_sym is None or q_sym.shape != (robot.dof, 1):
        raise InputError(f"q_sym: expected a ({robot.dof}, 1) CasADi symbol, got {q_sym!r}")
    if len(model.links) != robot.dof:
        raise InputError(
            f"model: {len(model.links)} links for a robot with {robot.dof} (model of"
            f" {model.robot_name!r}, robot {robot.name!r})"
        )
    for what, v in (("tolerance", tolerance), ("eps", eps)):
        if not (isinstance(v, (int, float)) and v > 0 and math.isfinite(v)):
            raise InputError(f"{what}: {v!r} must be a finite number > 0 [m]")
    groups = obstacle_groups(model, obstacles, floor)
    frames = link_frames(robot, q_sym)
    world = [[(_to_world(R, p, c.a), _to_world(R, p, c.b)) for c in caps]
             for (R, p), caps in zip(frames, model.capsules)]  # fmt: skip
    rows: list = []
    labels: list[str] = []
    numbers = [obstacle_numbers(ob) for _, ob in groups]
    syms: ca.SX | ca.DM
    if params is None:
        syms = const(np.concatenate(numbers)) if numbers else ca.DM(0, 1)
    else:
        syms = params
    if syms.numel() != sum(v.size for v in numbers):
        raise InputError(f"params: {syms.numel()} symbols for"
                         f" {sum(v.size for v in numbers)} obstacle numbers")  # fmt: skip
    off = 0
    for (key, ob), vals in zip(groups, numbers):
        P, off = syms[off: off + vals.size], off + vals.size
        for i, link in enumerate(model.links):
            if link in ob.exempt:
                continue
            r, lab = _obstacle_rows(ob, P, world[i], model.capsules[i], link, key, tolerance,
                                    eps)  # fmt: skip
            rows += r
            labels += lab
    if self_collision:
        for i, j in model.checked_pairs():
            key = f"self {model.links[i]}/{model.links[j]}"
            for ki, ci in enumerate(model.capsules[i]):
                for kj, cj in enumerate(model.capsules[j]):
                    (a1, b1), (a2, b2) = world[i][ki], world[j][kj]
                    if ci.length > cj.length:  # split the shorter capsule into balls
                        ci, cj, a1, b1, a2, b2 = cj, ci, a2, b2, a1, b1
                    centres, R = sphere_cover(ci, tolerance)
                    for m, c in enumerate(_ball_centres(a1, b1, centres, ci)):
                        d = _point_segment(c, a2, b2, cj.length == 0, eps)
                        rows.append(d - R - cj.radius)
                        labels.append(f"{key}: [{ki}]/[{kj}] ball {m}")
    return (ca.vertcat(*rows) if rows else ca.SX(0, 1)), labels
