"""The per-iteration history of a plan: objective, violation and the paper's loss (Fig. 3)."""

from __future__ import annotations

import numpy as np

from .canvas import KNOT, new_figure, sup


def _positive(v: np.ndarray, floor: float) -> np.ndarray:
    return np.maximum(np.asarray(v, float), floor)


def plot_cost(result, ax=None):
    """Per attempt, in order, divided and labelled: the objective the attempt minimises, its
    largest constraint violation, and the paper's loss (eq. 12) per solver iterate, log scale
    (for the paper formulation the objective is eq. 12 itself: its Fig. 3)."""
    from matplotlib.ticker import FuncFormatter

    own = ax is None
    if ax is None:
        fig = new_figure((7.2, 4.4), layout=None)  # constrained layout: a second draw pass
        fig.subplots_adjust(left=0.11, right=0.98, bottom=0.22, top=0.93)  # room for the legend
        ax = fig.add_subplot()
    fig = ax.figure
    note = None
    runs = [a for a in result.attempts if a.loss_history or a.objective_history]
    every = np.concatenate([np.r_[a.loss_history, a.objective_history, a.violation_history]
                            for a in runs]) if runs else np.zeros(0)  # fmt: skip
    pos = every[np.isfinite(every) & (every > 0)]
    floor = max(float(pos.min()) if pos.size else 1e-300, 1e-300)
    start, drawn = 0, set()
    styles = {"objective": dict(color="tab:blue", marker="o", ms=3, lw=1.2),
              "violation": dict(color="tab:red", marker="s", ms=2.5, lw=1.0),
              "loss": dict(color="0.45", marker=".", ms=3, lw=0.9, ls="--")}  # fmt: skip
    labels = {"objective": "objective minimised", "violation": "largest constraint violation",
              "loss": "paper loss, eq. (12)"}  # fmt: skip
    for i, a in enumerate(runs):
        n = max(len(a.loss_history), len(a.objective_history), len(a.violation_history))
        series = {"objective": a.objective_history, "violation": a.violation_history,
                  "loss": a.loss_history}  # fmt: skip
        paper_obj = a.name.startswith(("stage 1", "paper"))
        for key, vals in series.items():
            if not len(vals) or (key == "objective" and paper_obj and a.loss_history):
                continue  # eq. (12) is the objective there: drawn once, as the loss
            x = start + np.arange(len(vals))
            ax.semilogy(x, _positive(vals, floor), **styles[key],
                        label=None if key in drawn else labels[key])  # fmt: skip
            drawn.add(key)
        if i:
            ax.axvline(start - 0.5, **KNOT)
        verdict = "won" if a.name == result.winner else ("passed" if a.success else "failed")
        note = ax.annotate(f"{a.name}\n{a.iterations} it., {verdict}", (start, 0.0),
                    xycoords=("data", "axes fraction"), xytext=(3, 3),
                    textcoords="offset points", va="bottom", fontsize=7,
                    color="0.25")  # fmt: skip
        start += n
    if runs:
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=3, fontsize=8,
                  frameon=False)  # fmt: skip
        ax.set_xlim(-0.5, start - 0.5)
    else:
        ax.text(0.5, 0.5, "no iterations recorded (plan with history=True)", ha="center",
                va="center", transform=ax.transAxes)  # fmt: skip
    ax.set_xlabel("recorded solver iterate (attempts in order)")
    ax.set_ylabel("value [SI units; log scale]")
    ax.set_title(f"Per-iteration history ({result.status}): {start} iterates over"
                 f" {len(runs)} solve(s), {result.solve_time:.2f} s in total",
                 fontsize=10)  # fmt: skip
    ax.grid(True, which="major", alpha=0.3)
    if own and note is not None:
        _fit_last_note(fig, ax, note)
    if ax.get_yscale() == "log":  # decades as plain text (10⁻⁵): no mathtext to parse
        ax.yaxis.set_major_formatter(FuncFormatter(_decade))
    return fig


def _fit_last_note(fig, ax, note) -> None:
    """Narrow the axes so that the last attempt's label (at its start, 3 pt right) ends inside
    the figure: one text measured, not the whole figure laid out."""
    width = note.get_window_extent(fig.canvas.get_renderer()).width / fig.bbox.width
    x0, x1 = ax.get_xlim()
    frac = (note.xy[0] - x0) / (x1 - x0)
    pos = ax.get_position()
    room = 0.99 - 3 / 72 * fig.dpi / fig.bbox.width - width - pos.x0
    if frac > 0 and pos.x0 + (pos.x1 - pos.x0) * frac > pos.x0 + room:
        fig.subplots_adjust(right=max(pos.x0 + room / frac, 0.5))


def _decade(v: float, _pos=None) -> str:
    e = np.log10(v) if v > 0 else np.nan
    return f"10{sup(int(round(e)))}" if np.isfinite(e) and abs(e - round(e)) < 1e-9 else ""
