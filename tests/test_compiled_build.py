"""compiled.build: building into the cache, rebuilding a corrupt or foreign entry, refusing a
cache folder that is not this user's alone."""

from __future__ import annotations

import json
import logging

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.compiled import build, cache
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec
from casadi_interp.solvers.nlpsol import NlpsolBackend


@pytest.fixture
def small_problem(irb120):
    """The smallest structure (Gauss–Newton SQP on eq. 12 at 2 knots): compiles in ~1 s."""
    return Problem(irb120, ProblemSpec(2, 2, "paper", 0))


@pytest.mark.parametrize("damage", ["library", "manifest"])
def test_corrupt_cache_entry_is_rebuilt(small_problem, tmp_path, monkeypatch, damage):
    """A cache entry whose files do not match their manifest is deleted and rebuilt."""
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    first = build.compiled_library(small_problem, "sqp-gn")
    victim = first if damage == "library" else first.parent / "manifest.json"
    data = bytearray(victim.read_bytes())
    data[len(data) // 2] ^= 0xFF
    victim.write_bytes(bytes(data))
    before = cache.stats["compiles"]
    second = build.compiled_library(small_problem, "sqp-gn")
    assert cache.stats["compiles"] == before + 1 and second != first and second.exists()
    assert build.compiled_library(small_problem, "sqp-gn") == second  # now a hit
    backend = NlpsolBackend(small_problem, "sqp-gn", compiled=True)
    assert backend.library == second
    ref = NlpsolBackend(small_problem, "sqp-gn")
    p = small_problem.parameters(np.zeros((2, 6)), ci.paper_target(), 2.0)
    x0 = 0.1 * np.random.default_rng(0).standard_normal(small_problem.n_x)
    np.testing.assert_allclose(backend.solve(x0, p).x, ref.solve(x0, p).x, atol=1e-9)


def test_unwritable_cache_is_a_codegen_error(small_problem, tmp_path, monkeypatch):
    (tmp_path / "file").write_text("")
    bad = tmp_path / "file" / "cache"
    monkeypatch.setenv(cache.CACHE_ENV, str(bad))
    with pytest.raises(ci.CodegenError, match=f"cache directory '{bad}'"):
        build.compiled_library(small_problem, "sqp-gn")


def test_a_cache_folder_others_can_write_is_refused(small_problem, tmp_path, monkeypatch):
    """Its libraries could be anyone's: nothing is built or loaded there."""
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)
    monkeypatch.setenv(cache.CACHE_ENV, str(shared))
    with pytest.raises(ci.CodegenError, match="writable by others"):
        build.compiled_library(small_problem, "sqp-gn")
    assert list(shared.iterdir()) == []


def test_a_foreign_entry_is_rebuilt_and_the_log_says_so(small_problem, tmp_path, monkeypatch,
                                                         caplog):  # fmt: skip
    """An entry others can write, or whose manifest names a file outside it, is not trusted
    even when every hash matches: it is deleted and compiled again, and the log says so."""
    monkeypatch.setenv(cache.CACHE_ENV, str(tmp_path))
    first = build.compiled_library(small_problem, "sqp-gn")
    entry = first.parent
    entry.chmod(0o777)
    before = cache.stats["compiles"]
    with caplog.at_level(logging.WARNING, logger=cache.__name__):
        second = build.compiled_library(small_problem, "sqp-gn")
    assert cache.stats["compiles"] == before + 1 and second != first
    assert "rebuilding" in caplog.text and "writable by others" in caplog.text
    entry = second.parent
    man = json.loads((entry / "manifest.json").read_text())
    outside = tmp_path / "evil.so"
    outside.write_bytes(second.read_bytes())
    man["library"] = "../evil.so"
    man["files"]["../evil.so"] = man["files"].pop(second.name)
    (entry / "manifest.json").write_text(json.dumps(man))
    assert cache.verified_entry(entry, man["key"]) is None and not entry.exists()
