"""The C compiler: which one ($CC, else gcc or cc), its version (part of every cache key), the
flags, and compiling one source to a shared library."""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import time
from pathlib import Path

from ..errors import CodegenError

# -fno-thread-jumps: gcc's jump threading over CasADi's per-output null checks is what makes
# -O1 slow on this code (measured: 20 s -> 10 s for the dense structure, same run time);
# -O2 costs 2.5x the compile time for function evaluations within 5 % of -O1.
CFLAGS = ("-O1", "-fno-thread-jumps")
_CC_VERSION: dict = {}


def compiler() -> list[str]:
    raw = os.environ.get("CC", "").strip()
    cmd = shlex.split(raw) if raw else ["gcc"]
    exe = shutil.which(cmd[0]) if cmd else None
    if exe is None and not raw:
        cmd, exe = ["cc"], shutil.which("cc")
    if exe is None:
        where = f"$CC = {raw!r} was not found" if raw else "neither 'gcc' nor 'cc' is on PATH"
        raise CodegenError(f"no C compiler: {where}; install gcc or set CC to a C compiler")
    return [exe, *cmd[1:]]


def compiler_version(cc: list[str]) -> str:
    key = tuple(cc)
    if key not in _CC_VERSION:
        try:
            r = subprocess.run([*cc, "--version"], capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.TimeoutExpired) as e:
            raise CodegenError(f"C compiler {cc[0]!r} cannot run: {e}") from e
        if r.returncode != 0:
            raise CodegenError(f"C compiler {cc[0]!r} --version failed: {r.stderr.strip()[-500:]}")
        _CC_VERSION[key] = (r.stdout.strip().splitlines() or [""])[0]
    return _CC_VERSION[key]


def compile_shared(cc: list[str], source: Path, library: Path) -> float:
    """Compile ``source`` to the shared library ``library`` (same folder) with :data:`CFLAGS`;
    the seconds it took."""
    cmd = [*cc, "-fPIC", "-shared", *CFLAGS, source.name, "-o", library.name, "-lm"]
    t0 = time.perf_counter()
    try:
        r = subprocess.run(cmd, cwd=source.parent, capture_output=True, text=True, timeout=900)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise CodegenError(f"C compiler {cc[0]!r} failed to run on {source}: {e}") from e
    if r.returncode != 0:
        tail = "\n".join(r.stderr.strip().splitlines()[-15:])[-2000:]
        raise CodegenError(f"compiling {source.name} failed ({shlex.join(cmd)}):\n{tail}")
    return time.perf_counter() - t0
