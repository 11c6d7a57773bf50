"""plots.path: the 3-D end-effector path (paper Figs. 2, 5), target frame and arrows."""

from __future__ import annotations

import numpy as np
import pytest

from casadi_interp import plots


@pytest.fixture(scope="module")
def result(planned_irb120):
    return planned_irb120


def test_plot_path_follows_fk_and_draws_target_arrows(result):
    fig = plots.plot_path(result)
    ax = fig.axes[0]
    assert ax.name == "3d"
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    path = lines["end-effector path"]
    x, y, z = path.get_data_3d()
    t = np.linspace(0, result.trajectory.duration, len(x))
    expect = np.array([result.robot.fk(q)[:3, 3] for q in result.trajectory.position(t[::40])])
    np.testing.assert_allclose(np.c_[x, y, z][::40], expect, atol=1e-12)
    np.testing.assert_allclose([x[-1], y[-1], z[-1]], result.target.position, atol=1e-9)
    labels = [h.get_label() for h in ax.collections]
    assert any(lab.startswith("target linear velocity") for lab in labels)
    assert any(lab.startswith("target angular velocity") for lab in labels)
    assert (ax.get_xlabel(), ax.get_ylabel(), ax.get_zlabel()) == ("x [m]", "y [m]", "z [m]")
    assert "end-effector path" in fig.get_suptitle()


def test_plot_path_floor_base_ghosts_bold_target_equal_scale(result):
    fig = plots.plot_path(result)
    ax = fig.axes[0]
    (floor,) = [c for c in ax.collections if c.get_label() == "floor z = 0"]
    np.testing.assert_array_equal(np.asarray(floor._faces)[..., 2], 0.0)
    assert ax.get_zlim()[0] < 0 < ax.get_zlim()[1]
    assert any(c.get_label() == "robot base" for c in ax.collections)
    ghosts = [ln for ln in ax.get_lines() if ln.get_alpha() == 0.35]
    assert len(ghosts) == 3  # the arm at three intermediate times, faint
    # the target frame is drawn bolder than the start frame; the star is drawn on top
    widths = sorted({ln.get_linewidth() for ln in ax.get_lines() if ln.get_color() == "tab:red"})
    assert widths[-1] >= 2 * widths[-2]
    star = [c for c in ax.collections if c.get_label() == "target position"][0]
    assert not ax.computed_zorder
    drawn = [*ax.get_lines(), *ax.collections]
    assert star.get_zorder() == max(a.get_zorder() for a in drawn)  # above frames and arrows
    np.testing.assert_allclose(star._offsets3d, np.c_[result.target.position].T.reshape(3, 1))
    # equal scale: the box's sides are proportional to the axis ranges
    spans = np.array([np.ptp(lim) for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())])
    box = np.asarray(ax.get_box_aspect())
    np.testing.assert_allclose(box / box[0], spans / spans[0], rtol=1e-9)
    # one colour, one meaning: the target star, the arrows and the path differ
    colours = {c.get_label(): c for c in ax.collections}
    v = [k for k in colours if k.startswith("target linear")][0]
    w = [k for k in colours if k.startswith("target angular")][0]
    def rgba(c):
        fc = c.get_facecolor()
        return tuple(np.round((fc if len(fc) else c.get_edgecolor())[0], 3))

    used = {rgba(colours[k]) for k in (v, w, "target position")}
    assert len(used) == 3
    path = [ln for ln in ax.get_lines() if ln.get_label() == "end-effector path"][0]
    from matplotlib.colors import to_rgba

    assert tuple(np.round(to_rgba(path.get_color()), 3)) not in used
