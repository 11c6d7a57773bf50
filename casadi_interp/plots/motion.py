"""An animated GIF of the arm moving along the plan."""

from __future__ import annotations

import io
from typing import TYPE_CHECKING

import numpy as np

from .canvas import new_figure
from .scene import COLORS, Scene

if TYPE_CHECKING:
    from matplotlib.animation import PillowWriter


def _gif_writer(fps: float) -> PillowWriter:
    """matplotlib's PillowWriter, saving into memory (it needs a file name to pick GIF)."""
    from matplotlib.animation import PillowWriter

    class Writer(PillowWriter):
        def setup(self, fig, outfile, dpi=None):
            super().setup(fig, "motion.gif", dpi)  # the name only passes its check
            self.outfile = outfile

        def finish(self):
            self._frames[0].save(self.outfile, format="GIF", save_all=True,
                                 append_images=self._frames[1:],
                                 duration=int(1000 / self.fps), loop=0)  # fmt: skip

    # the stubs say int, but a float frame rate is fine: only our finish() uses it, as 1000 / fps
    return Writer(fps=fps)  # type: ignore[arg-type]


def motion_gif(result, frames: int | None = None, dpi: int = 72) -> bytes:
    """An animated GIF of the arm moving along the plan, the flange path drawn as it goes;
    plays in real time for T ≤ 4 s (at most 60 frames)."""
    sc = Scene(result, 200)
    T = sc.traj.duration
    n = frames or int(np.clip(round(15 * T), 12, 60))
    fig = new_figure((6.0, 5.4), layout=None)
    ax = fig.add_axes((0.0, 0.02, 1.0, 0.9), projection="3d")
    sc.setup(ax, zoom=0.82)
    ax.plot(*sc.path.T, color=COLORS["path"], lw=1.0, alpha=0.45, ls="--", zorder=3)  # all, faint
    sc.target_marker(ax, None)
    (trail,) = ax.plot([], [], [], color=COLORS["path"], lw=2.2, zorder=4)
    (arm,) = ax.plot([], [], [], "-o", color=COLORS["arm"], lw=3.0, ms=3.5, zorder=5)
    title = fig.suptitle("", fontsize=10)
    writer = _gif_writer(fps=n / max(T, 1e-9) if T <= 4 else n / 4)
    buf = io.BytesIO()
    # PillowWriter writes via PIL's Image.save, which takes a file object; stubs say a path
    with writer.saving(fig, buf, dpi):  # type: ignore[arg-type]
        for ti in np.linspace(0.0, T, n):
            k = int(np.searchsorted(sc.t, ti, side="right"))
            trail.set_data_3d(*sc.path[:k].T)
            arm.set_data_3d(*sc.arm(ti))
            title.set_text(f"{sc.robot.name}: t = {ti:.2f} s of T = {T:g} s")
            writer.grab_frame()
    return buf.getvalue()
