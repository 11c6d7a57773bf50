"""cli.parser: one-line usage errors (exit 2), exponent-form negative numbers, version and help."""

from __future__ import annotations

import casadi_interp as ci
from casadi_interp import cli

from .test_cli import ROOT, assert_one_line_error, run


def test_unknown_subcommand_and_flag_exit_2():
    rc, _, err = run(["fly"])
    assert_one_line_error(rc, err, "fly", code=2)
    rc, _, err = run(["plan", "--warp", "9"])
    assert_one_line_error(rc, err, "--warp", code=2)
    rc, _, err = run([])
    assert_one_line_error(rc, err, "COMMAND", code=2)


def test_negative_numbers_in_exponent_form_are_values():
    args = cli.build_parser().parse_args(["plan", "--position", "-1e-3", "2.5E+2", "-.5"])
    assert args.position == [-1e-3, 250.0, -0.5]


def test_version_and_help():
    rc, stdout, _ = run(["--version"])
    assert rc == 0 and stdout.strip() == f"casadi-interp {ci.__version__}"
    rc, stdout, _ = run(["plan", "--help"])
    assert rc == 0
    for unit in ("[m]", "[m/s]", "[rad, or deg with --deg]", "[s]", "[Hz]"):
        assert unit in stdout, unit


def test_help_texts_point_to_docs_api_md():
    rc, stdout, _ = run(["plan", "--help"])
    assert "docs/api.md" in " ".join(stdout.split())
    assert (ROOT / "docs" / "api.md").is_file()
