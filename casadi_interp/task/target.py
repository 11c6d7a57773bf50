"""Task-space targets: a flange pose and twist (:class:`Target`) or a joint configuration
(:class:`JointTarget`) at T or at a via-point (:class:`Waypoint`), and whether one is in reach."""

from __future__ import annotations

import dataclasses
from dataclasses import InitVar, dataclass, field
from typing import Any

import numpy as np

from .._util import as_number, as_rotation, check_position, finite_vec3, readonly
from ..errors import TargetError
from .orientation import orientation_matrix


def _vec3(value: Any, what: str) -> np.ndarray:
    return finite_vec3(value, what, TargetError)


def _rotation(R: Any, what: str = "orientation") -> np.ndarray:
    return as_rotation(R, what, TargetError)


_DEFAULT: Any = object()  # "not given" (None means "free")


def _nonneg(v: Any, what: str, unit: str) -> float:
    return as_number(v, what, unit, TargetError, minimum=0.0, hint=" (0 = exact)")


def _unit(v: Any, what: str) -> np.ndarray:
    a = _vec3(v, what)
    n = float(np.linalg.norm(a))
    if n < 1e-9:
        raise TargetError(f"{what}: {a.tolist()} has zero length; need a direction")
    return a / n


@dataclass(frozen=True)
class Target:
    """Flange (or TCP, see ``Robot.with_tool``) goal at one time, base frame, SI units.

    Orientation by at most one of: ``orientation`` (3×3), ``rpy`` (URDF/ROS:
    R = Rz(yaw) Ry(pitch) Rx(roll)), ``euler`` with ``euler_seq`` (upper case intrinsic, e.g.
    "XYZ": R = Rx(a) Ry(b) Rz(c); lower case extrinsic) or ``quat`` = (w, x, y, z); or by
    ``axis``: the flange's ``tool_axis`` (flange frame, unit) points along the base-frame
    direction ``axis``, the rotation about it free (5 constraints). With none of them the
    orientation is free (position only, 3 constraints).

    ``linear_velocity`` / ``angular_velocity``: [m/s] / [rad/s]; ``None`` = free. Defaults:
    zeros, except that the twist is free in the free directions (position only: angular
    velocity free; axis: only the rate about the axis free); in a :class:`Waypoint` the ones
    not given are free (passed through). ``position_tolerance`` [m] and
    ``orientation_tolerance`` [rad] (0 = exact) turn the equalities into a ball / a cone.
    Angles beyond 2π in magnitude (``rpy``, ``euler``) and positions beyond 10 m warn
    (:class:`~casadi_interp.errors.UnitsWarning`: degrees? millimetres?).
    """

    position: np.ndarray
    orientation: np.ndarray | None = None
    linear_velocity: Any = _DEFAULT
    angular_velocity: Any = _DEFAULT
    rpy: InitVar[Any] = None
    euler: InitVar[Any] = None
    euler_seq: InitVar[str] = "XYZ"
    quat: InitVar[Any] = None
    axis: Any = None
    tool_axis: Any = (0.0, 0.0, 1.0)
    position_tolerance: float = 0.0
    orientation_tolerance: float = 0.0
    #: (linear, angular): whether each velocity was given (a value or None) rather than left to
    #: its default; a via-point frees the ones not given (:meth:`passed_through`)
    velocities_given: tuple[bool, bool] = field(init=False, repr=False, compare=False)

    def __post_init__(self, rpy, euler, euler_seq, quat):
        object.__setattr__(self, "velocities_given", (self.linear_velocity is not _DEFAULT,
                                                      self.angular_velocity is not _DEFAULT))
        R = orientation_matrix(self.orientation, rpy, euler, euler_seq, quat, self.axis)
        object.__setattr__(self, "orientation", None if R is None else readonly(R))
        object.__setattr__(self, "position", readonly(_vec3(self.position, "position")))
        check_position(self.position, "position")
        if self.axis is not None:
            object.__setattr__(self, "axis", readonly(_unit(self.axis, "axis")))
        ta = _vec3(self.tool_axis, "tool_axis")
        if abs(np.linalg.norm(ta) - 1) > 1e-6:
            raise TargetError(f"tool_axis: {ta.tolist()} must be a unit vector (flange frame),"
                              f" its norm is {np.linalg.norm(ta):.6g}")  # fmt: skip
        object.__setattr__(self, "tool_axis", readonly(ta / np.linalg.norm(ta)))
        free_angular = self.kind == "position"
        for f, free in (("linear_velocity", False), ("angular_velocity", free_angular)):
            v = getattr(self, f)
            if v is _DEFAULT:
                v = None if free else np.zeros(3)
            object.__setattr__(self, f, None if v is None else readonly(_vec3(v, f)))
        object.__setattr__(self, "position_tolerance",
                           _nonneg(self.position_tolerance, "position_tolerance", "m"))
        object.__setattr__(self, "orientation_tolerance",
                           _nonneg(self.orientation_tolerance, "orientation_tolerance", "rad"))
        if self.orientation_tolerance and self.kind == "position":
            raise TargetError("orientation_tolerance: the orientation is free (no orientation or"
                              " axis given), so there is nothing to tolerate")  # fmt: skip

    @property
    def kind(self) -> str:
        """"full" (pose), "axis" (position + tool axis) or "position"."""
        if self.orientation is not None:
            return "full"
        return "axis" if self.axis is not None else "position"

    @property
    def is_full(self) -> bool:
        """A full pose and twist, exact: the paper's kind of target."""
        return (self.kind == "full" and self.linear_velocity is not None
                and self.angular_velocity is not None and not self.position_tolerance
                and not self.orientation_tolerance)  # fmt: skip

    def passed_through(self) -> Target:
        """This target as a via-point: the velocities that were not given are free (the arm
        passes through without stopping); given ones (values, or None) are kept."""
        lin, ang = self.velocities_given
        if lin and ang:
            return self
        return dataclasses.replace(
            self, linear_velocity=self.linear_velocity if lin else None,
            angular_velocity=self.angular_velocity if ang else None)  # fmt: skip

    @classmethod
    def from_pose(
        cls, pose: Any, linear_velocity: Any = (0, 0, 0), angular_velocity: Any = (0, 0, 0)
    ) -> Target:
        """Target from a 4×4 homogeneous pose."""
        T = np.asarray(pose, dtype=float)
        if T.shape != (4, 4):
            raise TargetError(f"pose: expected a 4x4 matrix, got shape {T.shape}")
        if not np.allclose(T[3], [0, 0, 0, 1]):
            raise TargetError(f"pose: last row must be [0, 0, 0, 1], got {T[3].tolist()}")
        return cls(
            T[:3, 3], _rotation(T[:3, :3], "pose rotation"), linear_velocity, angular_velocity
        )

    @property
    def pose(self) -> np.ndarray:
        """The 4×4 pose (full targets only)."""
        if self.orientation is None:
            raise TargetError(f"a {self.kind} target has no full pose")
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = self.orientation, self.position
        return T

    @property
    def twist(self) -> np.ndarray:
        """[v; ω] (6,), free components as 0."""
        z = np.zeros(3)
        v = z if self.linear_velocity is None else self.linear_velocity
        w = z if self.angular_velocity is None else self.angular_velocity
        return np.r_[v, w]

    def to_dict(self) -> dict:
        def lst(a):
            return None if a is None else np.asarray(a).tolist()

        return {
            "kind": self.kind,
            "position": self.position.tolist(),
            "orientation": lst(self.orientation),
            "axis": lst(self.axis),
            "tool_axis": self.tool_axis.tolist(),
            "linear_velocity": lst(self.linear_velocity),
            "angular_velocity": lst(self.angular_velocity),
            "position_tolerance": self.position_tolerance,
            "orientation_tolerance": self.orientation_tolerance,
        }

    @classmethod
    def from_dict(cls, d: dict) -> Target:
        return cls(d["position"], d.get("orientation"), d.get("linear_velocity"),
                   d.get("angular_velocity"), axis=d.get("axis"),
                   tool_axis=d.get("tool_axis", (0.0, 0.0, 1.0)),
                   position_tolerance=d.get("position_tolerance", 0.0),
                   orientation_tolerance=d.get("orientation_tolerance", 0.0))  # fmt: skip


@dataclass(frozen=True)
class JointTarget:
    """A joint-space goal: positions ``q`` (dof,) [rad or m] and, optionally, velocities
    ``qd`` (dof,) (None = free). Accepted wherever a :class:`Target` is."""

    q: Any
    qd: Any = None

    def __post_init__(self):
        for f in ("q", "qd"):
            v = getattr(self, f)
            if v is None:
                continue
            try:
                a = np.asarray(v, dtype=float)
            except (TypeError, ValueError) as e:
                raise TargetError(f"JointTarget.{f}: expected numbers, got {v!r}") from e
            if a.ndim != 1 or a.size == 0:
                raise TargetError(f"JointTarget.{f}: expected a 1-D array (dof,), got {a.shape}")
            if not np.all(np.isfinite(a)):
                raise TargetError(f"JointTarget.{f}: {a.tolist()} must be finite")
            object.__setattr__(self, f, readonly(a))
        if self.qd is not None and self.qd.shape != self.q.shape:
            raise TargetError(f"JointTarget.qd: shape {self.qd.shape} differs from q's"
                              f" {self.q.shape}")  # fmt: skip

    kind = "joint"

    def to_dict(self) -> dict:
        return {"kind": "joint", "q": self.q.tolist(),
                "qd": None if self.qd is None else self.qd.tolist()}  # fmt: skip


def target_from_dict(d: dict) -> Target | JointTarget:
    if d.get("kind") == "joint":
        return JointTarget(d["q"], d.get("qd"))
    return Target.from_dict(d)


@dataclass(frozen=True)
class Waypoint:
    """Pass ``target`` (a Target or JointTarget) — or the joint configuration ``q`` — at
    ``time`` [s], any time in (0, T), with the same exactness and tolerances as a final goal.

    A via-point is passed through: a Target's velocities that were not given are free there
    (not the zero defaults of a final target); give them (e.g. ``linear_velocity=(0, 0, 0)``)
    to fix them. A JointTarget's ``qd`` is free unless given, as everywhere."""

    time: float
    target: Target | JointTarget | None = None
    q: Any = None

    def __post_init__(self):
        object.__setattr__(self, "time", as_number(self.time, "Waypoint.time", "s", TargetError))
        if (self.target is None) == (self.q is None):
            raise TargetError("Waypoint: give exactly one of target= (a Target or JointTarget)"
                              " or q= (a joint configuration)")  # fmt: skip
        if self.q is not None:
            object.__setattr__(self, "target", JointTarget(self.q))
            object.__setattr__(self, "q", None)
        if not isinstance(self.target, (Target, JointTarget)):
            raise TargetError(f"Waypoint.target: expected a Target or JointTarget, got"
                              f" {type(self.target).__name__}")  # fmt: skip
        if isinstance(self.target, Target):  # passed through: velocities not given are free
            object.__setattr__(self, "target", self.target.passed_through())

    def to_dict(self) -> dict:
        target = self.target
        assert target is not None  # __post_init__ sets it from q= when not given
        return {"time": self.time, "target": target.to_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> Waypoint:
        return cls(d["time"], target_from_dict(d["target"]))


_REACH: dict[str, tuple[np.ndarray, float]] = {}  # reach_radius per robot fingerprint


def reach_radius(robot) -> tuple[np.ndarray, float]:
    """A sphere (centre, radius) that contains every flange position the chain can reach:
    centred on the first joint's axis point, radius the sum of every later link offset
    (cached per robot fingerprint, the centre read-only)."""
    hit = _REACH.get(robot.fingerprint)
    if hit is None:
        if len(_REACH) >= 64:  # bounded: another thread's clear costs a recomputation only
            _REACH.clear()
        hit = _REACH[robot.fingerprint] = _reach_radius(robot)
    return hit


def _reach_radius(robot) -> tuple[np.ndarray, float]:
    T = robot.base @ robot.joints[0].origin
    centre = T[:3, 3]
    r = sum(np.linalg.norm(j.origin[:3, 3]) for j in robot.joints[1:])
    r += np.linalg.norm(robot.tool[:3, 3])
    for i, j in enumerate(robot.joints):
        if j.kind == "prismatic":
            r += max(abs(robot.q_min[i]), abs(robot.q_max[i]))
    return readonly(centre), float(r)


def unreachable_reason(robot, target: Target | JointTarget) -> str:
    """Why the target position is provably out of the workspace, or "" if it may be reached."""
    if not isinstance(target, Target):
        return ""
    centre, r = reach_radius(robot)
    if not np.isfinite(r):
        return ""
    dist = float(np.linalg.norm(target.position - centre))
    if dist > r * (1 + 1e-9):
        return (
            f"target position {np.round(target.position, 4).tolist()} m is out of reach:"
            f" {dist:.4f} m from the first joint, the arm reaches at most {r:.4f} m"
            f" ({dist - r:.4f} m too far)"
        )
    return ""
