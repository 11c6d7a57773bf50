"""The data of a plan's 3-D scene: every link pose at N sample times, the capsules, the path,
goal frames, via-points and obstacles, as plain JSON-ready lists (the page only poses meshes)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..collision.shapes import Box, Capsule, Plane, Sphere, workspace_of
from ..errors import InputError
from ..robot.frames import link_frames_np
from ..rotation import matrix_to_quat
from .geometry import robot_geometry

__all__ = ["QUANTITIES", "capsule_local", "obstacle_dict", "plan_scene", "pose7", "quat_xyzw",
           "rounded", "sample_count"]  # fmt: skip

#: the limit families of the overlay, in the order of verify.check
QUANTITIES = ("position", "velocity", "acceleration", "jerk", "torque")
_DIGITS = 6  # 1 µm and 1e-6 in a quaternion: far below a pixel, and a compact page


def rounded(a: Any) -> Any:
    """``a`` rounded for the page, as nested lists of Python floats."""
    return np.round(np.asarray(a, float), _DIGITS).tolist()


def quat_xyzw(R: np.ndarray) -> np.ndarray:
    """(…, 4) quaternions (x, y, z, w) — three.js's order — of rotations (…, 3, 3); along a
    sequence the sign is kept continuous, so interpolating neighbours takes the short way."""
    R = np.asarray(R, float)
    flat = R.reshape(-1, 3, 3)
    q = np.array([matrix_to_quat(m) for m in flat])[:, [1, 2, 3, 0]]
    return q.reshape(*R.shape[:-2], 4)


def pose7(R: np.ndarray, p: np.ndarray) -> list[float]:
    """[x, y, z, qx, qy, qz, qw] of one pose."""
    return rounded(np.r_[np.asarray(p, float), quat_xyzw(R)])


def _continuous(q: np.ndarray) -> np.ndarray:
    """Flip quaternion signs along axis 0 so that neighbours have a non-negative dot product."""
    q = q.copy()
    for k in range(1, len(q)):
        dots = np.sum(q[k] * q[k - 1], axis=-1)
        q[k][dots < 0] *= -1
    return q


def sample_count(duration: float, samples: int | None = None) -> int:
    """Samples of the scene: ``samples``, else 100 per second, at least 101, at most 1001."""
    if samples is None:
        return int(min(max(math.ceil(100 * duration) + 1, 101), 1001))
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 2:
        raise InputError(f"samples: {samples!r} must be an integer >= 2 (sample times of the"
                         " scene)")  # fmt: skip
    return int(samples)


def capsule_local(c: Capsule) -> dict:
    """A capsule in its link frame as three.js draws it: centre, rotation of the local y axis
    onto b − a, the cylinder's length and the radius [m]."""
    a, b = np.asarray(c.a, float), np.asarray(c.b, float)
    d = b - a
    L = float(np.linalg.norm(d))
    u = d / L if L > 0 else np.array([0.0, 1.0, 0.0])
    return {"p": rounded(0.5 * (a + b)), "q": rounded(_y_onto(u)),
            "length": round(L, _DIGITS), "radius": round(float(c.radius), _DIGITS)}  # fmt: skip


def _y_onto(u: np.ndarray) -> np.ndarray:
    """Quaternion (x, y, z, w) of the shortest rotation taking the y axis onto unit ``u``."""
    y = np.array([0.0, 1.0, 0.0])
    c = float(np.dot(y, u))
    if c < -1 + 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0])  # half a turn about x
    axis = np.cross(y, u)
    q = np.r_[axis, 1.0 + c]
    return q / np.linalg.norm(q)


def obstacle_dict(ob: Any) -> dict:
    """One obstacle as the page draws it (base frame, metres)."""
    if isinstance(ob, Sphere):
        return {"kind": "sphere", "center": rounded(ob.center), "radius": float(ob.radius)}
    if isinstance(ob, Box):
        return {"kind": "box", "center": rounded(ob.center), "size": rounded(ob.size),
                "q": rounded(quat_xyzw(ob.rotation))}  # fmt: skip
    if isinstance(ob, Capsule):
        local = capsule_local(ob)
        return {"kind": "capsule", "a": rounded(ob.a), "b": rounded(ob.b), "p": local["p"],
                "q": local["q"], "length": local["length"], "radius": float(ob.radius)}  # fmt: skip
    if isinstance(ob, Plane):
        return {"kind": "plane", "normal": rounded(ob.normal), "offset": float(ob.offset),
                "q": rounded(_z_onto(np.asarray(ob.normal, float)))}  # fmt: skip
    raise InputError(f"obstacles: {type(ob).__name__} is not an obstacle; valid: Sphere, Box,"
                     " Capsule, Plane")  # fmt: skip


def _z_onto(n: np.ndarray) -> np.ndarray:
    """Quaternion (x, y, z, w) of a rotation whose z axis is unit ``n`` (a plane's normal)."""
    n = n / np.linalg.norm(n)
    u = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
    u /= np.linalg.norm(u)
    return quat_xyzw(np.column_stack([u, np.cross(n, u), n]))


def _ratios(robot, traj, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per sample and joint: the largest |value|/limit over the limit families (position as
    |q − mid|/half-range, as verify.check) and the index of that family in QUANTITIES."""
    S = traj.sample(t)
    lim, n = robot.limits, traj.order
    series = {"position": S[:, 0, :], "velocity": S[:, 1, :] if n >= 1 else None,
              "acceleration": S[:, 2, :] if n >= 2 else None,
              "jerk": S[:, 3, :] if n >= 3 else None, "torque": traj.torques(t)}  # fmt: skip
    bounds = {"position": (lim.q_min, lim.q_max), "velocity": (-lim.v_max, lim.v_max),
              "acceleration": (-lim.a_max, lim.a_max), "jerk": (-lim.j_max, lim.j_max),
              "torque": (-lim.tau_max, lim.tau_max)}  # fmt: skip
    stack = np.zeros((len(QUANTITIES), len(t), robot.dof))
    for k, name in enumerate(QUANTITIES):
        vals = series[name]
        if vals is None:
            continue
        lo, hi = bounds[name]
        with np.errstate(invalid="ignore", divide="ignore"):
            if name == "position":
                mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
                r = np.where(np.isfinite(half), np.abs(vals - mid) / np.where(half > 0, half, 1), 0)
            else:
                r = np.where(np.isfinite(hi), np.abs(vals) / np.where(hi > 0, hi, 1), 0.0)
        stack[k] = np.nan_to_num(r)
    return stack.max(axis=0), stack.argmax(axis=0)


def _waypoint_dict(robot, w, flange_at) -> dict:
    tgt = w.target
    pose: list[float] | None
    if getattr(tgt, "kind", "") == "joint":
        T = robot.fk(tgt.q)
        pos, pose = T[:3, 3], pose7(T[:3, :3], T[:3, 3])
    else:
        pos = np.asarray(tgt.position, float)
        pose = None if tgt.orientation is None else pose7(tgt.orientation, pos)
    return {"time": float(w.time), "position": rounded(pos), "pose": pose, "kind": tgt.kind,
            "reached": rounded(flange_at(float(w.time)))}  # fmt: skip


def _target_dict(robot, target) -> dict | None:
    if target is None:
        return None
    if getattr(target, "kind", "") == "joint":
        T = robot.fk(target.q)
        return {"kind": "joint", "position": rounded(T[:3, 3]), "pose": pose7(T[:3, :3], T[:3, 3]),
                "axis": None, "v": None, "w": None}  # fmt: skip
    pos = np.asarray(target.position, float)
    return {"kind": target.kind, "position": rounded(pos),
            "pose": None if target.orientation is None else pose7(target.orientation, pos),
            "axis": None if target.axis is None else rounded(target.axis),
            "v": None if target.linear_velocity is None else rounded(target.linear_velocity),
            "w": None if target.angular_velocity is None else rounded(target.angular_velocity),
            "position_tolerance": float(target.position_tolerance)}  # fmt: skip


def plan_scene(result: Any, *, obstacles: Sequence | None = None, via: Sequence | None = None,
               floor: bool | Plane | None = None, radii: Mapping[str, float] | None = None,
               samples: int | None = None, title: str | None = None) -> dict:  # fmt: skip
    """The scene of a plan (a :class:`~casadi_interp.PlanResult`, read by attribute) as a
    JSON-ready dict: sample times ``t`` [s]; per sample, every link body frame and the flange
    (``links``: N × dof × [x, y, z, qx, qy, qz, qw], ``flange``: N × 7, base frame [m]), the
    joint values ``q`` and, per joint, the largest limit ratio and its family; the capsules of
    ``robot.collision_model(radii)`` in their link frames; the robot's own shapes
    (:func:`~casadi_interp.viewer.geometry.robot_geometry`); the start and target frames and the
    target twist; ``via`` waypoints (default: the result's own); ``obstacles``, ``floor`` and
    ``radii`` (default: those the plan was made with,
    :func:`~casadi_interp.collision.shapes.workspace_of`, a loaded result's too); bounds for
    the camera."""
    traj, robot = result.trajectory, result.robot
    own_obstacles, own_floor, own_radii = workspace_of(result)
    via = tuple(getattr(result, "via", ()) or ()) if via is None else via
    obstacles = own_obstacles if obstacles is None else obstacles
    floor = own_floor if floor is None else floor
    radii = own_radii if radii is None else radii
    T = float(traj.duration)
    t = np.linspace(0.0, T, sample_count(T, samples))
    t[-1] = T
    Q = np.asarray(traj.position(t), float)
    R, p = link_frames_np(robot, Q)
    tool = robot.tool
    Rf = R[:, -1] @ tool[:3, :3]
    pf = p[:, -1] + R[:, -1] @ tool[:3, 3]
    q_links = _continuous(quat_xyzw(R))
    q_flange = _continuous(quat_xyzw(Rf))
    links = np.concatenate([p, q_links], axis=-1)
    flange = np.concatenate([pf, q_flange], axis=-1)
    ratio, which = _ratios(robot, traj, t)
    model = robot.collision_model(radii)
    capsules = [[capsule_local(c) for c in caps] for caps in model.capsules]
    obs = [obstacle_dict(o) for o in obstacles]
    if isinstance(floor, Plane):
        obs.insert(0, {**obstacle_dict(floor), "floor": True})

    def flange_at(time: float) -> np.ndarray:
        Rl, pl = link_frames_np(robot, traj.position(time))
        return pl[0, -1] + Rl[0, -1] @ tool[:3, 3]

    target = _target_dict(robot, result.target)
    # bounds: the arm's capsule ends over time, the path, the goal, the base, finite obstacles
    pts = [pf, p.reshape(-1, 3), robot.base[None, :3, 3]]
    for i, caps in enumerate(model.capsules):
        for c in caps[:4]:
            pts.append(R[::10, i] @ np.asarray(c.a) + p[::10, i])
    if target is not None:
        pts.append(np.asarray(target["position"])[None])
    for o in obs:  # finite obstacles whole, planes not (they are unbounded)
        if o["kind"] == "sphere":
            pts.append(np.asarray(o["center"]) + o["radius"] * np.vstack([np.eye(3), -np.eye(3)]))
        elif o["kind"] == "box":
            pts.append(np.asarray(o["center"]) + 0.5 * np.linalg.norm(o["size"]) * np.eye(3))
            pts.append(np.asarray(o["center"]) - 0.5 * np.linalg.norm(o["size"]) * np.eye(3))
        elif o["kind"] == "capsule":
            pts.append(np.array([o["a"], o["b"]]))
    P = np.vstack(pts)
    lo, hi = P.min(0), P.max(0)
    lo[2], hi[2] = min(lo[2], 0.0), max(hi[2], 0.0)
    joints = [{"name": n, "kind": j.kind} for n, j in zip(robot.joint_names, robot.joints)]
    fin = [(lo_, hi_) for lo_, hi_ in zip(robot.limits.q_min, robot.limits.q_max)]
    return {
        "kind": "plan",
        "title": title or f"{robot.name}: {result.status}, T = {T:g} s",
        "robot": {
            "name": robot.name,
            "joints": joints,
            "links": list(model.links),
            "base": pose7(robot.base[:3, :3], robot.base[:3, 3]),
            "q_min": [None if not math.isfinite(a) else round(float(a), 9) for a, _ in fin],
            "q_max": [None if not math.isfinite(b) else round(float(b), 9) for _, b in fin],
        },  # fmt: skip
        "result": {
            "success": bool(result.success),
            "status": str(result.status),
            "message": str(result.message or ""),
            "winner": str(result.winner or ""),
            "max_ratio": {k: float(v) for k, v in dict(result.max_ratio).items()},
        },
        "duration": T,
        "t": rounded(t),
        "links": rounded(links),
        "flange": rounded(flange),
        "q": rounded(Q),
        "ratio": np.round(ratio, 4).tolist(),
        "which": which.astype(int).tolist(),
        "quantities": list(QUANTITIES),
        "capsules": capsules,
        "geometry": robot_geometry(robot),
        "start": flange[0].round(_DIGITS).tolist(),
        "target": target,
        "via": [_waypoint_dict(robot, w, flange_at) for w in via],
        "obstacles": obs,
        "floor": {"checked": floor is True or isinstance(floor, Plane)},
        "bounds": {"lo": rounded(lo), "hi": rounded(hi)},
    }
