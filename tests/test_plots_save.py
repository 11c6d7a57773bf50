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


def _decoded(data: bytes):
    import io

    import numpy as np
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


@pytest.fixture
def forking(monkeypatch):
    """Fork even in a test worker (pytest-xdist runs threads beside the tests)."""
    import os

    from casadi_interp.plots import save

    forks = []
    real = os.fork

    def fork():
        forks.append(1)
        return real()

    monkeypatch.setattr(save, "may_fork", lambda: True)
    monkeypatch.setattr(save.os, "fork", fork)
    return forks


def test_concurrent_figures_equal_the_serial_ones_and_are_not_blank(result, forking):
    """The forked renderer's joints.png is the serial one, pixel for pixel; every output is
    there, decodes, and is not one flat colour."""
    import numpy as np

    serial = plots.figure_bytes(result, concurrent=False)
    assert forking == []
    both = plots.figure_bytes(result, concurrent=True)
    assert forking == [1]  # the forked path ran (it falls back silently)
    assert list(both) == [*plots.FIGURES, "motion.gif"] == list(serial)
    for name in both:
        img = _decoded(both[name])
        np.testing.assert_array_equal(img, _decoded(serial[name]))
        assert img.std() > 10, name


@pytest.mark.parametrize("failure", ["raises", "crashes", "garbage", "no_fork"])
def test_a_failing_forked_renderer_falls_back_to_drawing_here(result, tmp_path, monkeypatch,
                                                               forking, failure):  # fmt: skip
    """Whatever goes wrong in the forked process (an exception, a hard exit, a garbled
    message) or with fork itself, every figure is still drawn and written."""
    import os

    from casadi_interp.plots import save

    def child(res, names, fd):
        if failure == "raises":
            raise RuntimeError("renderer broke")
        if failure == "crashes":
            os._exit(3)
        os.write(fd, b"not a pickle")
        return 0

    def no_fork():
        raise OSError("fork refused")

    monkeypatch.setattr(save, "child_main", child)
    if failure == "no_fork":
        monkeypatch.setattr(save.os, "fork", no_fork)
    drawn = []
    real = save.render
    monkeypatch.setattr(save, "render", lambda res, name: drawn.append(name) or real(res, name))
    written = plots.save_figures(result, tmp_path)
    assert [p.name for p in written] == list(plots.FIGURES)
    for p in written:
        assert p.read_bytes()[:8] == PNG
    assert sorted(drawn) == sorted(plots.FIGURES)  # the forked share drawn here after all


def test_a_forked_renderer_that_hangs_is_stopped(result, monkeypatch, forking):
    """No answer within the timeout: the child is killed, the figure drawn here."""
    import time

    from casadi_interp.plots import save

    monkeypatch.setattr(save, "child_main", lambda res, names, fd: time.sleep(60) or 0)
    monkeypatch.setattr(save, "FORK_TIMEOUT", 0.5)
    out = plots.figure_bytes(result, animation=False)
    assert forking == [1]
    assert all(out[n][:8] == PNG for n in plots.FIGURES)


def test_no_fork_beside_other_threads(result, monkeypatch):
    """A process running other threads is never forked (a held lock would hang the child)."""
    import threading

    from casadi_interp.plots import save

    def fork():
        raise AssertionError("forked beside another thread")

    monkeypatch.setattr(save.os, "fork", fork)
    stop = threading.Event()
    other = threading.Thread(target=stop.wait)
    other.start()
    try:
        assert not save.may_fork()
        out = plots.figure_bytes(result, animation=False)
    finally:
        stop.set()
        other.join()
    assert all(out[n][:8] == PNG for n in plots.FIGURES)


def test_the_collector_is_paused_only_while_drawing(result, monkeypatch):
    """figure_bytes leaves the cyclic garbage collector as it found it, even on an error."""
    import gc

    from casadi_interp.plots import save

    assert gc.isenabled()
    plots.figure_bytes(result, animation=False, concurrent=False)
    assert gc.isenabled()
    gc.disable()
    try:
        plots.figure_bytes(result, animation=False, concurrent=False)
        assert not gc.isenabled()
    finally:
        gc.enable()

    def broken(res, name):
        assert not gc.isenabled()
        raise RuntimeError("drawing failed")

    monkeypatch.setattr(save, "render", broken)
    with pytest.raises(RuntimeError, match="drawing failed"):
        plots.figure_bytes(result, concurrent=False)
    assert gc.isenabled()


def test_no_fork_on_a_single_core(monkeypatch):
    """One usable core: the figures are drawn serially (a fork would only add work)."""
    from casadi_interp.plots import save

    monkeypatch.setattr(save.os, "sched_getaffinity", lambda pid: {0})
    assert not save.may_fork()
    monkeypatch.setattr(save.os, "sched_getaffinity", lambda pid: {0, 1})
    linux = save.sys.platform.startswith("linux")
    assert save.may_fork() == (linux and save.threading.active_count() == 1)
