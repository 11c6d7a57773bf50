"""Saving and loading plan results as JSON (exact float round trip, atomic writes)."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import InputError
from .model import Joint, Limits, LinkInertia, Robot
from .target import Target
from .trajectory import Trajectory
from .verify import Violation

SCHEMA = "casadi-interp-result/1"


def atomic_write(path: str | Path, data: str | bytes) -> None:
    """Write to a temporary file beside ``path``, then rename: readers never see half a file."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    except OSError as e:
        raise InputError(f"cannot write {str(path)!r}: {e.strerror}") from e
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)  # mkstemp makes files owner-only; outputs are ordinary
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
    }


def robot_from_dict(d: dict) -> Robot:
    joints = tuple(Joint(j["name"], j["kind"], j["origin"], j["axis"]) for j in d["joints"])
    links = tuple(
        LinkInertia(li["mass"], li["com"], li["inertia"], li["name"]) for li in d["links"]
    )
    lim = Limits(**{k: np.array(v, float) for k, v in d["limits"].items()},
                 names=tuple(j.name for j in joints))  # fmt: skip
    return Robot(d["name"], joints, links, lim, d["gravity"], d["base"], d["tool"],
                 source=dict(d.get("source", {})))  # fmt: skip


def result_to_dict(res) -> dict:
    return {
        "schema": SCHEMA,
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
        "target": res.target.to_dict(),
        "problem": res.problem,
        "errors": res.errors,
        "max_ratio": res.max_ratio,
        "violations": [v.to_dict() for v in res.violations],
        "attempts": list(res.attempts),
        "extras": res.extras,
        "robot": robot_to_dict(res.robot),
    }


def save_result(res, path: str | Path) -> None:
    atomic_write(path, json.dumps(result_to_dict(res), indent=1, default=_json_default))


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    return repr(o)


def load_result(path: str | Path):
    """Read a result written by ``PlanResult.save``; the trajectory is rebuilt exactly."""
    from .planner import PlanResult

    p = Path(path)
    try:
        d = json.loads(p.read_text())
    except OSError as e:
        raise InputError(f"result file {str(p)!r}: cannot read ({e.strerror})") from e
    except json.JSONDecodeError as e:
        raise InputError(f"result file {str(p)!r}: not valid JSON ({e})") from e
    if not isinstance(d, dict) or d.get("schema") != SCHEMA:
        raise InputError(f"result file {str(p)!r}: not a casadi-interp result (schema {SCHEMA})")
    robot = robot_from_dict(d["robot"])
    traj = Trajectory(d["duration"], np.array(d["start"]), np.array(d["controls"]), robot=robot)
    return PlanResult(
        success=d["success"], status=d["status"],
        violations=tuple(Violation(**v) for v in d["violations"]), loss=d["loss"],
        iterations=d["iterations"], solve_time=d["solve_time"], build_time=d["build_time"],
        loss_history=np.array(d["loss_history"]), controls=traj.controls, trajectory=traj,
        target=Target.from_dict(d["target"]), robot=robot, problem=d["problem"],
        errors=d["errors"], max_ratio=d["max_ratio"], attempts=tuple(d["attempts"]),
        extras=d["extras"],
    )  # fmt: skip
