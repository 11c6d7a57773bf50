"""Shared by bench_fastcore.py, bench_tasks.py and bench_collision.py: start states, witnesses,
an independent check of any plan (Pinocchio with the tool, 1 kHz), and the timing statistics
(a library, not a script)."""

from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import compare_solvers as cs  # noqa: E402
from random_targets import dense_grid, dense_ratios, witnessed_targets  # noqa: E402

ci = cs.ci
from casadi_interp.collision import checker as collision  # noqa: E402

SHARED = (
    "The machine was **shared** (2 cores, other jobs running at the same time): absolute times"
    " are noisy; the ratios against a baseline measured in the same process are the robust"
    " numbers."
)
TOL = 1e-8  # target / waypoint errors (verify.TARGET_TOL)
RTOL = 1e-6  # limits (verify.LIMIT_RTOL)


def start_of(robot: ci.Robot) -> np.ndarray:
    """The witnesses' rest state: q = 0 where it is within the limits, else ``robot.home``
    (the Panda's joint 4 excludes 0)."""
    zero = np.zeros(robot.dof)
    inside = np.all(zero >= robot.q_min) and np.all(zero <= robot.q_max)
    return zero if inside else np.asarray(robot.home, float)


def floor_start(robot: ci.Robot, clearance: float = 0.01) -> np.ndarray:
    """q = 0 if it is within the limits and keeps every link ≥ ``clearance`` [m] above the
    floor (the library's exact check), else ``robot.home`` (the UR5's wrist is 5.5 cm below
    z = 0 at q = 0)."""
    for q in (np.zeros(robot.dof), np.asarray(robot.home, float)):
        inside = np.all(q >= robot.q_min) and np.all(q <= robot.q_max)
        if inside and collision.check(robot, None, q[None], np.zeros(1), floor=True,
                                      clearance=clearance).ok:  # fmt: skip
            return q
    raise ValueError(f"{robot.name}: neither q = 0 nor home clears the floor")


def witnesses(robot: ci.Robot, n: int, seed: int, duration: float = 2.0, vfrac: float = 0.1):
    """``n`` witnessed (Target, q*, q̇*) from rest at :func:`start_of` (random_targets)."""
    return witnessed_targets(robot, n, seed, duration=duration, vfrac=vfrac, start=start_of(robot))


class Oracle(cs.Oracle):
    """compare_solvers' Pinocchio oracle for any built-in: DH by hand *with the tool* (the Panda's
    flange is 0.107 m beyond frame 7), or Pinocchio's own URDF parser on the built-in file."""

    def __init__(self, robot: ci.Robot):
        import pinocchio as pin

        self.robot, self.pin = robot, pin
        src = dict(robot.source)
        if str(src.get("file", "")).endswith(".urdf"):
            path = Path(ci.__file__).parent / "robot" / "data" / src["file"]
            self.model = pin.buildModelFromUrdf(str(path))
            self.tip, self.base = src["tip"], src["base"]
            self.source = "pinocchio (URDF)"
        else:
            self.model = self._from_dh(pin, robot)
            if robot.dh_convention == "modified":  # the rows precede the joints: robot.tool
                fl = self.model.frames[self.model.getFrameId("flange")]  # is a real tool
                tool = cs._se3(pin, np.asarray(robot.tool, float))
                self.model.addFrame(pin.Frame("tcp", fl.parentJoint, 0, fl.placement * tool,
                                              pin.FrameType.OP_FRAME))  # fmt: skip
            else:  # standard: the library's tool is the last DH row itself (compare_solvers)
                self.model.addFrame(self.model.frames[self.model.getFrameId("flange")])
                self.model.frames[-1].name = "tcp"
            self.tip, self.base = "tcp", None
            self.source = "pinocchio (DH by hand, with the tool)"
        self.model.gravity.linear = np.asarray(robot.gravity, float)
        self.data = self.model.createData()
        self.tip_id = self.model.getFrameId(self.tip)
        self.base_id = None if self.base is None else self.model.getFrameId(self.base)

    def joint_origins(self, q: np.ndarray) -> np.ndarray:
        """Positions (njoints − 1, 3) of the joint origins in the robot's base frame."""
        pin, m, d = self.pin, self.model, self.data
        pin.forwardKinematics(m, d, q)
        P = np.array([d.oMi[i].translation for i in range(1, m.njoints)])
        if self.base_id is not None:
            pin.updateFramePlacements(m, d)
            B = np.linalg.inv(d.oMf[self.base_id].homogeneous)
            P = P @ B[:3, :3].T + B[:3, 3]
        return P


def _goal_errors(oracle: Oracle, target, q, qd) -> tuple[float, float, float]:
    """(position, orientation, twist) errors of the state against ``target``, by Pinocchio;
    beyond the target's tolerances (a ball [m] and an angle [rad]) where it has them."""
    if isinstance(target, ci.JointTarget):
        ev = 0.0 if target.qd is None else float(np.linalg.norm(qd - target.qd))
        return float(np.linalg.norm(q - target.q)), 0.0, ev
    F, tw = oracle.pose_twist(q, qd)
    pos = float(np.linalg.norm(F[:3, 3] - target.position))
    pos = max(0.0, pos - target.position_tolerance)
    rot, errs, tol = 0.0, [], target.orientation_tolerance
    if target.kind == "full" and tol:
        c = np.clip((np.trace(target.orientation.T @ F[:3, :3]) - 1) / 2, -1, 1)
        rot = max(0.0, float(np.arccos(c)) - tol)
    elif target.kind == "full":
        rot = float(np.linalg.norm(F[:3, :3] - target.orientation))
    elif target.kind == "axis" and tol:
        c = np.clip(F[:3, :3] @ target.tool_axis @ target.axis, -1, 1)
        rot = max(0.0, float(np.arccos(c)) - tol)
    elif target.kind == "axis":
        rot = float(np.linalg.norm(F[:3, :3] @ target.tool_axis - target.axis))
    if target.linear_velocity is not None:
        errs.append(tw[:3] - target.linear_velocity)
    if target.angular_velocity is not None:
        dw = tw[3:] - target.angular_velocity
        if target.kind == "axis":  # the rate about the axis is free
            dw = dw - (dw @ target.axis) * target.axis
        errs.append(dw)
    return pos, rot, float(np.linalg.norm(np.concatenate(errs))) if errs else 0.0


def check_samples(oracle: Oracle, target, q, qd, qdd=None, jerk=None, *, q0=None) -> dict:
    """The independent dense check of any *sampled* trajectory (N samples of q, q̇, q̈, q⃛; a
    peer's planner too): every limit ratio on the samples (torques by Pinocchio), the target at
    the last sample by Pinocchio's FK and frame velocity, the start at ``q0`` with q̇ = 0 if
    given. Keys: ratios, worst_ratio(_of), limits_ok, goal_error, reached, ok."""
    robot = oracle.robot
    tau = oracle.torques(q, qd, qdd) if qdd is not None else None
    ratios = dense_ratios(robot, q, qd, qdd, jerk, tau)
    out = {"ratios": ratios, "worst_ratio": max(ratios.values()),
           "worst_ratio_of": max(ratios, key=ratios.get)}  # fmt: skip
    out["limits_ok"] = out["worst_ratio"] <= 1 + RTOL
    errs = list(_goal_errors(oracle, target, q[-1], qd[-1]))
    if q0 is not None:
        errs += [float(np.abs(q[0] - q0).max()), float(np.abs(qd[0]).max())]
    out["goal_error"] = max(errs)
    out["reached"] = out["goal_error"] <= TOL
    out["ok"] = bool(out["limits_ok"] and out["reached"])
    return out


def check(oracle: Oracle, res, target, *, q0=None, via=(), end="free", obstacles=(),
          floor=False, clearance=0.01) -> dict:  # fmt: skip
    """Independent check of a plan: the exact polynomial on a 1 kHz grid + knots,
    :func:`check_samples` there (Pinocchio torques, the start at rest at ``q0``, the target at
    T), every waypoint at its time (Pinocchio FK), ``end="smooth"`` (q̈ = q⃛ = 0 at T), and the
    workspace: the library's exact capsule check on the same grid plus Pinocchio's joint origins
    (outside every sphere, above the floor from joint 2 on). ``ok`` is the conjunction."""
    robot, traj = oracle.robot, res.trajectory
    t = np.union1d(dense_grid(traj.duration, 1000.0), traj.knot_times)
    S = traj.sample(t)
    q, qd, qdd = S[:, 0], S[:, 1], S[:, 2]
    jerk = S[:, 3] if traj.order >= 4 else None
    out = check_samples(oracle, target, q, qd, qdd, jerk)
    out.pop("ratios")
    errs = [out["goal_error"]]
    if q0 is not None:
        errs += [float(np.abs(q[0] - q0).max()), float(np.abs(S[0, 1 : traj.order]).max())]
    for w in via:
        s = traj.sample(w.time)[0]
        errs += list(_goal_errors(oracle, w.target, s[0], s[1]))
    if end == "smooth":
        errs.append(float(np.abs(S[-1, 2 : traj.order]).max()))  # [order] is the control
    out["goal_error"] = max(errs)
    out["reached"] = out["goal_error"] <= TOL
    out["collision_ok"] = True
    if obstacles or floor:
        lib = collision.check(robot, None, q, t, obstacles=obstacles, floor=floor,
                              clearance=clearance)  # fmt: skip
        out["min_distance"] = min(lib.clearance.values()) if lib.clearance else math.nan
        ok = not lib.violations
        step = max(1, len(t) // 400)  # joint origins: a necessary condition, every 5 ms
        P = np.array([oracle.joint_origins(x) for x in q[::step]])
        for ob in obstacles:
            if isinstance(ob, ci.Sphere):
                ok &= bool(np.all(np.linalg.norm(P - ob.center, axis=2) >= ob.radius))
        if floor:
            ok &= bool(np.all(P[:, 1:, 2] >= -1e-9))
        out["collision_ok"] = bool(ok)
    out["ok"] = bool(out["limits_ok"] and out["reached"] and out["collision_ok"])
    return out


def timed(fn, *a, **kw):
    """(result, wall time [s]) of one call."""
    t0 = time.perf_counter()
    r = fn(*a, **kw)
    return r, time.perf_counter() - t0


def repeat_times(fn, n: int, warm: bool = False) -> list[float]:
    """Wall times [s] of ``n`` calls of ``fn()`` (after one untimed call with ``warm``)."""
    if warm:
        fn()
    return [timed(fn)[1] for _ in range(n)]


def stats(times) -> dict:
    """median / p95 / max [s] and the count of finite times."""
    x = [t for t in times if t is not None and math.isfinite(t)]
    if not x:
        return {"n": 0, "median": math.nan, "p95": math.nan, "max": math.nan}
    return {"n": len(x), "median": statistics.median(x), "p95": float(np.percentile(x, 95)),
            "max": max(x)}  # fmt: skip


def needless_turn(robot: ci.Robot, q_start: np.ndarray, q_end: np.ndarray) -> list[int]:
    """Joints whose end angle ± 2π is within limits and ≥ 0.5 rad nearer the start."""
    bad = []
    for j in range(robot.dof):
        if robot.joints[j].kind != "revolute":
            continue
        for k in (-1, 1):
            alt = q_end[j] + 2 * math.pi * k
            inside = robot.q_min[j] <= alt <= robot.q_max[j]
            if inside and abs(alt - q_start[j]) <= abs(q_end[j] - q_start[j]) - 0.5:
                bad.append(j)
                break
    return bad
