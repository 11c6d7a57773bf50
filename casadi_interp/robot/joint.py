"""A joint of the chain (origin, axis, kind) and the per-joint limits."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._util import as_array, readonly
from ..errors import ModelError
from .validate import check_transform

JOINT_KINDS = ("revolute", "prismatic")


@dataclass(frozen=True)
class Joint:
    """One joint: ``origin`` maps the parent body frame to the joint frame at q = 0; the joint
    then turns about (revolute) or slides along (prismatic) the unit ``axis`` of that frame.
    The child link's body frame is the joint frame after the motion."""

    name: str
    kind: str
    origin: np.ndarray
    axis: np.ndarray

    def __post_init__(self):
        if self.kind not in JOINT_KINDS:
            raise ModelError(
                f"joint {self.name!r}: kind {self.kind!r} is not supported; valid: {JOINT_KINDS}"
            )
        T = as_array(self.origin, (4, 4), f"joint {self.name!r} origin", ModelError)
        check_transform(T, f"joint {self.name!r} origin")
        ax = as_array(self.axis, (3,), f"joint {self.name!r} axis", ModelError)
        n = np.linalg.norm(ax)
        if not np.isfinite(n) or n < 1e-9:
            raise ModelError(f"joint {self.name!r}: axis {ax.tolist()} must be a non-zero vector")
        object.__setattr__(self, "origin", readonly(T))
        object.__setattr__(self, "axis", readonly(ax / n))



@dataclass(frozen=True)
class Limits:
    """Per-joint limits, SI: positions [rad or m], speeds [rad/s or m/s], efforts [N m or N].
    Optional acceleration/jerk limits are +inf when absent."""

    q_min: np.ndarray
    q_max: np.ndarray
    v_max: np.ndarray
    tau_max: np.ndarray
    a_max: np.ndarray | None = None
    j_max: np.ndarray | None = None
    names: tuple[str, ...] = ()

    def __post_init__(self):
        n = np.asarray(self.q_min).reshape(-1).shape[0]
        names = self.names or tuple(f"joint{i + 1}" for i in range(n))
        object.__setattr__(self, "names", tuple(names))
        for f in ("q_min", "q_max", "v_max", "tau_max", "a_max", "j_max"):
            v = getattr(self, f)
            if v is None:
                v = np.full(n, np.inf)
            a = as_array(v, (n,), f, ModelError)
            if np.any(np.isnan(a)):
                i = int(np.argmax(np.isnan(a)))
                raise ModelError(f"{f} of joint {i + 1} ({names[i]!r}) is NaN")
            object.__setattr__(self, f, readonly(a))
        for i in range(n):
            who = f"joint {i + 1} ({names[i]!r})"
            if self.q_min[i] > self.q_max[i]:
                raise ModelError(
                    f"{who}: q_min = {self.q_min[i]:.6g} > q_max = {self.q_max[i]:.6g};"
                    " need q_min <= q_max"
                )
            for f in ("v_max", "tau_max", "a_max", "j_max"):
                v = getattr(self, f)[i]
                if not v > 0:
                    raise ModelError(f"{who}: {f} = {v:.6g} must be > 0 (use inf for no limit)")

    @property
    def dof(self) -> int:
        return int(self.q_min.shape[0])
