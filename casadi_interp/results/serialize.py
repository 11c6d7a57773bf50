"""The JSON form of a result and of its robot: plain dicts both ways, the file written
atomically.

The JSON result format (``format_version`` 3; see docs/api.md): SI units throughout, floats
round-trip exactly; a spliced plan stores its ``segments`` (t0, duration, start, controls each);
version 1 (no ``format_version``) and 2 files still load."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._util import atomic_write
from ..check.paths import PathViolation
from ..check.verify import Violation
from ..collision.checker import CollisionViolation
from ..collision.tables import parse_workspace, workspace_table
from ..errors import InputError
from ..motion.segments import SegmentedTrajectory
from ..motion.trajectory import Trajectory
from ..robot.model import Joint, Limits, LinkInertia, Robot
from ..task.paths import constraint_from_dict
from ..task.target import Waypoint, target_from_dict

SCHEMA = "casadi-interp-result/1"
FORMAT_VERSION = 3


def robot_to_dict(robot: Robot) -> dict:
    """The robot as plain data (JSON, another process); :func:`robot_from_dict` inverts it."""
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
    """The robot of :func:`robot_to_dict`."""
    joints = tuple(Joint(j["name"], j["kind"], j["origin"], j["axis"]) for j in d["joints"])
    links = tuple(
        LinkInertia(li["mass"], li["com"], li["inertia"], li["name"]) for li in d["links"]
    )
    lim = Limits(**{k: np.array(v, float) for k, v in d["limits"].items()},
                 names=tuple(j.name for j in joints))  # fmt: skip
    return Robot(d["name"], joints, links, lim, d["gravity"], d["base"], d["tool"],
                 source=dict(d.get("source", {})), home=d.get("home"),
                 collision_radii=tuple(d.get("collision_radii", ())))  # fmt: skip


def result_to_dict(res: Any, wire: bool = False) -> dict:
    """The plain dict of a :class:`~casadi_interp.results.result.PlanResult` (whose save()
    calls here, so the type is not imported). ``wire`` (a batch worker's answer): no robot
    (the caller has it), and a clearance report nobody has read yet stays unread — its
    ``recipe`` goes as ``clearance_recipe`` instead (the caller's result makes it lazily)."""
    lazy = wire and getattr(res.clearance, "pending", False) and res.clearance.recipe is not None
    d = {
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
        "clearance": {} if lazy else dict(res.clearance),
        "extras": dict(res.extras),
        "constraints": [c.to_dict() for c in res.constraints],
        "constraint_report": _plain(res.constraint_report),
        "via": [w.to_dict() for w in res.via],
        "workspace": workspace_table(res.workspace),
        "final_state": {"time": res.trajectory.duration,
                        "q": res.trajectory.state(res.trajectory.duration)[0].tolist(),
                        "qd": (res.trajectory.state(res.trajectory.duration)[1].tolist()
                               if res.trajectory.order >= 2 else None)},
    }
    if lazy:
        d["clearance_recipe"] = res.clearance.recipe
    if not wire:
        d["robot"] = robot_to_dict(res.robot)
    return d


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


def save_result(res: Any, path: str | Path) -> None:
    """Write :func:`result_to_dict` as JSON, atomically."""
    atomic_write(path, json.dumps(result_to_dict(res), indent=1, default=_json_default))


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    return repr(o)


def read_result_file(path: str | Path) -> dict:
    """The dict of a result file, its schema checked (:func:`result_fields` reads it)."""
    p = Path(path)
    try:
        d = json.loads(p.read_text())
    except OSError as e:
        raise InputError(f"result file {str(p)!r}: cannot read ({e.strerror})") from e
    except json.JSONDecodeError as e:
        raise InputError(f"result file {str(p)!r}: not valid JSON ({e})") from e
    if not isinstance(d, dict) or d.get("schema") != SCHEMA:
        raise InputError(f"result file {str(p)!r}: not a casadi-interp result (schema {SCHEMA})")
    return d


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


def result_fields(d: Mapping, robot: Robot | None = None) -> dict[str, Any]:
    """The fields of the result of :func:`result_to_dict` (``robot``: reuse this one instead
    of rebuilding it from ``d["robot"]``), the trajectory rebuilt exactly; the attempts stay
    dicts (the result makes them records)."""
    robot = robot_from_dict(d["robot"]) if robot is None else robot
    traj = _trajectory_from_dict(d, robot)
    tgt = d.get("target")
    return dict(
        success=d["success"], status=d["status"],
        violations=tuple(_violation_from_dict(v) for v in d["violations"]), loss=d["loss"],
        iterations=d["iterations"], solve_time=d["solve_time"], build_time=d["build_time"],
        loss_history=np.array(d["loss_history"], float), controls=np.array(d["controls"], float),
        trajectory=traj, target=None if tgt is None else target_from_dict(tgt), robot=robot,
        problem=d["problem"], errors=d["errors"], max_ratio=d["max_ratio"],
        attempts=tuple(d["attempts"]),
        winner=d.get("winner", d.get("extras", {}).get("attempt", "")),
        message=d.get("message", ""), dense_samples=int(d.get("dense_samples", 0)),
        suggested_duration=d.get("suggested_duration"), clearance=d.get("clearance", {}),
        extras=d.get("extras", {}),
        constraints=tuple(constraint_from_dict(c) for c in d.get("constraints", ())),
        constraint_report=d.get("constraint_report", {}),
        via=tuple(Waypoint.from_dict(w) for w in d.get("via", ())),
        workspace=parse_workspace(d.get("workspace", {}), "result file: workspace"),
    )  # fmt: skip
