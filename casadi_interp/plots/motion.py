"""An animated GIF of the arm moving along the plan."""

from __future__ import annotations

import io

import numpy as np
from PIL import Image

from .canvas import new_figure
from .scene import COLORS, Scene


def motion_gif(result, frames: int | None = None, dpi: int = 72) -> bytes:
    """An animated GIF of the arm moving along the plan, the flange path drawn as it goes;
    plays in real time for T ≤ 4 s (at most 60 frames).

    The still parts (axes, floor, base, the faint whole path, the target) are drawn once; each
    frame restores that background and draws only the arm, the trail and the title on it
    (blitting), so a frame costs milliseconds, not a full 3-D redraw; the title says T once,
    the time of the frame below it."""
    sc = Scene(result, 200)
    T = sc.traj.duration
    n = frames or int(np.clip(round(15 * T), 12, 60))
    fig = new_figure((6.0, 5.4), layout=None)
    fig.set_dpi(dpi)
    ax = fig.add_axes((0.0, 0.02, 1.0, 0.9), projection="3d")
    sc.setup(ax, zoom=0.82)
    ax.plot(*sc.path.T, color=COLORS["path"], lw=1.0, alpha=0.45, ls="--", zorder=3)  # all, faint
    sc.target_marker(ax, None)
    (trail,) = ax.plot([], [], [], color=COLORS["path"], lw=2.2, zorder=4, animated=True)
    (arm,) = ax.plot([], [], [], "-o", color=COLORS["arm"], lw=3.0, ms=3.5, zorder=5,
                     animated=True)  # fmt: skip
    # the still part of the title drawn once; per frame only the few glyphs of the time
    fig.suptitle(f"{sc.robot.name}: the plan of T = {T:g} s", fontsize=10)
    clock = fig.text(0.5, 0.935, "", ha="center", va="top", fontsize=10, animated=True)
    canvas = fig.canvas
    canvas.draw()  # the still parts (animated artists are left out), and the 3-D projection
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    for ti in np.linspace(0.0, T, n):
        k = int(np.searchsorted(sc.t, ti, side="right"))
        trail.set_data_3d(*sc.path[:k].T)
        arm.set_data_3d(*sc.arm(ti))
        clock.set_text(f"t = {ti:.2f} s")
        canvas.restore_region(background)
        ax.draw_artist(trail)
        ax.draw_artist(arm)
        fig.draw_artist(clock)
        images.append(np.asarray(canvas.buffer_rgba())[..., :3].copy())
    fps = n / max(T, 1e-9) if T <= 4 else n / 4
    frames_p = _paletted(images)
    buf = io.BytesIO()
    frames_p[0].save(buf, format="GIF", save_all=True, append_images=frames_p[1:],
                     duration=int(1000 / fps), loop=0)  # fmt: skip
    return buf.getvalue()


def _paletted(images: list[np.ndarray], colors: int = 128) -> list[Image.Image]:
    """The RGB frames on one palette (median cut of the first and last frame), each pixel
    mapped to the palette colour nearest its 15-bit colour: one quantisation for the whole
    animation instead of one per frame, and no flicker between frames' palettes."""
    sample = Image.fromarray(np.vstack([images[0], images[-1]]))
    pal_img = sample.quantize(colors=colors, method=Image.Quantize.MEDIANCUT)
    palette = np.asarray(pal_img.getpalette() or [0, 0, 0], float)[: 3 * colors].reshape(-1, 3)
    q = np.stack(images) >> 3
    codes = (q[..., 0].astype(np.int32) << 10) | (q[..., 1].astype(np.int32) << 5) | q[..., 2]
    present = np.zeros(1 << 15, bool)
    present[codes] = True
    used = np.flatnonzero(present)  # the few colours the frames use
    rgb = np.stack([(used >> 10) & 31, (used >> 5) & 31, used & 31], -1) * (255 / 31)
    lut = np.zeros(1 << 15, np.uint8)
    lut[used] = np.argmin(((rgb[:, None, :] - palette[None]) ** 2).sum(-1), axis=1)
    index = lut[codes]
    flat = palette.astype(np.uint8).ravel().tolist()
    out = []
    for frame in index:
        im = Image.fromarray(frame, "P")
        im.putpalette(flat)
        out.append(im)
    return out
