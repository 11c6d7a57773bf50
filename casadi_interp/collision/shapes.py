"""Obstacles and link capsules: frozen, validated geometric primitives (SI units, metres)."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._util import as_number, finite_vec3, readonly
from ..errors import InputError

__all__ = ["Plane", "Sphere", "Box", "Capsule", "Obstacle"]


def _vec3(value: Any, what: str) -> np.ndarray:
    return finite_vec3(value, what, InputError, " [m]")


def _length(value: Any, what: str, positive: bool = False) -> float:
    bound = "> 0" if positive else ">= 0"
    try:
        x = float(value)
    except (TypeError, ValueError) as e:
        raise InputError(f"{what}: expected a number {bound} [m], got {value!r}") from e
    if not np.isfinite(x) or x < 0 or (positive and x == 0):
        raise InputError(f"{what}: {value!r} must be a finite number {bound} [m]")
    return x


def _names(value: Any, what: str) -> tuple[str, ...]:
    names = (value,) if isinstance(value, str) else tuple(value)
    bad = [e for e in names if not isinstance(e, str)]
    if bad:
        raise InputError(f"{what}: {bad!r} are not link names (strings)")
    return names


@dataclass(frozen=True)
class Plane:
    """Half-space obstacle: the solid is {x : normal·x < offset} (base frame).

    ``normal`` may have any non-zero length; it is normalised (and ``offset`` divided by the same
    length), so the plane is the same set. ``exempt`` names links never checked against it
    (e.g. the link bolted to the floor)."""

    normal: Any
    offset: float = 0.0
    exempt: tuple[str, ...] = ()

    def __post_init__(self):
        n = _vec3(self.normal, "Plane normal")
        length = float(np.linalg.norm(n))
        if length < 1e-12:
            raise InputError(f"Plane normal: {n.tolist()} must be a non-zero vector")
        off = as_number(self.offset, "Plane offset", "m")
        object.__setattr__(self, "normal", readonly(n / length))
        object.__setattr__(self, "offset", off / length)
        object.__setattr__(self, "exempt", _names(self.exempt, "Plane exempt"))


@dataclass(frozen=True)
class Sphere:
    """Ball obstacle: ``center`` [m] in the base frame, ``radius`` >= 0 [m]."""

    center: Any
    radius: float
    exempt: tuple[str, ...] = field(default=())

    def __post_init__(self):
        object.__setattr__(self, "center", readonly(_vec3(self.center, "Sphere center")))
        object.__setattr__(self, "radius", _length(self.radius, "Sphere radius"))
        object.__setattr__(self, "exempt", _names(self.exempt, "Sphere exempt"))


@dataclass(frozen=True)
class Box:
    """Oriented box obstacle: ``center`` [m] and ``rotation`` (3x3, box axes in the base frame,
    identity when None); ``size`` = full edge lengths [m] along the box axes, each > 0."""

    center: Any
    size: Any
    rotation: Any = None
    exempt: tuple[str, ...] = field(default=())

    def __post_init__(self):
        c = _vec3(self.center, "Box center")
        s = _vec3(self.size, "Box size")
        for k in range(3):
            _length(s[k], f"Box size[{k}]", positive=True)
        R = np.eye(3) if self.rotation is None else self.rotation
        try:
            R = np.asarray(R, dtype=float)
        except (TypeError, ValueError) as e:
            raise InputError(f"Box rotation: expected a 3x3 matrix, got {R!r}") from e
        if R.shape != (3, 3) or not np.all(np.isfinite(R)):
            raise InputError(f"Box rotation: expected a finite 3x3 matrix, got shape {R.shape}")
        if not np.allclose(R @ R.T, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise InputError(
                f"Box rotation: {R.tolist()} is not a rotation (need R Rᵀ = I to 1e-9, det +1)"
            )
        object.__setattr__(self, "center", readonly(c))
        object.__setattr__(self, "size", readonly(s))
        object.__setattr__(self, "rotation", readonly(R))
        object.__setattr__(self, "exempt", _names(self.exempt, "Box exempt"))

    @property
    def half(self) -> np.ndarray:
        """Half edge lengths [m]."""
        return self.size / 2


@dataclass(frozen=True)
class Capsule:
    """Segment a→b [m] swept by a ball of ``radius`` >= 0 [m]; a sphere when a = b.

    An obstacle when given in the base frame; a link's collision body when given in that link's
    body frame (:class:`~casadi_interp.collision.CollisionModel`)."""

    a: Any
    b: Any
    radius: float
    exempt: tuple[str, ...] = field(default=())

    def __post_init__(self):
        object.__setattr__(self, "a", readonly(_vec3(self.a, "Capsule a")))
        object.__setattr__(self, "b", readonly(_vec3(self.b, "Capsule b")))
        object.__setattr__(self, "radius", _length(self.radius, "Capsule radius"))
        object.__setattr__(self, "exempt", _names(self.exempt, "Capsule exempt"))

    @property
    def length(self) -> float:
        """|b − a| [m]."""
        return float(np.linalg.norm(self.b - self.a))


Obstacle = Plane | Sphere | Box | Capsule


def workspace_of(result: Any) -> tuple[tuple, bool | Plane, dict[str, float] | None]:
    """(obstacles, floor, radii) the plan was made with, from its ``workspace`` (kept in a
    saved result too); none when it has none."""
    ws = getattr(result, "workspace", None) or {}
    return (tuple(ws.get("obstacles", ())), bool(ws.get("floor", False)),
            dict(ws["radii"]) if ws.get("radii") else None)  # fmt: skip
