"""collision.draw: the collision model and obstacles drawn on a 3-D axis."""

from __future__ import annotations

import numpy as np

import casadi_interp as ci
from casadi_interp import collision as col
from casadi_interp.collision import Box, Capsule, Plane, Sphere


def test_draw_collision_model_and_obstacles():
    """One artist per capsule (a sphere: a marker); each obstacle type draws (Agg, no show)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from casadi_interp.plots import draw_collision_model

    robot = ci.load_robot("irb120")
    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    arts = draw_collision_model(ax, robot, None, np.zeros(6), color="tab:red")
    assert len(arts) == 6 and arts[4].get_marker() == "o"  # link5: the wrist ball
    np.testing.assert_allclose(np.ravel(arts[0].get_data_3d())[[0, 2, 4, 5]], [0, 0, 0, 0.29])
    obs = [Plane((0, 0, 1)), Sphere((0.3, 0.3, 0.5), 0.1), Box((0.4, 0, 0.1), (0.1, 0.1, 0.1)),
           Capsule((0, 0.5, 0), (0, 0.5, 0.5), 0.05)]  # fmt: skip
    drawn = col.draw_obstacles(ax, obs)
    assert len(drawn) == 1 + 1 + 12 + 3
    plt.close(fig)
