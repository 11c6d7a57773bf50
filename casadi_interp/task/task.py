"""The task as the NLP sees it: goals at T and at via-point times, how the arm arrives, and the
workspace (obstacles, floor, self-collision), on the dense SQP's structure.

The paper's goal is the special case of one full, exact goal at T with ``end="free"`` and no
obstacles. The NLP :mod:`casadi_interp.nlp.problem` builds from a task, for every engine:

    min  S(U)   s.t.  goal_T(q(T), q̇(T)),  goal_i(q(t_i), q̇(t_i)) for every waypoint,
                      q^(r)(T) = 0 for r = 2 … n−1 (end "smooth"),
                      limits (eq. 13) and d_j(q(t_p)) ≥ clearance at every constraint point,
                      the path constraints' rows there (:mod:`.path_rows`).

Every state is affine in U at any time (eq. 9), so a via-point at any t in (0, T) costs only
its goal rows. Parameters p: X_0 (n·m), the goals' numbers (see :func:`goal.goal_params`),
the via-point times [s], T [s].
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..collision.smooth import distance_rows, obstacle_groups, obstacle_numbers, obstacle_structure
from ..errors import InputError
from ..robot.model import Robot
from .goal import GoalSpec
from .path_rows import PathSpec
from .target import JointTarget, Target, Waypoint

END_MODES = ("free", "smooth")


@dataclass(frozen=True)
class CollisionSpec:
    """Obstacles (base frame), the floor z = 0 and self-collision, with a clearance [m].

    What shapes the NLP (``key``: each obstacle's kind and exempt links, the floor, radii,
    allowed pairs) is compared and hashed; the obstacles' numbers are NLP parameters
    (:meth:`numbers`), so one built problem serves any obstacles of the same structure."""

    obstacles: tuple = field(default=(), compare=False)
    floor: bool = False
    self_collision: bool = False
    clearance: float = 0.01
    radii: tuple[tuple[str, float], ...] = ()
    allowed_pairs: tuple[tuple[str, str], ...] = ()
    model: Any = field(default=None, compare=False, hash=False, repr=False)
    key: tuple = field(default=(), repr=False)  # the obstacles' structure: what eq/hash compare

    def __post_init__(self):
        object.__setattr__(self, "key", tuple(obstacle_structure(ob) for ob in self.obstacles))

    @property
    def n_params(self) -> int:
        return self.numbers().size

    def numbers(self) -> np.ndarray:
        """The obstacles' numbers, the floor first (:func:`collision.smooth.obstacle_numbers`)."""
        groups = obstacle_groups(self.model, self.obstacles, self.floor)
        return np.concatenate([obstacle_numbers(ob) for _, ob in groups] or [np.zeros(0)])

    def as_kwargs(self) -> dict:
        """This workspace as ``plan``'s keyword arguments (what a result records)."""
        return {"obstacles": tuple(self.obstacles), "floor": self.floor,
                "self_collision": self.self_collision, "clearance": self.clearance,
                "radii": dict(self.radii), "allowed_pairs": tuple(self.allowed_pairs)}

    def rows(self, robot: Robot, q, params=None):
        """The smooth distance rows (conservative) at the symbolic configuration q, the
        obstacles' numbers the symbols ``params`` (None: constants)."""
        return distance_rows(robot, self.model, self.obstacles, self.self_collision, q,
                             floor=self.floor, params=params)  # fmt: skip


@dataclass(frozen=True)
class TaskSpec:
    """The task's structure: goal specs (final first, then the waypoints in time order)."""

    goals: tuple[GoalSpec, ...]
    end: str = "free"
    collision: CollisionSpec | None = None
    #: task-space path constraints (:mod:`casadi_interp.task.paths`), None: none
    paths: PathSpec | None = None

    @property
    def classic(self) -> bool:
        """The paper's case: one full exact goal, end free, no workspace."""
        return (len(self.goals) == 1 and self.goals[0].is_full and self.end == "free"
                and self.collision is None and self.paths is None)  # fmt: skip


def default_intervals(n_via: int) -> int:
    """k = 6 + 3 per via-point: each waypoint adds up to 12 equality rows, 3 intervals of a
    6-joint arm add 18 controls."""
    return 6 + 3 * n_via


#: the least k for duration="min" without via-points when intervals is not given (the
#: search runs at the default k; its plan is refined exactly by splitting every interval):
#: a minimum-time motion rides its limits, and more intervals let the jounce follow them.
#: Measured on Table IV with the free-time SQP from plans at 1.15–1.6 s: k = 16 → T*
#: 0.985–1.006 s, start-dependent (local minima), and plans that overshoot torque between
#: points; k = 24 → 0.976–0.978 s from every start, each passing the dense check (an
#: iteration costs ~k²)
MIN_TIME_INTERVALS = 24


def check_via(via: Sequence[Waypoint], T: float | None) -> tuple[Waypoint, ...]:
    """Waypoints in increasing time within (0, T); refused before solving otherwise."""
    if isinstance(via, Waypoint):
        raise InputError("via: expected a sequence of Waypoint, got one Waypoint: pass [waypoint]")
    try:
        out = tuple(via or ())
    except TypeError as e:
        raise InputError(f"via: expected a sequence of Waypoint, got {type(via).__name__}") from e
    for i, w in enumerate(out):
        if not isinstance(w, Waypoint):
            raise InputError(f"via[{i}]: expected a casadi_interp.Waypoint, got"
                             f" {type(w).__name__}")  # fmt: skip
        if w.time <= 0 or (T is not None and w.time >= T):
            where = f"(0, {T:g}) s, the open interval before the final time" if T else "(0, T)"
            raise InputError(f"via[{i}].time: {w.time:g} s is outside {where}")
        if i and w.time <= out[i - 1].time:
            raise InputError(f"via[{i}].time: {w.time:g} s is not after via[{i - 1}].time ="
                             f" {out[i - 1].time:g} s; waypoints must be in increasing time")
    return out


def is_target(target: Any) -> bool:
    return isinstance(target, (Target, JointTarget))
