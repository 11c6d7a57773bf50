"""The figures as PNG bytes (and the animation as GIF bytes), or written into a folder."""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .._util import atomic_write
from .cost import plot_cost
from .joints import plot_joints
from .motion import motion_gif
from .path import plot_path

#: file name → plotting function, as written by :func:`save_figures`
FIGURES = ("cost.png", "joints.png", "path.png")
_DPI = 110


def figure_bytes(result, animation: bool = True) -> dict[str, bytes]:
    """The three figures as PNG bytes and (``animation``) motion.gif, by file name (nothing
    written)."""
    out = {}
    plotters: tuple[Callable[[Any], Any], ...] = (plot_cost, plot_joints, plot_path)
    for name, fn in zip(FIGURES, plotters):
        fig = fn(result)
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=_DPI)
        out[name] = buf.getvalue()
    if animation:
        out["motion.gif"] = motion_gif(result)
    return out


def save_figures(result, out_dir: str | Path) -> list[Path]:
    """Write cost.png, joints.png and path.png into ``out_dir``, each atomically."""
    out = Path(out_dir)
    written = []
    for name, data in figure_bytes(result, animation=False).items():
        atomic_write(out / name, data)
        written.append(out / name)
    return written
