"""Everything about one ``plan`` call checked before any solve: start state, duration, the
goals and waypoints, the workspace; the result is the call's :class:`~attempt.Case`."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from .._util import as_number, check_angles
from ..check.workspace import check_obstacles, check_start_state
from ..collision import Box, Capsule, Plane, Sphere, collision_model
from ..errors import InputError, TargetError
from ..nlp.spec import ProblemSpec
from ..robot.model import Robot
from ..task.goal import check_counts, goal_spec
from ..task.path_rows import PathSpec, pinned
from ..task.paths import KeepAxis, LinePath, TcpBox, check_constraints
from ..task.target import JointTarget
from ..task.task import END_MODES, CollisionSpec, TaskSpec, check_via, default_intervals, is_target
from ..tolerances import START_TOL
from .attempt import Case


def start_state(robot: Robot, order: int, q0, start) -> np.ndarray:
    m = robot.dof
    if start is not None and q0 is not None:
        raise InputError("give either q0 or start, not both")
    if start is not None:
        try:
            X0 = np.asarray(start, dtype=float)
        except (TypeError, ValueError) as e:
            raise InputError(f"start: expected numbers of shape ({order}, {m})") from e
        if X0.ndim == 1 and X0.shape == (m,):
            X0 = np.vstack([X0, np.zeros((order - 1, m))])
        if X0.shape != (order, m):
            raise InputError(
                f"start: expected shape (order, dof) = ({order}, {m}) (q, q̇, … q^(n-1)),"
                f" got {X0.shape}"
            )
    else:
        X0 = np.zeros((order, m))
        if q0 is not None:
            X0[0] = robot._vec(q0, "q0")
        elif robot.home is not None:
            X0[0] = robot.home
        else:
            bad = [f"{j + 1} ({nm!r}) [{robot.q_min[j]:.6g}, {robot.q_max[j]:.6g}]"
                   for j, nm in enumerate(robot.joint_names)
                   if not robot.q_min[j] <= 0.0 <= robot.q_max[j]]  # fmt: skip
            raise InputError(
                f"robot {robot.name!r} has no home configuration and q = 0 is outside the limits"
                f" of joint {', '.join(bad)}: pass the start configuration as q0 (or start)"
            )
    if not np.isfinite(X0).all():
        r, j = np.argwhere(~np.isfinite(X0))[0]
        raise InputError(f"start[{r}][{j}] (joint {robot.joint_names[j]!r}) is {X0[r, j]}")
    given = "q0" if q0 is not None else "start[0] (q)" if start is not None else ""
    degrees = bool(given) and check_angles(X0[0], given, angular=_revolute(robot))
    beyond = first_beyond(robot, X0[0], X0[1] if order >= 2 else None)
    if beyond is not None:
        j, what = beyond
        nm = robot.joint_names[j]
        if what == "position":
            raise InputError(
                f"start position of joint {j + 1} ({nm!r}) is {X0[0, j]:.6g} rad, outside its"
                f" limits [{robot.q_min[j]:.6g}, {robot.q_max[j]:.6g}]"
                + (" (degrees? angles are in rad)" if degrees else "")
            )
        raise InputError(
            f"start velocity of joint {j + 1} ({nm!r}) is {X0[1, j]:.6g} rad/s, beyond"
            f" v_max = {robot.v_max[j]:.6g}"
        )
    return X0


def _revolute(robot: Robot) -> list[bool]:
    """Which joints are revolute (their angles checked for degrees)."""
    return [j.kind == "revolute" for j in robot.joints]


def first_beyond(robot: Robot, q: np.ndarray, qd: np.ndarray | None) -> tuple[int, str] | None:
    """The first joint (index, "position" or "velocity") whose q lies outside its limits or
    whose q̇ (if given) exceeds v_max, by more than START_TOL; None if none does."""
    lim = robot.limits
    q = np.asarray(q, float)
    # as `not (lo <= q <= hi)` joint by joint: NaN is outside
    pos = ~((lim.q_min - START_TOL <= q) & (q <= lim.q_max + START_TOL))
    bad = pos if qd is None else pos | (np.abs(qd) > lim.v_max * (1 + START_TOL))
    if not bad.any():
        return None
    j = int(np.argmax(bad))  # the first joint: its position before its velocity
    return j, "position" if pos[j] else "velocity"


def duration_of(duration) -> float:
    if isinstance(duration, bool):  # float(True) is 1.0: a flag passed where a time belongs
        raise InputError(f"duration: expected a number of seconds, got {duration!r}")
    try:
        T = float(duration)
    except (TypeError, ValueError) as e:
        raise InputError(f"duration: expected a number of seconds, got {duration!r}") from e
    if not math.isfinite(T) or T <= 0:
        raise InputError(f"duration: {duration!r} must be a finite number > 0 [s]")
    return T



_OBSTACLES = (Plane, Sphere, Box, Capsule)


def _obstacles(obstacles) -> tuple:
    """``obstacles`` as a tuple of Plane/Sphere/Box/Capsule; anything else is an InputError."""
    if isinstance(obstacles, _OBSTACLES):
        raise InputError(f"obstacles: expected a sequence of obstacles, got one"
                         f" {type(obstacles).__name__}: pass [obstacle]")  # fmt: skip
    try:
        out = tuple(obstacles or ())
    except TypeError as e:
        raise InputError(f"obstacles: expected a sequence of Plane, Sphere, Box or Capsule,"
                         f" got {type(obstacles).__name__}") from e  # fmt: skip
    for i, ob in enumerate(out):
        if not isinstance(ob, _OBSTACLES):
            raise InputError(f"obstacles[{i}]: expected a casadi_interp Plane, Sphere, Box or"
                             f" Capsule, got {type(ob).__name__}")  # fmt: skip
    return out


def check_joint_goal(robot: Robot, g: JointTarget, what: str) -> None:
    """TargetError when a joint-space goal lies outside the joint limits or its velocity
    beyond v_max: no trajectory can end (or pass) there, whatever the duration."""
    beyond = first_beyond(robot, g.q, g.qd)
    if beyond is None:
        return
    j, kind = beyond
    nm, unit = robot.joint_names[j], "rad" if robot.joints[j].kind == "revolute" else "m"
    if kind == "position":
        raise TargetError(
            f"{what}: JointTarget.q[{j}] (joint {j + 1}, {nm!r}) is {g.q[j]:.6g} {unit},"
            f" outside its limits [{robot.q_min[j]:.6g}, {robot.q_max[j]:.6g}]"
        )
    assert g.qd is not None  # a velocity is beyond only where one was given
    raise TargetError(
        f"{what}: JointTarget.qd[{j}] (joint {j + 1}, {nm!r}) is {g.qd[j]:.6g}"
        f" {unit}/s, beyond v_max = {robot.v_max[j]:.6g}"
    )


def collision_spec(robot: Robot, obstacles, floor, self_collision, clearance, radii,
                    allowed_pairs) -> CollisionSpec | None:  # fmt: skip
    """The workspace of one call (None when there is none), validated before solving."""
    obstacles = _obstacles(obstacles)
    if not (obstacles or floor or self_collision):
        if radii or allowed_pairs:
            raise InputError("radii/allowed_pairs: give obstacles=, floor=True or"
                             " self_collision=True for them to apply")  # fmt: skip
        return None
    c = as_number(clearance, "clearance", "m", minimum=0.0)
    model = collision_model(robot, radii=radii, allowed_pairs=tuple(allowed_pairs or ()))
    spec = CollisionSpec(obstacles, bool(floor), bool(self_collision), c,
                         tuple(sorted((radii or {}).items())),
                         tuple(tuple(pr) for pr in allowed_pairs or ()), model)  # fmt: skip
    check_obstacles(robot, model, obstacles)
    return spec




def path_spec(robot: Robot, constraints, T: float | None, X0: np.ndarray, target,
              via) -> PathSpec | None:  # fmt: skip
    """The path constraints of one call (None when there are none), validated before solving:
    windows within T, a slerp's pinned orientations given, the start inside every box and
    within every KeepAxis cone that holds at t = 0."""
    cons = check_constraints(constraints, T)
    if not cons:
        return None
    pin = pinned(robot, X0[0], target, via, T or 1.0)
    for i, c in enumerate(cons):
        if isinstance(c, LinePath) and c.orientation == "slerp":
            bad = [k for k in range(len(pin.times)) if not np.all(np.isfinite(pin.rotations[k]))]
            if bad:
                what = "the target" if bad[0] == len(pin.times) - 1 else f"via[{bad[0] - 1}]"
                raise InputError(f"constraints[{i}]: LinePath orientation 'slerp' needs every"
                                 f" pinned orientation, and {what} leaves it free; give its"
                                 " orientation or use orientation='hold'")  # fmt: skip
        if isinstance(c, KeepAxis) and c.active(np.zeros(1))[0]:
            assert c.angle is not None  # required: KeepAxis raised at construction without it
            cos = float(pin.rotations[0] @ c.tool_axis @ c.axis)
            if cos < np.cos(c.angle) - 1e-9:
                raise InputError(f"constraints[{i}]: the start's tool axis is"
                                 f" {np.arccos(np.clip(cos, -1, 1)):.4g} rad from the KeepAxis"
                                 f" axis {c.axis.tolist()}, beyond angle = {c.angle:g} rad")
        if isinstance(c, TcpBox) and c.active(np.zeros(1))[0]:
            p0 = pin.positions[0]
            if np.any(p0 < c.lo) or np.any(p0 > c.hi):
                raise InputError(f"constraints[{i}]: the start's TCP {np.round(p0, 6).tolist()} m"
                                 f" is outside the TcpBox lo = {c.lo.tolist()}, hi ="
                                 f" {c.hi.tolist()} m")  # fmt: skip
    return PathSpec(cons)


def make_case(robot: Robot, spec: ProblemSpec, intervals_given: bool, target, duration, q0,
          start, via, end, obstacles, floor, self_collision, clearance, radii,
          allowed_pairs, max_duration, constraints=()) -> Case:  # fmt: skip
    """Validate everything about one call, before any solve, and state its structure."""
    s = spec
    if not is_target(target):
        raise TargetError(f"target: expected a casadi_interp.Target or JointTarget, got"
                          f" {type(target).__name__}")  # fmt: skip
    if isinstance(duration, str):
        if duration != "min":
            raise InputError(f"duration: {duration!r}: expected a number of seconds or"
                             ' "min" (the shortest feasible)')  # fmt: skip
        T = duration_of(max_duration)
    else:
        T = duration_of(duration)
    if end not in END_MODES:
        raise InputError(f"end: {end!r} is not known; valid: {list(END_MODES)}")
    via = check_via(via, None if duration == "min" else T)
    if duration == "min" and via and via[-1].time >= T:
        raise InputError(f"max_duration: {T:g} s is not after the last waypoint's time"
                         f" {via[-1].time:g} s")  # fmt: skip
    X0 = start_state(robot, s.order, q0, start)
    goals = (goal_spec(target, robot.dof),) + tuple(
        goal_spec(w.target, robot.dof) for w in via)
    for what, g in [("target", target)] + [(f"via[{i}]", w.target) for i, w in enumerate(via)]:
        if isinstance(g, JointTarget):
            check_angles(g.q, f"{what}: JointTarget.q", angular=_revolute(robot))
            check_joint_goal(robot, g, what)
    check_counts(goals[0], robot.dof, "target")
    for i, g in enumerate(goals[1:]):
        check_counts(g, robot.dof, f"via[{i}]")
    collision = collision_spec(robot, obstacles, floor, self_collision, clearance, radii,
                                allowed_pairs)  # fmt: skip
    paths = path_spec(robot, constraints, T, X0, target, via)
    task = TaskSpec(goals, end, collision, paths)
    spec = s if task.classic else dataclasses.replace(
        s, task=task, intervals=s.intervals if intervals_given or not via
        else max(s.intervals, default_intervals(len(via))))  # fmt: skip
    if collision is not None:
        check_start_state(robot, collision, X0[0])
    return Case(X0, target, T, spec, via, collision, paths)

