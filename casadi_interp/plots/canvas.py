"""The headless canvas every figure is drawn on, and the line styles the figures share."""

from __future__ import annotations

from typing import Any, Literal

LIMIT: dict[str, Any] = {"color": "tab:red", "ls": "--", "lw": 1.0}
KNOT: dict[str, Any] = {"color": "0.45", "lw": 0.8, "alpha": 0.6, "ls": ":"}
SPLICE: dict[str, Any] = {"color": "tab:orange", "lw": 1.2, "alpha": 0.9, "ls": "-."}
GRID: dict[str, Any] = {"color": "#b0b0b0", "lw": 0.8, "alpha": 0.25}  # matplotlib's grid, faint

_SUP = str.maketrans("0123456789()-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁽⁾⁻")


def sup(text: object) -> str:
    """``text`` in Unicode superscripts ("(4)" → "⁽⁴⁾"): plain text, no mathtext to parse."""
    return str(text).translate(_SUP)


def load_matplotlib() -> None:
    """Import what the figures draw with (Agg, mplot3d, PIL), e.g. before forking a renderer,
    so that the forked process inherits it instead of importing it again."""
    import matplotlib.backends.backend_agg  # noqa: F401
    import matplotlib.figure  # noqa: F401
    import mpl_toolkits.mplot3d  # noqa: F401


def new_figure(
    figsize, layout: Literal["constrained", "compressed", "tight"] | None = "constrained"
):
    """A Figure on the Agg canvas, not registered with pyplot: headless, no global state."""
    # matplotlib is heavy: imported when a figure is drawn, never by ``import casadi_interp``
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, layout=layout)
    FigureCanvasAgg(fig)
    return fig
