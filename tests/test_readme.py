"""The README's quick start cannot rot: its two commands are the ones CI and users run."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def quick_start_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```bash\n(.+?)\n```", section)


def test_readme_has_exactly_two_quick_start_commands():
    cmds = quick_start_commands()
    assert len(cmds) == 2
    assert "casadi-interp paper" in cmds[0] and "pytest" in cmds[1]


def test_ci_runs_the_readme_test_command():
    assert quick_start_commands()[1] in (ROOT / ".ci" / "run").read_text()


def test_readme_main_command_runs(tmp_path):
    """Run the main command's program (the package is installed here) into a temp folder."""
    install, run = quick_start_commands()[0].split(" && ")
    assert install.strip() == "pip install ."
    argv = shlex.split(run)
    assert argv[0] == "casadi-interp"
    argv = [sys.executable, "-m", "casadi_interp.cli", *argv[1:]]
    argv[argv.index("--out") + 1] = str(tmp_path / "out")
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    for name in ("result.json", "trajectory.csv", "cost.png", "joints.png", "path.png"):
        assert (tmp_path / "out" / name).stat().st_size > 0, name
