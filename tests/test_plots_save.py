"""plots.save: the figures as PNG bytes, written atomically into a folder."""

from __future__ import annotations

import pytest

from casadi_interp import plots

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def result(planned_irb120):
    return planned_irb120


def test_save_figures_writes_three_pngs_atomically(result, tmp_path):
    out = tmp_path / "figs"
    written = plots.save_figures(result, out)
    assert [p.name for p in written] == list(plots.FIGURES)
    for p in written:
        assert p.read_bytes()[:8] == PNG
    assert sorted(p.name for p in out.iterdir()) == sorted(plots.FIGURES)  # no temp files left
