"""cli.cmd_codegen: the ``codegen`` command (C of a planned problem) and the ``cache`` command."""

from __future__ import annotations

import sys
import types

import casadi_interp as ci
from casadi_interp.cli.cmd_codegen import _bytes

from .test_cli import assert_one_line_error, easy_problem, run


def test_codegen_without_the_module_is_a_one_line_error(tmp_path, monkeypatch):
    monkeypatch.delattr(ci, "codegen", raising=False)
    monkeypatch.setitem(sys.modules, "casadi_interp.codegen", None)  # import fails
    rc, _, err = run(["codegen", easy_problem(tmp_path), "--out", tmp_path / "c"])
    assert_one_line_error(rc, err, "code generation is not available")
    assert not (tmp_path / "c").exists()


def test_codegen_hands_the_planned_result_to_generate(tmp_path, monkeypatch):
    calls = []
    stub = types.ModuleType("casadi_interp.codegen")
    stub.generate = lambda result, out, planner=False: calls.append((result, out))
    monkeypatch.setitem(sys.modules, "casadi_interp.codegen", stub)
    monkeypatch.setattr(ci, "codegen", stub, raising=False)
    rc, stdout, err = run(["codegen", easy_problem(tmp_path), "--out", tmp_path / "c"])
    assert rc == 0, err
    (res, out), = calls  # fmt: skip
    assert isinstance(res, ci.PlanResult) and res.success and str(out) == str(tmp_path / "c")


def test_cache_info_and_clear_touch_only_its_entries(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    monkeypatch.setenv("CASADI_INTERP_CACHE", str(cache))
    rc, out, err = run(["cache", "info"])
    assert rc == 0 and f"location: {cache}" in out and "entries: 0" in out
    for key in ("a" * 64, "0123456789abcdef" * 4):
        (cache / key).mkdir(parents=True)
        (cache / key / "libnlp.so").write_bytes(b"x" * 1500)
    (cache / "mine").mkdir()
    (cache / "notes.txt").write_text("not the cache's")
    rc, out, _ = run(["cache", "info"])
    assert rc == 0 and "entries: 2" in out and "size: 3.0 kB" in out
    rc, out, _ = run(["cache", "clear"])
    assert rc == 0 and "removed 2 cache entries" in out
    assert sorted(p.name for p in cache.iterdir()) == ["mine", "notes.txt"]


def test_cache_clear_unwritable_is_one_line(tmp_path, monkeypatch):
    import shutil

    cache = tmp_path / "cache"
    (cache / ("b" * 64)).mkdir(parents=True)
    monkeypatch.setenv("CASADI_INTERP_CACHE", str(cache))

    def refuse(path, *a, **k):  # as a read-only folder does (root ignores chmod)
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(shutil, "rmtree", refuse)
    rc, _, err = run(["cache", "clear"])
    assert_one_line_error(rc, err, str(cache / ("b" * 64)), "Permission denied")
    (tmp_path / "file").write_text("x")
    monkeypatch.setenv("CASADI_INTERP_CACHE", str(tmp_path / "file"))
    rc, _, err = run(["cache", "info"])
    assert_one_line_error(rc, err, "not a folder", "CASADI_INTERP_CACHE")


def test_cache_sizes_in_decimal_units():
    assert [_bytes(n) for n in (0, 999, 1000, 1500, 2.5e6, 7.25e9, 3e12)] == [
        "0 B", "999 B", "1.0 kB", "1.5 kB", "2.5 MB", "7.2 GB", "3000.0 GB"]  # fmt: skip
