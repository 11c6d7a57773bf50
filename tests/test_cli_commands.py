"""cli.commands: the robots, inspect and cache subcommands, and the progress line."""

from __future__ import annotations

import io

import casadi_interp as ci
from casadi_interp import cli

from .test_cli import assert_one_line_error, run


def test_robots_lists_the_builtins():
    rc, stdout, _ = run(["robots"])
    assert rc == 0
    assert stdout.split()[0] == "irb120" and "6 joints" in stdout
    lines = {ln.split("\t")[0]: ln for ln in stdout.splitlines()}
    assert set(lines) == set(ci.list_robots()) >= {"irb120", "panda", "ur5"}
    assert "7 joints" in lines["panda"] and "panda.toml" in lines["panda"]
    assert "Gaz et al. 2019" in lines["panda"]
    assert "ur5.urdf base_link -> tool0" in lines["ur5"]
    assert "licence: LICENSE-example-robot-data" in lines["ur5"]


def test_inspect_irb120():
    rc, stdout, err = run(["inspect", "irb120"])
    assert rc == 0 and err == ""
    assert "DH table (standard convention" in stdout
    assert "alpha [deg]" in stdout and "q range [deg]" in stdout and "tau_max [N m]" in stdout
    assert "[-165, 165]" in stdout and "[-70, 110]" in stdout  # Table II, errata item 2
    assert "link 'link3'" in stdout and "triangle inequality" in stdout
    assert "mass [kg]" in stdout


def test_progress_names_the_attempt_after_a_second():
    import logging

    pipe = io.StringIO()
    planner = logging.getLogger("casadi_interp.planner")
    with cli.commands.Progress(cli.commands.Status(pipe), delay=0.2, stream=pipe):
        planner.info("attempt %s: starting", "reach/paper-seeded")
        assert pipe.getvalue() == ""  # a fast plan says nothing
        import time

        time.sleep(0.4)
        planner.info("attempt %s: starting", "reach/dense")
    lines = pipe.getvalue().splitlines()
    assert [ln.split(" (")[0] for ln in lines] == [
        "casadi-interp: info: attempt reach/paper-seeded: starting",
        "casadi-interp: info: attempt reach/dense: starting"]

    class Tty(io.StringIO):
        def isatty(self):
            return True

    tty = Tty()
    with cli.commands.Progress(cli.commands.Status(tty), delay=5.0, stream=tty):
        planner.info("attempt %s: starting", "reach/ik-seeded")
    assert "attempt reach/ik-seeded …" in tty.getvalue()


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
