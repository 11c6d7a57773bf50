"""plots.canvas: figures on the headless Agg canvas, never registered with pyplot."""

from __future__ import annotations

import sys

import pytest

from casadi_interp import plots
from casadi_interp.plots.canvas import new_figure


@pytest.fixture(scope="module")
def result(planned_irb120):
    return planned_irb120


def test_figures_stay_out_of_pyplot(result):
    """Figures are built on the Agg canvas directly: no pyplot figure manager, no GUI."""
    fig = plots.plot_cost(result)
    assert type(fig.canvas).__name__ == "FigureCanvasAgg"
    if "matplotlib.pyplot" in sys.modules:
        assert sys.modules["matplotlib.pyplot"].get_fignums() == []


def test_new_figure_is_agg_with_the_shared_line_styles():
    from casadi_interp.plots.canvas import KNOT, LIMIT

    fig = new_figure((3.0, 2.0), layout=None)
    assert type(fig.canvas).__name__ == "FigureCanvasAgg" and fig.axes == []
    assert tuple(fig.get_size_inches()) == (3.0, 2.0)
    ax = fig.add_subplot()
    (ln,) = ax.plot([0, 1], [1, 1], **LIMIT)
    assert ln.get_linestyle() == "--" and ln.get_color() == "tab:red"
    assert ax.plot([0, 1], [0, 0], **KNOT)[0].get_linestyle() == ":"
    assert new_figure((3.0, 2.0)).get_layout_engine() is not None  # constrained by default
