"""The generated C planner in this process: compiled once per structure into the disk cache,
verified by its manifest, loaded with ctypes (``Planner(codegen=True)``'s first attempt).

A structure (robot fingerprint, ProblemSpec, the SQP's options) gives one C text
(:func:`.cplan.planner_sources`: every constant read from the Python options); the cache key is
the SHA-256 of that text, the compiler and its flags. The entry's ``manifest.json`` records the
SHA-256 of every file; the library is loaded only after its hash matches (a mismatch deletes
the entry and rebuilds it), from a cache folder owned by this user and writable by no one else.
Without a C compiler (or when compiling fails) it warns once per process and returns None:
the caller plans in Python."""

from __future__ import annotations

import ctypes
import dataclasses
import hashlib
import json
import logging
import os
import shlex
import shutil
import stat
import subprocess
import tempfile
import threading
import time
import warnings
from collections import OrderedDict
from pathlib import Path

import numpy as np

from .._util import evict_lru
from ..compiled.build import GENERATOR
from ..compiled.cache import cache_dir, cache_location, file_sha256, stats, verified_entry
from ..compiled.compiler import CFLAGS, compiler, compiler_version
from ..errors import CodegenError
from ..nlp.spec import ProblemSpec
from . import cplan_ctypes as cc
from .cplan import classic, describe_task, planner_sources
from .cplan_ctypes import CODES, INFO_FIELDS, CInfo, CTarget, bind, call_p, call_p_trace

log = logging.getLogger(__name__)

#: per source: the planner's loops at -O3 (Table IV ~25 % faster than -O2), CasADi's functions
#: at the NLP's flags (compiler.CFLAGS: -O3 only lengthens their compile); both compiled at once.
#: No -ffast-math, no -march: IEEE order kept, so the controls are a standalone -O2 build's,
#: bit for bit
SOURCE_FLAGS = {"casadi_interp_plan.c": ("-std=c99", "-O3"),
                "casadi_interp_plan_fns.c": ("-std=c99", *CFLAGS)}  # fmt: skip
PLAN_CFLAGS = tuple(f for flags in SOURCE_FLAGS.values() for f in flags)  # for the key
#: loaded planners this process keeps (per structure; None: no compiler), least recently used
#: evicted beyond it. Evicting drops this cache's reference only: the library is never
#: dlclose'd (ctypes does not, and a planner handed out before, or a function bound from it,
#: may still run), so what is freed is the Python object and its per-thread work buffers once
#: no one else holds it; asking for the structure again verifies and loads it again (dlopen
#: hands back the mapping it still has).
MAX_LOADED = 32
_LOCK = threading.Lock()  # guards _LOADED (and serialises the builds)
_LOADED: OrderedDict[tuple, CompiledPlanner | None] = OrderedDict()
_WARNED: list[str] = []  # the one warning of this process


def supported(spec: ProblemSpec) -> bool:
    """Whether the C planner plans ``spec``: formulation "reach", smoothness "jerk", order ≥ 3,
    any task the dense SQP plans (partial goals, joint goals, via-points, smooth end,
    workspace distances, path constraints)."""
    return spec.formulation == "reach" and spec.smoothness == "jerk" and spec.order >= 3


def _structure(spec: ProblemSpec) -> ProblemSpec:
    """The cache key's spec: a classic TaskSpec is the paper's goal (task None)."""
    if spec.task is None:
        return spec
    return dataclasses.replace(spec, task=None) if classic(spec) else spec


def compiled_planner(robot, spec: ProblemSpec) -> CompiledPlanner | None:
    """The compiled C planner of ``robot`` and ``spec`` (built once per structure on disk,
    loaded once while among the :data:`MAX_LOADED` most recently used), or None when there is
    no working C compiler (warned once)."""
    spec = _structure(spec)
    key = (robot.fingerprint, spec)
    with _LOCK:
        if key in _LOADED:
            _LOADED.move_to_end(key)
            return _LOADED[key]
        try:
            planner: CompiledPlanner | None = CompiledPlanner(library(robot, spec), robot, spec)
        except CodegenError as e:
            unavailable(e)
            planner = None
        _LOADED[key] = planner
        evict_lru(_LOADED, MAX_LOADED)
        return planner


def forget() -> None:
    """Drop this process's loaded planners and its no-compiler note (tests)."""
    with _LOCK:
        _LOADED.clear()
        _WARNED.clear()


def compiler_failed(error: CodegenError) -> bool:
    """Whether ``error`` says the C compiler is missing or failed (codegen.build's messages),
    rather than that the request itself has no compiled form."""
    return str(error).startswith(("no C compiler", "C compiler", "compiling"))


def unavailable(error: CodegenError) -> None:
    """Say once per process that ``codegen=True`` plans in Python: no C compiler works."""
    if not _WARNED:
        message = f"codegen=True: compiled C is not available ({error}); planning in Python"
        _WARNED.append(message)
        warnings.warn(message, RuntimeWarning, stacklevel=3)
        log.warning("%s", message)


def _private(path: Path) -> None:
    """Refuse a folder another user owns or can write: its libraries could be anyone's."""
    st = path.stat()
    if st.st_uid != os.getuid() or st.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
        raise CodegenError(f"cache folder {str(path)!r} is writable by others or not owned by"
                           f" this user (mode {stat.filemode(st.st_mode)}); the C planner is"
                           " loaded only from a private folder: chmod 700 it or set"
                           " CASADI_INTERP_CACHE")  # fmt: skip


def library(robot, spec: ProblemSpec) -> Path:
    """The verified shared library of the C planner for ``robot`` and ``spec``: from the cache,
    or generated and compiled into it (atomically)."""
    cc = compiler()
    cc_version = compiler_version(cc)
    loc = cache_location()
    if not loc.exists():
        try:
            loc.mkdir(mode=0o700, parents=True, exist_ok=True)
        except OSError as e:
            raise CodegenError(f"cannot create the cache folder {str(loc)!r} ({e})") from e
    root = cache_dir()
    _private(root)
    texts = planner_sources(robot, spec)
    fields = {"generator": GENERATOR, "kind": "c-planner", "cc_version": cc_version,
              "cflags": list(PLAN_CFLAGS),
              "sources": {n: hashlib.sha256(t.encode()).hexdigest()
                          for n, t in sorted(texts.items())}}  # fmt: skip
    key = hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()
    entry = root / key
    lib = verified_entry(entry, key)  # hash of every file against the manifest; bad: deleted
    if lib is not None:
        _private(entry)
        stats["hits"] += 1
        return lib
    what = (f"the C planner for robot {robot.name!r} (order {spec.order}, {spec.intervals}"
            f" intervals, {spec.constraint_points} constraint points; {describe_task(spec)})")
    log.info("compiling %s: once per structure, into %s", what, root)
    try:
        tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=root))  # mode 0o700
    except OSError as e:
        raise CodegenError(f"cache directory {str(root)!r} is not writable ({e.strerror})") from e
    try:
        for name, text in texts.items():
            (tmp / name).write_text(text)
        so = tmp / f"libplan-{tmp.name[7:]}.so"  # unique: a rebuilt entry is a new file
        t0 = time.perf_counter()
        objs = [f"{Path(src).stem}.o" for src in SOURCE_FLAGS]
        _run(cc, [[*cc, *flags, "-fPIC", "-c", src, "-o", obj]
                  for (src, flags), obj in zip(SOURCE_FLAGS.items(), objs)], tmp)  # fmt: skip
        _run(cc, [[*cc, "-shared", *objs, "-o", so.name, "-lm"]], tmp)
        for obj in objs:
            (tmp / obj).unlink()
        seconds = time.perf_counter() - t0
        files = {f.name: {"size": f.stat().st_size, "sha256": file_sha256(f)}
                 for f in sorted(tmp.iterdir())}  # fmt: skip
        manifest = {"key": key, "library": so.name, "files": files, "what": what,
                    "solver": "c", "robot": robot.name, "fingerprint": robot.fingerprint,
                    "spec": dataclasses.asdict(spec), "cc": cc_version,
                    "cflags": list(PLAN_CFLAGS), "compile_time": seconds,
                    "created": time.strftime("%Y-%m-%d %H:%M:%S")}  # fmt: skip
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=1, default=_json))
        stats["compiles"] += 1
        stats["compile_time"] += seconds
        log.info("compiled %s in %.1f s", so.name, seconds)
        try:
            os.rename(tmp, entry)  # atomic; fails if another process got there first
        except OSError:
            lib = verified_entry(entry, key)
            if lib is not None:
                return lib
            os.rename(tmp, entry)
        lib = verified_entry(entry, key)
        if lib is None:  # pragma: no cover - just written
            raise CodegenError(f"cache entry {str(entry)!r} does not match its manifest")
        return lib
    except OSError as e:
        raise CodegenError(f"cache directory {str(root)!r}: cannot write ({e})") from e
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _json(value):
    """A task's numbers (arrays) and other objects in the manifest: lists, else their repr."""
    return value.tolist() if hasattr(value, "tolist") else repr(value)


def _run(cc: list[str], cmds: list[list[str]], cwd: Path) -> None:
    """Run the compiler commands at once (one per source: the two cores both work)."""
    try:
        procs = [subprocess.Popen(c, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True) for c in cmds]  # fmt: skip
        outs = [p.communicate(timeout=900) for p in procs]
    except (OSError, subprocess.TimeoutExpired) as e:
        raise CodegenError(f"C compiler {cc[0]!r} failed to run: {e}") from e
    for c, p, (_, err) in zip(cmds, procs, outs):
        if p.returncode != 0:
            tail = "\n".join(err.strip().splitlines()[-15:])[-2000:]
            raise CodegenError(f"compiling the C planner failed ({shlex.join(c)}):\n{tail}")


class CompiledPlanner:
    """``ci_plan`` of a verified library through ctypes; one work buffer per thread (ctypes
    releases the GIL during the call, so threads plan in parallel)."""

    def __init__(self, path: Path, robot, spec: ProblemSpec):
        self.path, self.m, self.n, self.k = Path(path), robot.dof, spec.order, spec.intervals
        try:
            self.lib = ctypes.CDLL(str(self.path))
        except OSError as e:
            raise CodegenError(f"cannot load the C planner {str(path)!r}: {e}") from e
        bind(self.lib)
        self._words = self.lib.ci_plan_work_size() // 8 + 1
        self._local = threading.local()

    def _work(self):
        if getattr(self._local, "work", None) is None:
            self._local.work = (ctypes.c_double * self._words)()
        return self._local.work

    def plan(self, target, start, duration: float) -> tuple[int, np.ndarray, dict]:
        """(return code (:data:`.cplan_ctypes.CODES`), controls (k, m), info) for a full Target (a
        planner of the classic task: ``ci_plan``; any task: :meth:`plan_p`)."""
        if not hasattr(self.lib, "ci_plan"):
            raise CodegenError("this C planner's task is not the full pose: it has ci_plan_p"
                               " only; call plan_p(Problem.parameters(...))")  # fmt: skip
        t = CTarget()
        t.position[:] = [float(v) for v in target.position]
        t.rotation[:] = [float(v) for v in np.asarray(target.orientation, float).ravel()]
        t.linear_velocity[:] = [float(v) for v in target.linear_velocity]
        t.angular_velocity[:] = [float(v) for v in target.angular_velocity]
        X0 = np.ascontiguousarray(start, float)
        if X0.shape != (self.n, self.m):
            raise CodegenError(f"start: shape {X0.shape}, the C planner needs ({self.n},"
                               f" {self.m})")  # fmt: skip
        U = np.zeros((self.k, self.m))
        info = CInfo()
        code = self.lib.ci_plan(ctypes.byref(t), X0.ctypes.data, float(duration), U.ctypes.data,
                                ctypes.byref(info), ctypes.addressof(self._work()))  # fmt: skip
        return code, U, {n: getattr(info, n) for n, _ in INFO_FIELDS}

    def plan_p(self, p: np.ndarray, dense_check: bool = True) -> tuple[int, np.ndarray, dict]:
        """(return code, controls (k, m), info) of ``ci_plan_p`` for the NLP's parameters p
        (:meth:`casadi_interp.nlp.problem.Problem.parameters`), any task of the structure;
        ``dense_check=False``: the C skips its dense check (the caller runs verify.check)."""
        return call_p(self.lib, p, self.k, self.m, ctypes.addressof(self._work()), dense_check)

    def stage1_p(self, p: np.ndarray) -> tuple[int, np.ndarray, np.ndarray, dict]:
        """:meth:`plan_p`'s stage 1 alone: (code, end state (n, m), controls (k, m), info)."""
        return cc.call_stage1(self.lib, p, self.n, self.k, self.m, ctypes.addressof(self._work()))

    def plan_p_from_end(self, p, end, dense_check: bool = True) -> tuple[int, np.ndarray, dict]:
        """:meth:`plan_p` with the reach steered to ``end`` (n, m), not to stage 1's end."""
        return cc.call_from_end(self.lib, p, end, self.k, self.m, ctypes.addressof(self._work()),
                                dense_check)  # fmt: skip

    def check_p(self, p: np.ndarray, controls: np.ndarray) -> tuple[int, dict]:
        """(return code, info) of ``ci_plan_check_p``: the C's dense check of ``controls``
        (k, m) for the NLP's parameters p (limits on the dense grid by its own Newton–Euler,
        the goals; not the path constraints)."""
        return cc.call_check_p(self.lib, p, controls, ctypes.addressof(self._work()))

    def torques(self, q, qd, qdd) -> np.ndarray:  # the dense check's own inverse dynamics
        return cc.call_torques(self.lib, q, qd, qdd)

    def plan_p_trace(self, p: np.ndarray, capacity: int = 1000):
        """:meth:`plan_p` with both stages' iterate trace: :func:`.cplan_ctypes.call_p_trace`."""
        return call_p_trace(self.lib, p, self.k, self.m, ctypes.addressof(self._work()),
                            capacity)  # fmt: skip


#: ci_plan's codes as the SQP's report statuses
STATUS = {0: "converged", 1: "bad_input", 2: "max_iter", 3: "qp_failed", 4: "line_search_failed",
          5: "stage1_stalled", 6: "target_missed", 7: "limits_between_samples"}  # fmt: skip


def describe(code: int, info: dict) -> str:
    """One line on a ci_plan outcome."""
    return (f"C planner: {CODES.get(code, 'unknown')} ({info['iterations']} SQP iterations,"
            f" {info['stage1_iterations']} in stage 1 over {info['stage1_trials']} guesses,"
            f" stage-1 loss {info['stage1_loss']:.2e})")  # fmt: skip
