"""Compiling an NLP's (or any) CasADi functions to a shared library once per structure: the
cache key (generator, robot, spec, solver, CasADi, compiler, flags, the graph) and the atomic
build into a verified cache entry (:mod:`.cache`, :mod:`.compiler`)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import logging
import os
import shutil
import tempfile
import time
from pathlib import Path

import casadi as ca

from ..errors import CodegenError
from ..nlp.problem import Problem
from .cache import cache_dir, file_sha256, stats, verified_entry
from .compiler import CFLAGS, compile_shared, compiler, compiler_version
from .lift import nlp_functions, write_c

log = logging.getLogger(__name__)
# casadi sets __version__ at import (CasadiMeta.version() or its git describe); its stubs omit it
_CASADI_VERSION: str = ca.__version__  # type: ignore[attr-defined]

GENERATOR = "casadi-interp-codegen/1"  # bump when the generated C changes meaning
NLPSOL_SOLVERS = ("ipopt", "ipopt-lbfgs", "sqp-gn")  # those that run on casadi.nlpsol


def _key(problem: Problem, solver: str, cc_version: str) -> str:
    x, p, f, g = (problem.nlp[k] for k in "xpfg")
    X, P = ca.MX.sym("x", x.sparsity()), ca.MX.sym("p", p.sparsity())  # Opti numbers its symbols
    graph = ca.Function("nlp", [X, P], ca.graph_substitute([f, g], [x, p], [X, P])).serialize()
    fields = {
        "generator": GENERATOR, "robot": problem.robot.fingerprint,
        "spec": dataclasses.asdict(problem.spec), "solver": solver, "casadi": _CASADI_VERSION,
        "cc_version": cc_version, "cflags": list(CFLAGS),  # which compiler, not where
        "nlp": hashlib.sha256(graph.encode()).hexdigest(),  # a changed formulation rebuilds
    }  # fmt: skip
    return hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()


def compiled_library(problem: Problem, solver: str = "ipopt") -> Path:
    """The shared library of ``problem``'s NLP for ``solver``, compiled once per structure
    (cache: ``$CASADI_INTERP_CACHE`` or ``~/.cache/casadi_interp``) and verified on every use."""
    if solver not in NLPSOL_SOLVERS:
        raise CodegenError(f"codegen: solver {solver!r} has no compiled form; valid:"
                           f" {list(NLPSOL_SOLVERS)}")  # fmt: skip
    cc = compiler()
    key = _key(problem, solver, compiler_version(cc))
    about = {"solver": solver, "spec": dataclasses.asdict(problem.spec),
             "robot": problem.robot.name}  # fmt: skip
    return _cached_build(key, lambda: list(nlp_functions(problem, solver).values()), about,
                         f"the {solver} NLP ({problem.spec})")  # fmt: skip


def compiled_functions(functions: list[ca.Function], what: str, about: dict) -> Path:
    """A shared library of ``functions`` (generated C, compiled once, cached by a hash of
    their serialised graphs, the compiler and the flags); load each with ``ca.external``."""
    cc = compiler()
    fields = {"generator": GENERATOR, "casadi": _CASADI_VERSION,
              "cc_version": compiler_version(cc),
              "cflags": list(CFLAGS),
              "functions": [hashlib.sha256(f.serialize().encode()).hexdigest()
                            for f in functions]}  # fmt: skip
    key = hashlib.sha256(json.dumps(fields, sort_keys=True).encode()).hexdigest()
    return _cached_build(key, lambda: functions, about, what)


def _cached_build(key: str, functions, about: dict, what: str) -> Path:
    """The verified cache entry ``key``, or compile ``functions()`` into it (atomically: a
    half-built entry is never visible; two processes building at once keep one)."""
    cc = compiler()
    cc_version = compiler_version(cc)
    root = cache_dir()
    entry = root / key
    lib = verified_entry(entry, key)
    if lib is not None:
        stats["hits"] += 1
        return lib
    try:
        tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=root))
    except OSError as e:
        raise CodegenError(f"cache directory {str(root)!r} is not writable ({e.strerror})") from e
    try:
        log.info("compiling %s to C: once per structure", what)
        (src,) = write_c(functions(), tmp, "nlp")
        library = tmp / f"libnlp-{tmp.name[7:]}.so"  # unique: a rebuilt entry is a new file
        seconds = compile_shared(cc, src, library)
        files = {f.name: {"size": f.stat().st_size, "sha256": file_sha256(f)}
                 for f in (src, library)}  # fmt: skip
        manifest = {
            "key": key,
            "library": library.name,
            "files": files,
            **about,
            "what": what,
            "casadi": _CASADI_VERSION,
            "cc": cc_version,
            "cflags": list(CFLAGS),
            "compile_time": seconds,
            "created": time.strftime("%Y-%m-%d %H:%M:%S"),
        }
        (tmp / "manifest.json").write_text(json.dumps(manifest, indent=1))
        stats["compiles"] += 1
        stats["compile_time"] += seconds
        log.info("compiled %s in %.1f s", library.name, seconds)
        try:
            os.rename(tmp, entry)  # atomic; fails if another process got there first
        except OSError:
            lib = verified_entry(entry, key)
            if lib is not None:  # theirs is as good as ours
                return lib
            os.rename(tmp, entry)
        return entry / library.name
    except OSError as e:
        raise CodegenError(f"cache directory {str(root)!r}: cannot write ({e})") from e
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
