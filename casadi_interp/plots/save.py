"""The figures as PNG bytes (and the animation as GIF bytes), or written into a folder; on
Linux the joints figure is drawn in a forked process while this one draws the others."""

from __future__ import annotations

import gc
import io
import logging
import os
import pickle
import selectors
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .._util import atomic_write
from .canvas import load_matplotlib
from .cost import plot_cost
from .joints import plot_joints
from .motion import motion_gif
from .path import plot_path

log = logging.getLogger(__name__)

#: the figures :func:`save_figures` writes, by file name
FIGURES = ("cost.png", "joints.png", "path.png")
_DPI = 110
_PLOTTERS: dict[str, Callable[[Any], Any]] = {"cost.png": plot_cost, "joints.png": plot_joints,
                                              "path.png": plot_path}  # fmt: skip
#: drawn in the forked process: the joints figure (36 axes) takes about as long as the rest
FORKED = ("joints.png",)
#: how long the parent waits for the forked process once its own figures are done [s]
FORK_TIMEOUT = 60.0


def render(result, name: str) -> bytes:
    """One output by file name: a figure as PNG, ``motion.gif`` as GIF."""
    if name == "motion.gif":
        return motion_gif(result)
    buf = io.BytesIO()
    # zlib level 3, not 6: joints.png encodes ~60 ms faster and is ~5 % larger
    _PLOTTERS[name](result).savefig(buf, format="png", dpi=_DPI,
                                    pil_kwargs={"compress_level": 3})  # fmt: skip
    return buf.getvalue()


def figure_bytes(result, animation: bool = True, concurrent: bool = True) -> dict[str, bytes]:
    """The three figures as PNG bytes and (``animation``) motion.gif, by file name (nothing
    written). ``concurrent`` (Linux): the joints figure is drawn in a forked process meanwhile;
    whatever that process does not deliver (fork unavailable, an error, a crash, no answer in
    :data:`FORK_TIMEOUT` s) is drawn here afterwards, so every figure is always returned."""
    names = [*FIGURES, *(["motion.gif"] if animation else [])]
    forked = [n for n in names if n in FORKED] if concurrent else []
    load_matplotlib()  # once, here: the forked process inherits it
    # matplotlib makes ~10⁵ small objects a figure, so the cyclic collector keeps walking the
    # whole heap (~10 % of the time): paused while drawing, the garbage collected afterwards
    paused = gc.isenabled()
    gc.disable()
    try:
        child = _fork(result, forked) if forked else None
        out = {n: render(result, n) for n in names if child is None or n not in forked}
        if child is not None:
            got = _collect(*child)
            missing = [n for n in forked if not isinstance(got.get(n), bytes)]
            if missing:
                log.debug("the forked renderer delivered no %s: drawing it here",
                          ", ".join(missing))  # fmt: skip
            out.update({n: got[n] if n not in missing else render(result, n) for n in forked})
    finally:
        if paused:
            gc.enable()
    return {n: out[n] for n in names}


def may_fork() -> bool:
    """Linux (macOS frameworks are not fork-safe, Windows has no fork), at least two usable
    cores (on one the fork is pure overhead) and one thread alone: a lock another thread holds
    at the fork would stay held in the child forever."""
    if not (sys.platform.startswith("linux") and hasattr(os, "fork")):
        return False
    return len(os.sched_getaffinity(0)) >= 2 and threading.active_count() == 1


def _fork(result, names: list[str]) -> tuple[int, int] | None:
    """(pid, read end of a pipe) of a child drawing ``names``, or None where :func:`may_fork`
    says no or the fork fails."""
    if not may_fork():
        return None
    try:
        r, w = os.pipe()
    except OSError:
        return None
    try:
        with warnings.catch_warnings():  # 3.12+: "multi-threaded, fork() may deadlock"
            warnings.simplefilter("ignore", DeprecationWarning)
            pid = os.fork()
    except OSError as e:
        os.close(r)
        os.close(w)
        log.debug("fork failed (%s): drawing every figure here", e)
        return None
    if pid == 0:  # the child: draw, send, leave without running the parent's exit handlers
        code = 1
        try:
            os.close(r)
            code = child_main(result, names, w)
        finally:
            os._exit(code)
    os.close(w)
    return pid, r


def child_main(result, names: list[str], fd: int) -> int:
    """In the forked process: the outputs ``names`` pickled into ``fd``; the exit code."""
    data = pickle.dumps({n: render(result, n) for n in names}, protocol=pickle.HIGHEST_PROTOCOL)
    with os.fdopen(fd, "wb") as f:
        f.write(data)
    return 0


def _collect(pid: int, fd: int, timeout: float | None = None) -> dict[str, Any]:
    """What the child sent ({} if it failed, crashed or took longer than ``timeout`` [s])."""
    timeout = FORK_TIMEOUT if timeout is None else timeout
    deadline = time.monotonic() + timeout
    chunks: list[bytes] = []
    sel = selectors.DefaultSelector()
    done = False
    try:
        sel.register(fd, selectors.EVENT_READ)
        while not done:
            left = deadline - time.monotonic()
            if left <= 0 or not sel.select(left):
                break
            chunk = os.read(fd, 1 << 20)
            chunks.append(chunk)
            done = not chunk
    finally:
        sel.close()
        os.close(fd)
    if not done:
        log.debug("the forked renderer took over %s s: stopped", timeout)
        try:
            os.kill(pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
    _, status = os.waitpid(pid, 0)
    if not done or not os.WIFEXITED(status) or os.WEXITSTATUS(status) != 0:
        return {}
    try:
        got = pickle.loads(b"".join(chunks))
    except Exception:  # a truncated or garbled message: drawn here instead
        return {}
    return got if isinstance(got, dict) else {}


def save_figures(result, out_dir: str | Path) -> list[Path]:
    """Write cost.png, joints.png and path.png into ``out_dir``, each atomically."""
    out = Path(out_dir)
    written = []
    for name, data in figure_bytes(result, animation=False).items():
        atomic_write(out / name, data)
        written.append(out / name)
    return written
