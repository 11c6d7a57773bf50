"""compiled.compiler: the compiler found (or a named error), a compile that works and one that
fails with the compiler's own message."""

from __future__ import annotations

import ctypes
import shutil

import pytest

import casadi_interp as ci
from casadi_interp.compiled import build, cache
from casadi_interp.compiled.compiler import compile_shared, compiler, compiler_version
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec


@pytest.fixture
def small_problem(irb120):
    return Problem(irb120, ProblemSpec(2, 2, "paper", 0))


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_compile_shared_builds_a_library_that_loads_and_computes(tmp_path, monkeypatch):
    monkeypatch.delenv("CC", raising=False)
    src = tmp_path / "f.c"
    src.write_text("double twice(double x) { return 2.0 * x; }\n")
    cc = compiler()
    assert compiler_version(cc)  # one line of --version
    seconds = compile_shared(cc, src, tmp_path / "libf.so")
    lib = ctypes.CDLL(str(tmp_path / "libf.so"))
    lib.twice.restype, lib.twice.argtypes = ctypes.c_double, [ctypes.c_double]
    assert lib.twice(1.25) == 2.5 and seconds >= 0


def test_missing_compiler_is_a_codegen_error(small_problem, tmp_path, monkeypatch):
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    with pytest.raises(ci.CodegenError, match="no C compiler.*no-such-cc"):
        build.compiled_library(small_problem, "sqp-gn")


def test_failed_compile_reports_the_compiler_error(small_problem, tmp_path, monkeypatch):
    cc = tmp_path / "badcc"
    cc.write_text('#!/bin/sh\n[ "$1" = --version ] && { echo "badcc 1.0"; exit 0; }\n'
                  'echo "nlp.c:1:1: error: the compiler says no" >&2\nexit 1\n')  # fmt: skip
    cc.chmod(0o755)
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path / "cache"))
    monkeypatch.setenv("CC", str(cc))
    with pytest.raises(ci.CodegenError, match="the compiler says no"):
        build.compiled_library(small_problem, "sqp-gn")
    assert not list((tmp_path / "cache").iterdir())  # the failed build left nothing behind
