"""Dense collision verification of a plan (exact distances), the start state and the obstacles."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from ..errors import InputError
from ..robot.frames import as_configurations
from ..robot.model import Robot
from .distance import capsule_distance
from .model import CollisionModel
from .pair_rows import pair_rows
from .shapes import Obstacle
from .smooth import obstacle_groups

__all__ = [
    "COLLISION_ATOL",
    "CollisionCheck",
    "CollisionViolation",
    "StartCollisionError",
    "check",
    "check_obstacles",
    "check_start",
]

#: slack on every clearance [m]: the NLP's rows are conservative (a row ≥ m implies an exact
#: distance ≥ m), so a planned trajectory needs no more than round-off here
COLLISION_ATOL = 1e-6


@dataclass(frozen=True)
class CollisionViolation:
    """The closest approach of one pair that comes nearer than the clearance: link ``body_a``
    and ``body_b`` (another link, or "floor" / "obstacle <i>") at ``time`` [s], signed
    ``distance`` [m] (negative: penetration depth) against the required ``clearance`` [m]."""

    body_a: str
    body_b: str
    time: float
    distance: float
    clearance: float

    def __str__(self) -> str:
        if self.distance < 0:
            how = f"penetrate by {-self.distance:.4g} m"
        else:
            how = f"are {self.distance:.4g} m apart"
        return (f"{self.body_a} and {self.body_b} {how} at t = {self.time:.4f} s"
                f" (clearance {self.clearance:g} m)")  # fmt: skip

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


class CollisionCheck(NamedTuple):
    """The violations (worst sample per pair, closest first) and the clearance report: the
    least exact distance [m] over the samples per group, "floor", "obstacle <i>" and
    "self <link a>/<link b>" for every checked pair."""

    violations: tuple[CollisionViolation, ...]
    clearance: dict[str, float]

    @property
    def ok(self) -> bool:
        return not self.violations


class StartCollisionError(InputError):
    """The start configuration is already in collision (or nearer than the clearance); the
    offending pairs are kept on ``.violations``."""

    def __init__(self, message: str, violations: tuple[CollisionViolation, ...] = ()):
        super().__init__(message)
        self.violations = violations


def _clearance(value: Any) -> float:
    ok = not isinstance(value, bool) and isinstance(value, (int, float, np.number))
    if not ok or not math.isfinite(value) or value < 0:
        raise InputError(f"clearance: {value!r} must be a finite number >= 0 [m]")
    return float(value)


def _samples(robot: Robot, traj_or_Q: Any, times: Any) -> tuple[np.ndarray, np.ndarray]:
    """(times (N,), Q (N, dof)): a trajectory on the dense grid of
    :func:`~casadi_interp.check.verify.check`
    (unless ``times`` is given), or configurations with their times."""
    if hasattr(traj_or_Q, "sample") and hasattr(traj_or_Q, "dense_times"):
        t = traj_or_Q.dense_times() if times is None else np.asarray(times, float).reshape(-1)
        return t, traj_or_Q.sample(t)[:, 0, :]
    Q = as_configurations(robot, traj_or_Q)
    if times is None:
        if Q.shape[0] != 1:
            raise InputError(f"times: required with {Q.shape[0]} configurations (one time each)")
        return np.zeros(1), Q
    t = np.asarray(times, float).reshape(-1)
    if t.shape != (Q.shape[0],):
        raise InputError(f"times: expected {Q.shape[0]} times [s], got shape {t.shape}")
    return t, Q


def check(robot: Robot, model: CollisionModel | None, traj_or_Q: Any, times: Any = None,
          obstacles: Sequence[Obstacle] = (), floor: Any = False, self_collision: bool = False,
          clearance: float = 0.01) -> CollisionCheck:  # fmt: skip
    """Exact collision check of a trajectory, or of configurations (N, dof) at ``times`` [s].

    A trajectory is sampled on the grid of :func:`casadi_interp.check.verify.check` (its
    ``dense_times()``) unless ``times`` is given; FK is numpy, distances are exact (not the
    NLP's smooth rows). ``floor`` True is the plane z = 0 minus the links that touch it by
    construction; options default as in ``plan``. ``model`` None: ``robot.collision_model()``.
    Returns (violations, clearance report): a pair violates when its least distance is below
    ``clearance`` − :data:`COLLISION_ATOL`."""
    c = _clearance(clearance)
    model = robot.collision_model() if model is None else model
    t, Q = _samples(robot, traj_or_Q, times)
    report: dict[str, float] = {}
    bad = []
    rows = pair_rows(robot, model, Q, obstacles, floor, self_collision)
    least = np.stack([d for *_, d in rows]).argmin(axis=1).tolist() if rows else []
    for (key, a, b, d), k in zip(rows, least):  # each row's least sample
        dk = float(d[k])
        report[key] = min(report.get(key, math.inf), dk)
        if dk < c - COLLISION_ATOL:
            bad.append(CollisionViolation(a, b, float(t[k]), dk, c))
    return CollisionCheck(tuple(sorted(bad, key=lambda v: v.distance)), report)


def check_start(robot: Robot, model: CollisionModel | None, q0: Any,
                obstacles: Sequence[Obstacle] = (), floor: Any = False,
                self_collision: bool = False, clearance: float = 0.01) -> None:  # fmt: skip
    """StartCollisionError (an InputError) naming the bodies and the distance when ``q0`` is in
    collision or nearer than ``clearance`` [m] (the plan cannot move it away at t = 0)."""
    q = np.asarray(q0, float) if not isinstance(q0, np.ndarray) else q0
    if q.ndim != 1:
        raise InputError(f"q0: expected shape ({robot.dof},), got {q.shape}")
    res = check(robot, model, q, None, obstacles, floor, self_collision, clearance)
    if res.violations:
        worst = res.violations[0]
        what = "in collision" if worst.distance < 0 else "nearer than the clearance"
        more = f" (and {len(res.violations) - 1} more pair(s))" if len(res.violations) > 1 else ""
        msg = (f"start state is {what}: {worst.body_a} and {worst.body_b} at distance"
               f" {worst.distance:+.4g} m, need >= {worst.clearance:g} m{more}")  # fmt: skip
        raise StartCollisionError(msg, res.violations)


def check_obstacles(robot: Robot, model: CollisionModel | None,
                    obstacles: Sequence[Obstacle]) -> None:  # fmt: skip
    """InputError when an obstacle contains the robot's base: the origin of the base frame or
    of the first joint (an obstacle exempting the first link is taken as its mount)."""
    model = robot.collision_model() if model is None else model
    first = model.links[0]
    points = {"base frame origin": robot.base[:3, 3],
              f"first joint ({robot.joint_names[0]!r}) origin":
              (robot.base @ robot.joints[0].origin)[:3, 3]}  # fmt: skip
    for key, ob in obstacle_groups(model, obstacles, False):
        if first in ob.exempt:
            continue
        for what, x in points.items():
            d = float(capsule_distance(x, x, 0.0, ob))
            if d < -1e-9:
                raise InputError(
                    f"obstacles[{key.split()[1]}] ({type(ob).__name__}) contains the robot's"
                    f" {what} {np.round(x, 4).tolist()} m ({-d:.4g} m inside); move it, or"
                    f" exempt {first!r} if the arm is mounted into it"
                )
