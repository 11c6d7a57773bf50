"""The command line's terminal output: the overwritten status line, attempt progress, log lines."""

from __future__ import annotations

import logging
import sys
import threading
import time
import warnings

from .parser import PROG


class Status:
    """One overwritten status line on stderr, only when stderr is a terminal."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.on = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()

    def __call__(self, msg: str) -> None:
        if self.on:
            self.stream.write(f"\r\033[K{PROG}: {msg}")
            self.stream.flush()

    def clear(self) -> None:
        if self.on:
            self.stream.write("\r\033[K")
            self.stream.flush()


class _LineFormatter(logging.Formatter):
    def format(self, record):
        return f"{PROG}: {record.levelname.lower()}: {' '.join(record.getMessage().split())}"


class Progress(logging.Handler):
    """Which planner attempt runs: on a terminal at once, on the status line; otherwise as an
    info line on ``stream``, only once the plan has taken ``delay`` [s]."""

    def __init__(self, status: Status, delay: float = 1.0, stream=None):
        super().__init__(logging.INFO)
        self.status, self.delay, self.stream = status, delay, stream or sys.stderr
        self.t0 = time.perf_counter()
        self.pending: str | None = None
        self._mutex = threading.Lock()  # not ``lock``: Handler.handle holds that one
        self.timer = threading.Timer(delay, self._late)
        self.timer.daemon = True

    def __enter__(self):
        self.logger = logging.getLogger("casadi_interp.planning.planner")
        self._old_level = self.logger.level
        self.logger.addHandler(self)
        self.logger.setLevel(min(self._old_level or logging.WARNING, logging.INFO))
        self.timer.start()
        return self

    def __exit__(self, *exc):
        self.timer.cancel()
        self.timer.join()  # gone before the figures: their renderer forks a one-thread process
        self.logger.removeHandler(self)
        self.logger.setLevel(self._old_level)

    def _line(self, msg: str) -> None:
        self.stream.write(f"{PROG}: info: {msg} ({time.perf_counter() - self.t0:.1f} s)\n")
        self.stream.flush()

    def _late(self) -> None:
        with self._mutex:
            if self.pending is not None:
                self._line(self.pending)
            self.pending = None

    def emit(self, record: logging.LogRecord) -> None:
        msg = record.getMessage()
        if not msg.startswith("attempt "):
            return
        if self.status.on:
            self.status(msg.replace(": starting", " …"))
            return
        with self._mutex:
            if time.perf_counter() - self.t0 >= self.delay:
                self._line(msg)
            else:
                self.pending = msg


def log_to_stderr(verbose: bool):
    """Library log records, and warnings (e.g. UnitsWarning), on stderr, one line each;
    returns an undo function."""
    h = logging.StreamHandler(sys.stderr)
    h.setLevel(logging.DEBUG if verbose else logging.WARNING)
    h.setFormatter(logging.Formatter("%(name)s: %(levelname)s: %(message)s") if verbose
                   else _LineFormatter())  # fmt: skip
    lg = logging.getLogger("casadi_interp")
    level = lg.level
    lg.addHandler(h)
    lg.setLevel(logging.DEBUG if verbose else logging.WARNING)
    shown = warnings.showwarning

    def one_line(message, category, filename, lineno, file=None, line=None):
        sys.stderr.write(f"{PROG}: warning: {' '.join(str(message).split())}\n")

    warnings.showwarning = one_line

    def undo():
        lg.removeHandler(h)
        lg.setLevel(level)
        warnings.showwarning = shown

    return undo
