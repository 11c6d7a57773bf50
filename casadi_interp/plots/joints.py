"""Per joint: the control, its integrals and the torque against their limits (Fig. 4)."""

from __future__ import annotations

import numpy as np

from .canvas import GRID, KNOT, LIMIT, SPLICE, new_figure, sup


def _units(kind: str) -> tuple[str, str]:
    return ("rad", "N m") if kind == "revolute" else ("m", "N")


def _deriv_label(d: int, n: int, base: str) -> str:
    """Axis label of the d-th derivative, e.g. "q″ [rad/s²]"; d = n is the control "u = q⁽ⁿ⁾"
    (plain text: mathtext costs a parser per figure)."""
    unit = base if d == 0 else f"{base}/s" if d == 1 else f"{base}/s{sup(d)}"
    sym = {0: "q", 1: "q′", 2: "q″", 3: "q‴"}.get(d, f"q{sup(f'({d})')}")
    if d == n:
        sym = f"u = q{sup(f'({n})')}"
    return f"{sym} [{unit}]"


def _limit_lines(ax, lo: float, hi: float, data: np.ndarray) -> None:
    """Red dashed limit lines and the peak |value|/limit; a limit far outside the data is
    stated, not drawn, so the curve stays readable."""
    peak = float(np.max(np.abs(data))) if data.size else 0.0
    span = max(peak, 1e-12)
    finite = [v for v in (lo, hi) if np.isfinite(v)]
    if not finite:
        return
    drawn = [v for v in finite if abs(v) <= 4 * span]
    for v in drawn:
        ax.axhline(v, **LIMIT)
    if lo < 0 < hi:
        ratio = max(np.max(data) / hi if np.isfinite(hi) else 0, np.min(data) / lo if
                    np.isfinite(lo) else 0)  # fmt: skip
        txt = f"peak {100 * ratio:.0f}% of limit"
    else:
        txt = ""
    if len(drawn) < len(finite):
        if len(finite) == 2 and lo == -hi:
            off = f"±{hi:.3g}"
        else:
            off = " / ".join(f"{v:.3g}" for v in finite if v not in drawn)
        txt = f"limit {off} off scale" + (f", peak {100 * ratio:.0f}%" if txt else "")
    if txt:  # above the axes, right-aligned: outside the data area, clear of the offset text
        ax.text(1.0, 1.03, txt, transform=ax.transAxes, ha="right", va="bottom", fontsize=6,
                color="tab:red", clip_on=False)  # fmt: skip


def plot_joints(result, points_per_interval: int = 80):
    """Per joint (columns): u = q^(n), q^(n-1), …, q and τ (rows), with the limits (red dashed)
    and the knot times (dotted) — the paper's Fig. 4, for every joint."""
    traj, robot = result.trajectory, result.robot
    n, m = traj.order, traj.dof
    t = traj.dense_times(points_per_interval, rate=200.0)
    S = traj.sample(t)
    tau = traj.torques(t)
    lim = robot.limits
    bounds = {0: (lim.q_min, lim.q_max), 1: (-lim.v_max, lim.v_max),
              2: (-lim.a_max, lim.a_max), 3: (-lim.j_max, lim.j_max)}  # fmt: skip
    rows = n + 2  # u, q^(n-1) … q, τ
    from matplotlib.ticker import FixedLocator, MaxNLocator, NullLocator

    W, H = 2.35 * m + 0.9, 1.45 * rows + 1.0
    # constrained layout costs seconds on ~40 axes: a fixed grid is laid out by hand
    fig = new_figure((W, H), layout=None)
    fig.subplots_adjust(left=0.75 / W, right=1 - 0.15 / W, bottom=0.85 / H, top=1 - 0.95 / H,
                        wspace=0.42, hspace=0.3)  # fmt: skip
    # x not shared: the inner rows get no x ticks at all (a tick is ~1 ms of artists), their
    # time grid one collection at the bottom row's tick times
    axes = fig.subplots(rows, m, squeeze=False)
    T = traj.duration
    xt = MaxNLocator(4).tick_values(0.0, T)
    xt = xt[(xt >= -1e-9 * T) & (xt <= T * (1 + 1e-9))]
    knots = traj.knot_times
    # a spliced plan: its splice times drawn apart from the knots
    splices = np.asarray(getattr(traj, "splice_times", ()), float)
    inner = [tk for tk in knots[1:-1] if not np.any(np.isclose(tk, splices, rtol=0, atol=1e-12))]
    controls = traj.sample(0.5 * (knots[:-1] + knots[1:]))[:, n, :]  # u per interval
    for j in range(m):
        base, eff = _units(robot.joints[j].kind)
        for r in range(rows):
            ax = axes[r, j]
            # one collection per kind (an axvline each costs ~1 ms on ~40 axes)
            if inner:
                ax.vlines(inner, 0, 1, transform=ax.get_xaxis_transform(), gid="knots", **KNOT)
            if len(splices):
                ax.vlines(splices, 0, 1, transform=ax.get_xaxis_transform(), gid="splices",
                          **SPLICE)  # fmt: skip
            if r == 0:  # the piecewise-constant control
                ax.stairs(controls[:, j], knots, color="tab:purple", lw=1.3, baseline=None)
                data, d = controls[:, j], n
                label = _deriv_label(n, n, base)
            elif r <= n:
                d = n - r
                data = S[:, d, j]
                ax.plot(t, data, color="tab:blue", lw=1.2)
                label = _deriv_label(d, n, base)
            else:
                d, data = None, tau[:, j]
                ax.plot(t, data, color="tab:green", lw=1.2)
                label = f"τ [{eff}]"
                _limit_lines(ax, -lim.tau_max[j], lim.tau_max[j], data)
            if d is not None and d in bounds:
                lo, hi = bounds[d][0][j], bounds[d][1][j]
                _limit_lines(ax, lo, hi, data)
            ax.tick_params(labelsize=7)
            # the in-view ticks alone (a locator's extra ones are built as artists too)
            lo_y, hi_y = ax.get_ylim()
            yt = MaxNLocator(4).tick_values(lo_y, hi_y)
            eps = 1e-9 * (hi_y - lo_y)
            ax.yaxis.set_major_locator(FixedLocator(yt[(yt >= lo_y - eps) & (yt <= hi_y + eps)]))
            ax.yaxis.get_offset_text().set_fontsize(7)
            ax.yaxis.grid(True, **GRID)
            if r < rows - 1:
                ax.xaxis.set_major_locator(NullLocator())
                ax.vlines(xt, 0, 1, transform=ax.get_xaxis_transform(), gid="grid", zorder=0.5,
                          **GRID)  # fmt: skip
            else:
                ax.xaxis.set_major_locator(FixedLocator(xt))
                ax.xaxis.grid(True, **GRID)
            ax.set_xlim(0, T)
            if j == 0:
                ax.set_ylabel(label, fontsize=8)
            if r == 0:
                nm = robot.joint_names[j]
                title = f"joint {j + 1}" + ("" if nm == f"joint{j + 1}" else f"\n{nm}")
                ax.set_title(title, fontsize=8, pad=11)  # above the limit note
            if r == rows - 1:
                ax.set_xlabel("t [s]", fontsize=8)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color="tab:purple", lw=1.3), Line2D([], [], color="tab:blue"),
               Line2D([], [], color="tab:green"), Line2D([], [], **LIMIT),
               Line2D([], [], **KNOT)]  # fmt: skip
    labels = ["control u (piecewise constant)", "q and its derivatives", "torque τ (eq. 11)",
              "limit", "knot (interval boundary)"]  # fmt: skip
    if len(splices):
        handles.append(Line2D([], [], **SPLICE))
        labels.append("splice (re-plan)")
    fig.legend(handles, labels, loc="lower center", ncols=len(labels), fontsize=8,
               frameon=False)  # fmt: skip
    fig.suptitle(
        f"{robot.name}: control u = q{sup(f'({n})')}, its integrals and torque τ per joint"
        f" (T = {traj.duration:g} s, {len(knots) - 1} intervals"
        + (f", spliced at t = {', '.join(f'{x:g}' for x in splices)} s)" if len(splices) else ")"),
        fontsize=10,
    )
    return fig
