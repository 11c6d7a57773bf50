"""Feasibility maps: a grid of positions at one orientation, planned; per cell success or the
binding limit, and the plan time (``casadi-interp reachmap``)."""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import numpy as np

from .._util import atomic_write
from ..errors import InputError
from ..robot.model import Robot
from ..task.target import Target
from ..viewer import write_reachmap_html
from .files import binding_limit, binding_quantity, save_figure
from .front import plan_many
from .outcomes import legend, outcome_label

__all__ = ["feasibility_map", "write_map"]


def _axis(v: Any, name: str) -> np.ndarray:
    if isinstance(v, tuple) and len(v) == 3 and not isinstance(v[0], (list, tuple, np.ndarray)):
        start, stop, step = (float(s) for s in v)
        if not step > 0 or stop < start:
            raise InputError(f"{name}: (start, stop, step) = {v} needs step > 0, stop >= start")
        return start + step * np.arange(int(np.floor((stop - start) / step + 1e-9)) + 1)
    a = np.atleast_1d(np.asarray(v, float))
    if a.ndim != 1 or a.size == 0 or not np.all(np.isfinite(a)):
        raise InputError(f"{name}: expected finite positions [m] or (start, stop, step)")
    return a


def feasibility_map(robot: Robot, *, duration: float = 2.0, x: Any, y: Any, z: Any,
                    rpy=None, quat=None, orientation=None, executor=None,
                    workers: int | None = None, progress: bool = True,
                    **plan_options) -> dict[str, Any]:  # fmt: skip
    """Plan the flange to every grid position (x × y × z [m], each an array or (start, stop,
    step) with the stop included) at one orientation (``rpy``, ``quat`` or the 3×3
    ``orientation``; default identity), zero twist, in ``duration`` [s]; options as for
    :func:`~casadi_interp.batch.front.plan_many`.

    Returns a dict: "x", "y", "z" (the axes), "orientation" (3×3), "duration", and arrays of
    shape (len(z), len(y), len(x)): "success" (bool), "status", "binding" ("solved", the
    bound quantity such as "torque", else the status), "binding_limit" (text), "solve_time"
    [s]; "labels" (each binding category in user words, e.g. "torque limit binds");
    "results" (the PlanResults, flat in z, y, x order)."""
    xs, ys, zs = _axis(x, "x"), _axis(y, "y"), _axis(z, "z")
    R = Target(np.zeros(3), orientation, rpy=rpy, quat=quat).orientation
    Z, Y, X = np.meshgrid(zs, ys, xs, indexing="ij")
    targets = [Target(p, R) for p in np.c_[X.ravel(), Y.ravel(), Z.ravel()]]
    results = plan_many(robot, targets, duration=duration, executor=executor, workers=workers,
                        progress=progress, **plan_options)  # fmt: skip
    shape = Z.shape

    def grid(f, dtype=object):
        return np.array([f(r) for r in results], dtype=dtype).reshape(shape)

    binding = grid(binding_quantity)
    return {"x": xs, "y": ys, "z": zs, "orientation": R, "duration": float(duration),
            "success": grid(lambda r: r.success, bool), "status": grid(lambda r: r.status),
            "binding": binding, "binding_limit": grid(binding_limit),
            "labels": {str(c): outcome_label(c) for c in set(binding.ravel())},
            "solve_time": grid(lambda r: r.solve_time, float), "results": results}  # fmt: skip


def write_map(fmap: dict, out: str | Path) -> list[Path]:
    """DIR/reachmap.csv (one row per cell), DIR/reachmap.png (a 2-D slice at the middle z:
    outcome and plan time; a 3-D scatter of every cell) and DIR/reachmap.html (every cell in an
    interactive 3-D scene, coloured by outcome; a click shows its message)."""
    out = Path(out)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["x", "y", "z", "success", "status", "binding", "binding_limit", "solve_time"])
    for k, j, i in np.ndindex(fmap["success"].shape):
        xyz = (f"{fmap[a][n]:.9g}" for a, n in (("x", i), ("y", j), ("z", k)))
        w.writerow([*xyz, int(fmap["success"][k, j, i]),
                    fmap["status"][k, j, i], fmap["binding"][k, j, i],
                    fmap["binding_limit"][k, j, i],
                    f"{fmap['solve_time'][k, j, i]:.6g}"])  # fmt: skip
    csv_path, png_path = out / "reachmap.csv", out / "reachmap.png"
    atomic_write(csv_path, buf.getvalue())
    _draw(fmap, png_path)
    html_path = write_reachmap_html(fmap, out / "reachmap.html")
    return [csv_path, png_path, html_path]


def _draw(fmap: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import BoundaryNorm, ListedColormap

    xs, ys, zs = fmap["x"], fmap["y"], fmap["z"]
    entries = legend(fmap["binding"].ravel())
    cats = [c for c, _, _ in entries]
    labels = [lab for _, lab, _ in entries]
    colours = [col for _, _, col in entries]
    code = np.vectorize(lambda c: cats.index(str(c)))(fmap["binding"]).astype(float)
    k = len(zs) // 2
    cmap = ListedColormap(colours)
    norm = BoundaryNorm(np.arange(len(cats) + 1) - 0.5, len(cats))
    fig = plt.figure(figsize=(15, 4.8))
    ax1 = fig.add_subplot(1, 3, 1)
    m = ax1.pcolormesh(_edges(xs), _edges(ys), code[k], cmap=cmap, norm=norm)
    cb = fig.colorbar(m, ax=ax1, ticks=range(len(cats)))
    cb.ax.set_yticklabels(labels, fontsize=8)
    ax1.set_title(f"outcome / binding limit at z = {zs[k]:.3g} m")
    ax2 = fig.add_subplot(1, 3, 2)
    m2 = ax2.pcolormesh(_edges(xs), _edges(ys), fmap["solve_time"][k] * 1e3, cmap="viridis")
    fig.colorbar(m2, ax=ax2, label="plan time [ms]")
    ax2.set_title(f"plan time at z = {zs[k]:.3g} m")
    for ax in (ax1, ax2):
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
    ax3 = fig.add_subplot(1, 3, 3, projection="3d")
    Z, Y, X = np.meshgrid(zs, ys, xs, indexing="ij")
    for c, lab, col in entries:
        sel = fmap["binding"] == c
        ax3.scatter(X[sel], Y[sel], Z[sel], color=col, s=12, label=f"{lab} ({int(sel.sum())})")
    ax3.set_xlabel("x [m]")
    ax3.set_ylabel("y [m]")
    ax3.set_zlabel("z [m]")
    ax3.legend(fontsize=7, loc="upper left")
    n, ok = fmap["success"].size, int(fmap["success"].sum())
    fig.suptitle(f"{ok}/{n} positions planned in T = {fmap['duration']:g} s")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    save_figure(fig, path, dpi=100)
    plt.close(fig)


def _edges(c: np.ndarray) -> np.ndarray:
    """Cell edges around centres ``c`` (a single centre gets a ±5 mm cell)."""
    if c.size == 1:
        return np.array([c[0] - 0.005, c[0] + 0.005])
    mid = 0.5 * (c[1:] + c[:-1])
    return np.r_[2 * c[0] - mid[0], mid, 2 * c[-1] - mid[-1]]
