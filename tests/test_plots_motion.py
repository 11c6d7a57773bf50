"""plots.motion: the animation of the arm as a small real-time GIF."""

from __future__ import annotations

import io

import pytest

from casadi_interp import plots


@pytest.fixture(scope="module")
def result(planned_irb120):
    return planned_irb120


def test_motion_gif_has_frames_and_is_small(result):
    from PIL import Image

    data = plots.motion_gif(result)
    assert data[:6] == b"GIF89a" and len(data) < 2_000_000
    im = Image.open(io.BytesIO(data))
    assert im.n_frames > 1
    assert im.n_frames == 30  # 15 frames per second over T = 2 s: plays in real time
