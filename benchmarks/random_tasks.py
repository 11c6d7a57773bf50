"""Seeded random tasks of every family the dense SQP plans (the C planner's agreement tests
and benchmarks/bench_cplan.py --families): ``task(robot, family, seed) -> (goal, plan kwargs)``.

The goal configuration q* is uniform in 60 % of each joint range about its centre (the
IRB-120 from rest at q = 0, T = 2 s); via-points sit at t = 1 s on q*/2; obstacles, boxes
and speeds are placed from the start's and the goal's TCP so that most tasks are feasible."""

from __future__ import annotations

import numpy as np

import casadi_interp as ci

RADII = {"link1": 0.07, "link2": 0.06, "link3": 0.06, "link4": 0.05, "link5": 0.05,
         "link6": 0.03}  # fmt: skip
FAMILIES = ("position", "axis", "tolerances", "free twist", "joint", "via pose",
            "via position", "via q", "smooth end", "obstacle", "floor", "self collision",
            "line path", "keep axis", "tcp speed", "tcp acceleration", "tcp box")  # fmt: skip


def task(robot: ci.Robot, family: str, seed: int) -> tuple[ci.Target | ci.JointTarget, dict]:
    """The goal and the ``plan`` keywords of task ``seed`` of ``family``."""
    rng = np.random.default_rng(seed)
    mid, half = 0.5 * (robot.q_min + robot.q_max), 0.5 * (robot.q_max - robot.q_min)
    q = mid + 0.6 * half * rng.uniform(-1, 1, robot.dof)
    T = robot.fk(q)
    p, R = T[:3, 3], T[:3, :3]
    full = ci.Target(position=p, orientation=R)
    p0 = robot.fk(np.zeros(robot.dof))[:3, 3]
    qv = 0.5 * q
    if family == "position":
        return ci.Target(position=p), {}
    if family == "axis":
        return ci.Target(position=p, axis=R[:, 2]), {}
    if family == "tolerances":
        return ci.Target(position=p, orientation=R, position_tolerance=0.002,
                         orientation_tolerance=0.02), {}  # fmt: skip
    if family == "free twist":
        return ci.Target(position=p, orientation=R, linear_velocity=None,
                         angular_velocity=None), {}  # fmt: skip
    if family == "joint":
        return ci.JointTarget(q=q), {}
    if family == "via pose":
        Tv = robot.fk(qv)
        return full, {"via": [ci.Waypoint(1.0, ci.Target(position=Tv[:3, 3],
                                                         orientation=Tv[:3, :3]))]}  # fmt: skip
    if family == "via position":
        return full, {"via": [ci.Waypoint(1.0, ci.Target(position=robot.fk(qv)[:3, 3]))]}
    if family == "via q":
        return full, {"via": [ci.Waypoint(1.0, q=qv)]}
    if family == "smooth end":
        return full, {"end": "smooth"}
    if family == "obstacle":  # a small sphere well off the straight line between the TCPs
        c = 0.5 * (p0 + p) + np.array([0.0, 0.0, 0.35])
        return full, {"obstacles": [ci.Sphere(center=c, radius=0.04)]}
    if family == "floor":
        return full, {"floor": True, "radii": RADII}
    if family == "self collision":
        return full, {"self_collision": True, "radii": RADII}
    if family == "line path":
        return ci.Target(position=p), {"constraints": [ci.LinePath(0.05)]}
    if family == "keep axis":
        return full, {"constraints": [ci.KeepAxis(R[:, 2] + robot.fk(np.zeros(robot.dof))[:3, 2],
                                                  angle=2.0)]}  # fmt: skip
    if family == "tcp speed":
        return full, {"constraints": [ci.MaxTcpSpeed(1.0)]}
    if family == "tcp acceleration":
        return full, {"constraints": [ci.MaxTcpAcceleration(3.0)]}
    if family == "tcp box":
        lo, hi = np.minimum(p0, p) - 0.15, np.maximum(p0, p) + 0.15
        return full, {"constraints": [ci.TcpBox(lo, hi)]}
    raise ValueError(f"family {family!r}: not one of {FAMILIES}")


#: the agreement tests' combined tasks: each family once, a few to a structure (one compile
#: each); the goal is the first family's, the keywords are merged
GROUPS = {"A": ("position", "via position", "smooth end"),
          "B": ("axis", "via q", "obstacle"),
          "C": ("tolerances", "floor", "tcp box"),
          "D": ("free twist", "self collision", "keep axis"),
          "E": ("joint", "tcp speed", "tcp acceleration"),
          "F": ("via pose", "line path", "obstacle")}  # fmt: skip


def combined(robot: ci.Robot, families, seed: int) -> tuple[ci.Target | ci.JointTarget, dict]:
    """The goal of ``families[0]``'s task ``seed`` with every family's keywords (constraints
    concatenated); a family name alone is its own task."""
    if isinstance(families, str):
        families = GROUPS.get(families, (families,))
    goal, kw = task(robot, families[0], seed)
    kw = dict(kw)
    for fam in families[1:]:
        for key, val in task(robot, fam, seed)[1].items():
            kw[key] = [*kw[key], *val] if key == "constraints" and key in kw else val
    return goal, kw
