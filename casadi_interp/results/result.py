"""The outcome of a plan (:class:`PlanResult`), its summary, and JSON save/load.

The JSON result format (``format_version`` 3; see docs/api.md): SI units throughout, floats
round-trip exactly; a spliced plan stores its ``segments`` (t0, duration, start, controls each);
version 1 (no ``format_version``) and 2 files still load."""

from __future__ import annotations

import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from .._util import atomic_write, readonly
from ..check.paths import PathViolation
from ..check.verify import Violation
from ..collision.checker import CollisionViolation
from ..collision.tables import parse_workspace, workspace_table
from ..errors import InputError
from ..motion.segments import SegmentedTrajectory
from ..motion.trajectory import Trajectory
from ..robot.model import Joint, Limits, LinkInertia, Robot
from ..task.paths import constraint_from_dict
from ..task.target import JointTarget, Target, Waypoint, target_from_dict
from ..viewer import write_html
from . import export
from .summary import one_line, short, summary_text

SCHEMA = "casadi-interp-result/1"
FORMAT_VERSION = 3


class LazyMapping(Mapping):
    """A read-only mapping that ``make()`` computes on first access, once (the clearance
    report of a result: who reads it pays for it, a plan that nobody asks does not). It
    compares, prints, copies and pickles as the plain dict it stands for."""

    __slots__ = ("_data", "_make")

    def __init__(self, make: Callable[[], Mapping]):
        self._make: Callable[[], Mapping] | None = make
        self._data: Mapping | None = None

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
    return m if isinstance(m, LazyMapping) else MappingProxyType(dict(m or {}))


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
        save_result(self, path)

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


def robot_to_dict(robot: Robot) -> dict:
    return {
        "name": robot.name,
        "source": dict(robot.source),
        "fingerprint": robot.fingerprint,
        "joints": [
            {"name": j.name, "kind": j.kind, "origin": j.origin.tolist(), "axis": j.axis.tolist()}
            for j in robot.joints
        ],  # fmt: skip
        "links": [
            {
                "name": li.name,
                "mass": li.mass,
                "com": li.com.tolist(),
                "inertia": li.inertia.tolist(),
            }
            for li in robot.links
        ],  # fmt: skip
        "limits": {
            f: getattr(robot.limits, f).tolist()
            for f in ("q_min", "q_max", "v_max", "tau_max", "a_max", "j_max")
        },  # fmt: skip
        "gravity": robot.gravity.tolist(),
        "base": robot.base.tolist(),
        "tool": robot.tool.tolist(),
        "home": None if robot.home is None else robot.home.tolist(),
        "collision_radii": list(robot.collision_radii),
    }


def robot_from_dict(d: dict) -> Robot:
    joints = tuple(Joint(j["name"], j["kind"], j["origin"], j["axis"]) for j in d["joints"])
    links = tuple(
        LinkInertia(li["mass"], li["com"], li["inertia"], li["name"]) for li in d["links"]
    )
    lim = Limits(**{k: np.array(v, float) for k, v in d["limits"].items()},
                 names=tuple(j.name for j in joints))  # fmt: skip
    return Robot(d["name"], joints, links, lim, d["gravity"], d["base"], d["tool"],
                 source=dict(d.get("source", {})), home=d.get("home"),
                 collision_radii=tuple(d.get("collision_radii", ())))  # fmt: skip


def result_to_dict(res: PlanResult) -> dict:
    return {
        "schema": SCHEMA,
        "format_version": FORMAT_VERSION,
        "success": res.success,
        "status": res.status,
        "loss": res.loss,
        "iterations": res.iterations,
        "solve_time": res.solve_time,
        "build_time": res.build_time,
        "loss_history": [float(x) for x in res.loss_history],
        "controls": res.controls.tolist(),
        "start": res.trajectory.start.tolist(),
        "duration": res.trajectory.duration,
        "segments": _segments_to_list(res.trajectory),
        "target": None if res.target is None else res.target.to_dict(),
        "problem": dict(res.problem),
        "errors": dict(res.errors),
        "max_ratio": dict(res.max_ratio),
        "violations": [v.to_dict() for v in res.violations],
        "attempts": [a.to_dict() for a in res.attempts],
        "winner": res.winner,
        "message": res.message,
        "dense_samples": res.dense_samples,
        "suggested_duration": res.suggested_duration,
        "clearance": dict(res.clearance),
        "extras": dict(res.extras),
        "constraints": [c.to_dict() for c in res.constraints],
        "constraint_report": _plain(res.constraint_report),
        "via": [w.to_dict() for w in res.via],
        "workspace": workspace_table(res.workspace),
        "final_state": {"time": res.trajectory.duration,
                        "q": res.trajectory.state(res.trajectory.duration)[0].tolist(),
                        "qd": (res.trajectory.state(res.trajectory.duration)[1].tolist()
                               if res.trajectory.order >= 2 else None)},
        "robot": robot_to_dict(res.robot),
    }


def _segments_to_list(traj) -> list[dict] | None:
    if not isinstance(traj, SegmentedTrajectory):
        return None
    return [{"t0": t0, "duration": s.duration, "start": s.start.tolist(),
             "controls": s.controls.tolist()} for t0, s in traj.segments]  # fmt: skip


def _trajectory_from_dict(d: Mapping, robot: Robot):
    segs = d.get("segments")
    if not segs:
        return Trajectory(d["duration"], np.array(d["start"]), np.array(d["controls"]),
                          robot=robot)  # fmt: skip
    parts = [(g["t0"], Trajectory(g["duration"], np.array(g["start"]), np.array(g["controls"]),
                                  robot=robot)) for g in segs]  # fmt: skip
    return SegmentedTrajectory(parts, robot=robot)


def save_result(res: PlanResult, path: str | Path) -> None:
    atomic_write(path, json.dumps(result_to_dict(res), indent=1, default=_json_default))


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    return repr(o)


def load_result(path: str | Path) -> PlanResult:
    """Read a result written by ``PlanResult.save``; the trajectory is rebuilt exactly."""
    p = Path(path)
    try:
        d = json.loads(p.read_text())
    except OSError as e:
        raise InputError(f"result file {str(p)!r}: cannot read ({e.strerror})") from e
    except json.JSONDecodeError as e:
        raise InputError(f"result file {str(p)!r}: not valid JSON ({e})") from e
    if not isinstance(d, dict) or d.get("schema") != SCHEMA:
        raise InputError(f"result file {str(p)!r}: not a casadi-interp result (schema {SCHEMA})")
    return result_from_dict(d)


def _plain(m: Mapping) -> dict:
    return {k: _plain(v) if isinstance(v, Mapping) else v for k, v in m.items()}


def _violation_from_dict(v: Mapping) -> Violation | CollisionViolation | PathViolation:
    """A limit's violation, a collision's (its dict names ``body_a``) or a path constraint's
    (``constraint``)."""
    if "body_a" in v:
        return CollisionViolation(**v)
    if "constraint" in v:
        return PathViolation(**v)
    return Violation(**v)


def result_from_dict(d: Mapping, robot: Robot | None = None) -> PlanResult:
    """The result of :func:`result_to_dict` (``robot``: reuse this one instead of rebuilding
    it from ``d["robot"]``); the trajectory is rebuilt exactly."""
    robot = robot_from_dict(d["robot"]) if robot is None else robot
    traj = _trajectory_from_dict(d, robot)
    tgt = d.get("target")
    return PlanResult(
        success=d["success"], status=d["status"],
        violations=tuple(_violation_from_dict(v) for v in d["violations"]), loss=d["loss"],
        iterations=d["iterations"], solve_time=d["solve_time"], build_time=d["build_time"],
        loss_history=np.array(d["loss_history"], float), controls=np.array(d["controls"], float),
        trajectory=traj, target=None if tgt is None else target_from_dict(tgt), robot=robot,
        problem=d["problem"], errors=d["errors"], max_ratio=d["max_ratio"],
        attempts=tuple(AttemptRecord.from_dict(a) for a in d["attempts"]),
        winner=d.get("winner", d.get("extras", {}).get("attempt", "")),
        message=d.get("message", ""), dense_samples=int(d.get("dense_samples", 0)),
        suggested_duration=d.get("suggested_duration"), clearance=d.get("clearance", {}),
        extras=d.get("extras", {}),
        constraints=tuple(constraint_from_dict(c) for c in d.get("constraints", ())),
        constraint_report=d.get("constraint_report", {}),
        via=tuple(Waypoint.from_dict(w) for w in d.get("via", ())),
        workspace=parse_workspace(d.get("workspace", {}), "result file: workspace"),
    )  # fmt: skip
