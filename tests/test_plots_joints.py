"""plots.joints: control, derivatives and torque per joint (paper Fig. 4), limits and notes."""

from __future__ import annotations

import numpy as np
import pytest

from casadi_interp import plots

from .conftest import handmade_result


@pytest.fixture(scope="module")
def result(planned_irb120):
    return planned_irb120


def test_plot_joints_has_u_derivatives_and_torque_per_joint(result):
    traj, robot = result.trajectory, result.robot
    fig = plots.plot_joints(result)
    rows, m = traj.order + 2, traj.dof
    axes = np.array(fig.axes).reshape(rows, m)
    ylabels = [a.get_ylabel() for a in axes[:, 0]]
    # plain text, no mathtext: "u = q⁽⁴⁾ [rad/s⁴]", "q‴ [rad/s³]", "q″", "q′", "q", "τ"
    assert ylabels[0] == "u = q⁽⁴⁾ [rad/s⁴]" and ylabels[1] == "q‴ [rad/s³]"
    assert ylabels[-3] == "q′ [rad/s]" and ylabels[-2] == "q [rad]" and ylabels[-1] == "τ [N m]"
    assert not any("$" in a.get_ylabel() + a.get_title() for a in axes.ravel())
    assert all(a.get_xlabel() == "t [s]" for a in axes[-1])
    t = traj.dense_times(80, 200.0)
    for j in range(m):
        # the curves are the trajectory: q row and τ row
        (q_line,) = [ln for ln in axes[-2, j].get_lines() if ln.get_color() == "tab:blue"]
        np.testing.assert_allclose(q_line.get_ydata(), traj.position(t)[:, j])
        (tau_line,) = [ln for ln in axes[-1, j].get_lines() if ln.get_color() == "tab:green"]
        np.testing.assert_allclose(tau_line.get_ydata(), traj.torques(t)[:, j], rtol=1e-12)
        # knot lines: one per inner knot on every axes
        knots = [c for c in axes[0, j].collections if c.get_gid() == "knots"]
        assert len(knots) == 1
        xs = sorted(seg[0, 0] for seg in knots[0].get_segments())
        np.testing.assert_allclose(xs, traj.knot_times[1:-1])
    # joint 2 moves close to its position limits (drawn red dashed at q_min and q_max)
    limits = [ln.get_ydata()[0] for ln in axes[-2, 1].get_lines() if ln.get_linestyle() == "--"]
    if limits:
        assert set(np.round(limits, 9)) <= {round(robot.q_min[1], 9), round(robot.q_max[1], 9)}
    texts = " ".join(t.get_text() for a in axes[-3:].ravel() for t in a.texts)
    assert "of limit" in texts or "off scale" in texts


def test_plot_joints_units_of_a_prismatic_joint_and_low_order(make_random_robot):
    res = handmade_result(make_random_robot, order=2)
    fig = plots.plot_joints(res)
    axes = np.array(fig.axes).reshape(4, 3)
    assert "rad" in axes[1, 0].get_ylabel()
    # column 2 is prismatic: labels are per row (first column), the data is in metres
    q_line = [ln for ln in axes[2, 1].get_lines() if ln.get_color() == "tab:blue"][0]
    t = res.trajectory.dense_times(80, 200.0)
    np.testing.assert_allclose(q_line.get_ydata(), res.trajectory.position(t)[:, 1])
    assert fig.get_suptitle().startswith(res.robot.name)


def _overlapping(fig):
    """(text, axes) pairs where a text's box overlaps an axes' data area, in display units."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    areas = [ax.get_window_extent(r) for ax in fig.axes]
    return [(t.get_text(), i) for ax in fig.axes for t in ax.texts if t.get_text()
            for i, area in enumerate(areas) if t.get_window_extent(r).overlaps(area)]


def test_joint_limit_notes_hide_no_data(result):
    """The "peak …% / off scale" notes sit outside every axes (nothing plotted under them), and
    the limits within reach are drawn as dashed lines."""
    fig = plots.plot_joints(result)
    notes = [t for ax in fig.axes for t in ax.texts]
    assert notes and all(t.get_bbox_patch() is None for t in notes)  # no opaque box either
    assert _overlapping(fig) == []
    dashed = [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(dashed) >= 2


def test_time_grid_on_every_row_tick_labels_on_the_bottom_row(result):
    """Every axes spans [0, T]; the bottom row carries the time ticks, each row above draws the
    same times as its grid (one collection, no tick artists)."""
    fig = plots.plot_joints(result)
    rows, m = result.trajectory.order + 2, result.trajectory.dof
    axes = np.array(fig.axes).reshape(rows, m)
    T = result.trajectory.duration
    ticks = axes[-1, 0].get_xticks()
    assert len(ticks) >= 3 and ticks[0] == 0.0 and ticks[-1] <= T
    for ax in axes.ravel():
        assert ax.get_xlim() == (0.0, T)
    for ax in axes[:-1].ravel():
        assert len(ax.get_xticks()) == 0
        (grid,) = [c for c in ax.collections if c.get_gid() == "grid"]
        np.testing.assert_allclose(sorted(s[0, 0] for s in grid.get_segments()), ticks)
