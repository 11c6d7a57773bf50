"""The outcome of a plan (:class:`PlanResult`) and of each attempt (:class:`AttemptRecord`);
saved and loaded through :mod:`.serialize` (the JSON form)."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from .._util import readonly
from ..check.paths import PathViolation
from ..check.verify import Violation
from ..collision.checker import CollisionViolation
from ..motion.segments import SegmentedTrajectory
from ..motion.trajectory import Trajectory
from ..robot.model import Robot
from ..task.target import JointTarget, Target
from ..viewer import write_html
from . import export, serialize
from .summary import one_line, short, summary_text


class LazyMapping(Mapping):
    """A read-only mapping that ``make()`` computes on first access, once (the clearance
    report of a result: who reads it pays for it, a plan that nobody asks does not). It
    compares, prints, copies and pickles as the plain dict it stands for. ``recipe``: plain
    data from which whoever made it can make it again elsewhere (a batch worker sends it
    instead of the mapping, :func:`~.serialize.result_to_dict` with ``wire``)."""

    __slots__ = ("_data", "_make", "recipe")

    def __init__(self, make: Callable[[], Mapping], recipe: Any = None):
        self._make: Callable[[], Mapping] | None = make
        self._data: Mapping | None = None
        self.recipe = recipe

    @property
    def pending(self) -> bool:
        """Not computed yet."""
        return self._data is None

    def _get(self) -> Mapping:
        if self._data is None:
            make, self._make = self._make, None
            self._data = MappingProxyType(dict(make()))  # type: ignore[misc]
        return self._data

    def __getitem__(self, key):
        return self._get()[key]

    def __iter__(self):
        return iter(self._get())

    def __len__(self) -> int:
        return len(self._get())

    def __repr__(self) -> str:
        return repr(dict(self._get()))

    def __reduce__(self):
        return (dict, (dict(self._get()),))


def _frozen(m: Mapping | None) -> Mapping:
    if type(m) is not dict and isinstance(m, LazyMapping):  # (a dict skips the ABC check)
        return m
    return MappingProxyType(dict(m or {}))


@dataclass(frozen=True)
class AttemptRecord:
    """One attempt of a plan: which problem and seed, what the solver said, what it cost."""

    name: str
    status: str
    success: bool
    iterations: int = 0
    time: float = 0.0
    message: str = ""
    violations: int = 0
    stage1_loss: float | None = None
    loss_history: tuple[float, ...] = ()
    objective_history: tuple[float, ...] = ()
    violation_history: tuple[float, ...] = ()
    #: the engine that ran it: "sqp", "ipopt", "slsqp", …, "c" (the compiled C planner);
    #: "" for records that ran no solver (workspace check, minimum-time search summary)
    solver: str = ""

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v)
                for k, v in self.__dict__.items()}  # fmt: skip

    @classmethod
    def from_dict(cls, d: Mapping) -> AttemptRecord:
        known: dict[str, Any] = {k: (tuple(v) if isinstance(v, list) else v) for k, v in d.items()
                 if k in cls.__dataclass_fields__}  # fmt: skip
        fields: dict[str, Any] = {"status": "", "success": False, **known}
        return cls(**fields)


@dataclass(frozen=True)
class PlanResult:
    """The outcome of :func:`~casadi_interp.plan`: status, metrics, the controls, the exact
    trajectory, and the evidence (violations on the dense grid, every attempt's record).

    ``problem`` (read-only) holds what was solved: order, intervals, formulation,
    constraint_points, smoothness, solver, duration [s] and start (order × dof).

    A spliced plan (:func:`casadi_interp.splice`) holds a SegmentedTrajectory; its
    ``controls`` are those of the first segment (each segment has its own)."""

    success: bool
    status: str
    violations: tuple[Violation | CollisionViolation | PathViolation, ...]  # limits, then
    # collisions, then path constraints
    loss: float
    iterations: int
    solve_time: float
    build_time: float
    loss_history: np.ndarray
    controls: np.ndarray
    trajectory: Trajectory | SegmentedTrajectory
    target: Target | JointTarget | None  # None: read from a file that had no target
    robot: Robot = field(repr=False)
    problem: Mapping[str, Any] = field(default_factory=dict)
    errors: Mapping[str, float] = field(default_factory=dict)
    max_ratio: Mapping[str, float] = field(default_factory=dict)
    attempts: tuple[AttemptRecord, ...] = ()
    winner: str = ""
    message: str = ""
    dense_samples: int = 0
    #: after a failure: a duration [s] at which the planner found a plan within every limit
    #: (planned and dense-checked), or an estimate when none was found; None otherwise
    suggested_duration: float | None = None
    #: least distances along the plan [m]: "floor" (link axes above z = 0, links that touch
    #: it by construction exempt), "self <a>/<b>" (link axes), and with a workspace its exact
    #: capsule distances, "obstacle <i>" included; reported on every plan, never a failure
    #: (made when first read: a :class:`LazyMapping`)
    clearance: Mapping[str, float] = field(default_factory=dict)
    extras: Mapping[str, Any] = field(default_factory=dict)
    #: the task-space path constraints planned with (LinePath, MaxTcpSpeed, …)
    constraints: tuple = ()
    #: per constraint ("line_path[0]", …) and quantity its worst value on the dense grid:
    #: {"value", "limit", "time" [s]}
    constraint_report: Mapping[str, Any] = field(default_factory=dict)
    #: the via-points planned through (Waypoint objects)
    via: tuple = ()
    #: the workspace planned in, as ``plan``'s keyword arguments (obstacles, floor,
    #: self_collision, clearance, radii, allowed_pairs); empty without one. Re-plan with
    #: ``ci.plan(robot, target, T, via=result.via, **result.workspace)``
    workspace: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "violations", tuple(self.violations))
        object.__setattr__(self, "loss_history", readonly(self.loss_history))
        object.__setattr__(self, "controls", readonly(self.controls))
        object.__setattr__(self, "attempts", tuple(
            a if isinstance(a, AttemptRecord) else AttemptRecord.from_dict(a)
            for a in self.attempts))  # fmt: skip
        object.__setattr__(self, "constraints", tuple(self.constraints))
        object.__setattr__(self, "via", tuple(self.via))
        for f in ("problem", "errors", "max_ratio", "extras", "clearance", "constraint_report",
                  "workspace"):
            object.__setattr__(self, f, _frozen(getattr(self, f)))

    @property
    def duration(self) -> float:
        """T [s] of the plan."""
        return float(self.trajectory.duration)

    def save(self, path: str | Path) -> None:
        """Write the result as JSON (atomically); :func:`load_result` reads it back."""
        serialize.save_result(self, path)

    def to_csv(self, path: str | Path, rate: float = 1000.0) -> Path:
        """Write the ``trajectory.csv`` that ``--out`` writes (t, q, q̇, q̈, τ at ``rate`` [Hz],
        t = T included), atomically; the folder must exist."""
        return export.write_csv(self, path, rate)

    def to_joint_trajectory(self, rate: float = 100.0) -> dict:
        """The plan as a dict in the layout of ROS ``trajectory_msgs/JointTrajectory``, sampled
        at ``rate`` [Hz] with the last point exactly at T (see :func:`export.joint_trajectory`)."""
        return export.joint_trajectory(self, rate)

    def save_joint_trajectory(self, path: str | Path, rate: float = 100.0) -> Path:
        """Write :meth:`to_joint_trajectory` as ``.json``, or ``.yaml``/``.yml`` (PyYAML)."""
        return export.save_joint_trajectory(self, path, rate)

    def to_html(self, path: str | Path, **scene: Any) -> Path:
        """Write the plan as an interactive 3-D scene (the ``scene.html`` of ``--out``): one
        self-contained page, three.js inlined, nothing loaded from the network; ``scene``:
        obstacles, via, floor, radii, samples, title (:func:`casadi_interp.viewer.plan_scene`),
        atomically; the folder must exist."""
        return write_html(self, path, **scene)

    def summary(self) -> str:
        """A few human-readable lines: status, cost, final errors, limit ratios, violations."""
        return summary_text(self)

    def __str__(self) -> str:  # a few lines; summary() has the rest
        return short(self)

    def __repr__(self) -> str:  # one line, no arrays
        return one_line(self)


def result_from_dict(d: Mapping, robot: Robot | None = None) -> PlanResult:
    """The result of :func:`~.serialize.result_to_dict` (``robot``: reuse this one instead of
    rebuilding it from ``d["robot"]``); the trajectory is rebuilt exactly."""
    return PlanResult(**serialize.result_fields(d, robot))


def load_result(path: str | Path) -> PlanResult:
    """Read a result written by ``PlanResult.save``; the trajectory is rebuilt exactly."""
    return result_from_dict(serialize.read_result_file(path))
