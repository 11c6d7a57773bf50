"""plots.cost: the loss per iteration (paper Fig. 3) of every attempt, on a log axis."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp import plots

from .conftest import handmade_result


@pytest.fixture(scope="module")
def result(planned_irb120):
    return planned_irb120


def test_plot_cost_draws_each_attempts_history_on_a_log_axis(result):
    """Objective and constraint violation of every recorded attempt, in order, on one
    x axis that spans exactly the recorded iterates; a label per attempt."""
    fig = plots.plot_cost(result)
    (ax,) = fig.axes
    assert ax.get_yscale() == "log"
    runs = [a for a in result.attempts if a.objective_history or a.loss_history]
    assert runs, "the plan recorded no history"
    total = sum(max(len(a.objective_history), len(a.loss_history)) for a in runs)
    assert ax.get_xlim() == (-0.5, total - 0.5)
    assert f"{total} iterates" in ax.get_title()
    reach = [a for a in runs if a.name.startswith("reach")][-1]
    ys = [ln.get_ydata() for ln in ax.get_lines()]
    assert any(len(y) == len(reach.objective_history)
               and np.allclose(y, np.maximum(reach.objective_history, 1e-300)) for y in ys)
    texts = [t.get_text() for t in ax.texts]
    for a in runs:
        assert any(t.startswith(a.name) for t in texts), (a.name, texts)
    assert ax.get_legend() is not None


def test_plot_cost_into_a_given_axes_and_with_a_zero_loss(make_random_robot):
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot()
    res = handmade_result(make_random_robot)
    assert plots.plot_cost(res, ax=ax) is fig
    for ln in ax.get_lines():
        if len(ln.get_ydata()) == 4:
            assert np.all(np.asarray(ln.get_ydata()) > 0)  # exact 0 floored, not dropped


def test_plot_cost_divides_and_labels_attempts_in_order(make_random_robot):
    a1 = ci.AttemptRecord("stage 1 (eq. 12 at the knots)", "stalled", False, 3,
                          loss_history=(10.0, 1.0, 0.1))  # fmt: skip
    a2 = ci.AttemptRecord("reach/paper-seeded", "ok", True, 4,
                          objective_history=(5.0, 4.0, 3.0, 2.9, 2.9),
                          violation_history=(1.0, 0.1, 1e-5, 1e-12, 0.0))  # fmt: skip
    res = handmade_result(make_random_robot, attempts=(a1, a2))
    ax = plots.plot_cost(res).axes[0]
    by_len = {len(ln.get_xdata()): ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2}
    np.testing.assert_array_equal(by_len[3].get_xdata(), [0, 1, 2])
    np.testing.assert_array_equal(by_len[5].get_xdata(), 3 + np.arange(5))
    dividers = [ln for ln in ax.get_lines() if len(ln.get_xdata()) == 2
                and ln.get_xdata()[0] == ln.get_xdata()[1]]  # fmt: skip
    assert [d.get_xdata()[0] for d in dividers] == [2.5]
    texts = [t.get_text() for t in ax.texts]
    assert "failed" in texts[0] and "won" in texts[1]


def test_every_attempt_label_and_the_legend_lie_inside_the_figure():
    """A fixed layout (no constrained layout): the attempt labels, the legend and the axis
    labels still end inside the figure (the paper plan: its last attempt, one iterate long, is
    labelled at the right edge)."""
    res = ci.Planner(ci.load_robot("irb120"), history=True).plan(ci.paper_target(), 2.0)
    fig = plots.plot_cost(res)
    (ax,) = fig.axes
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    W, H = fig.bbox.width, fig.bbox.height
    boxes = [t.get_window_extent(r) for t in ax.texts]
    boxes += [ax.get_legend().get_window_extent(r), ax.xaxis.label.get_window_extent(r),
              ax.yaxis.label.get_window_extent(r)]  # fmt: skip
    for b in boxes:
        assert b.x0 >= 0 and b.y0 >= 0 and b.x1 <= W and b.y1 <= H, b
    assert all("$" not in t.get_text() for t in ax.get_yticklabels())  # plain-text decades
