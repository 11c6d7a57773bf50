"""Rigid-body inertia of a link and the merging of two bodies (parallel-axis theorem)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .._util import as_array, readonly
from ..errors import ModelError


@dataclass(frozen=True)
class LinkInertia:
    """Rigid-body inertia of a link: mass [kg], centre of mass [m] in the link's body frame,
    inertia tensor [kg m^2] about the centre of mass with body-frame axes."""

    mass: float = 0.0
    com: np.ndarray = field(default_factory=lambda: np.zeros(3))
    inertia: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    name: str = ""

    def __post_init__(self):
        who = f"link {self.name!r}" if self.name else "link"
        m = float(self.mass)
        if not np.isfinite(m) or m < 0:
            raise ModelError(f"{who} mass: {self.mass!r} must be a finite number >= 0 [kg]")
        com = as_array(self.com, (3,), f"{who} com", ModelError)
        inertia = as_array(self.inertia, (3, 3), f"{who} inertia", ModelError)
        if not (np.all(np.isfinite(com)) and np.all(np.isfinite(inertia))):
            raise ModelError(f"{who}: com and inertia must be finite")
        if not np.allclose(inertia, inertia.T, atol=1e-12, rtol=1e-9):
            raise ModelError(f"{who} inertia: matrix {inertia.tolist()} is not symmetric")
        object.__setattr__(self, "mass", m)
        object.__setattr__(self, "com", readonly(com))
        object.__setattr__(self, "inertia", readonly(0.5 * (inertia + inertia.T)))

    def transformed(self, T: np.ndarray) -> LinkInertia:
        """The same body expressed in a frame F where ``T`` maps the old frame into F."""
        R, p = T[:3, :3], T[:3, 3]
        return LinkInertia(self.mass, R @ self.com + p, R @ self.inertia @ R.T, self.name)

    def warnings(self) -> list[str]:
        who = f"link {self.name!r}" if self.name else "link"
        out = []
        ev = np.linalg.eigvalsh(self.inertia)
        if self.mass == 0 and np.any(np.abs(ev) > 0):
            out.append(f"{who}: zero mass but non-zero inertia {np.round(ev, 6).tolist()}")
        if np.any(ev <= 0) and self.mass > 0:
            out.append(f"{who}: inertia tensor is not positive definite (eigenvalues {ev})")
        elif self.mass > 0:
            a, b, c = np.sort(ev)
            if a + b < c * (1 - 1e-9):
                out.append(
                    f"{who}: principal moments {a:.6g}, {b:.6g}, {c:.6g} kg m^2 violate the"
                    f" triangle inequality ({a:.6g} + {b:.6g} < {c:.6g}): no real body has them"
                )
        return out


def combine_inertia(a: LinkInertia, b: LinkInertia) -> LinkInertia:
    """Two rigid bodies in the same frame merged into one (parallel-axis theorem)."""
    m = a.mass + b.mass
    if m == 0:
        return LinkInertia(0.0, np.zeros(3), a.inertia + b.inertia, a.name)
    c = (a.mass * a.com + b.mass * b.com) / m

    def shift(li: LinkInertia) -> np.ndarray:
        d = li.com - c
        return li.inertia + li.mass * (d @ d * np.eye(3) - np.outer(d, d))

    return LinkInertia(m, c, shift(a) + shift(b), a.name)
