"""Benchmark of the README's main job, ``casadi-interp paper --out DIR``: its wall time (a fresh
process each run, against ``--no-figures`` and a bare ``import casadi_interp`` in the same
run), and in process each output's rendering and all of them, serial against concurrent.

    python benchmarks/bench_paper.py [--jobs 3] [--repeat 5] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import bench_common as bc  # noqa: E402

import casadi_interp as ci  # noqa: E402
from casadi_interp.planning.planner import Planner  # noqa: E402
from casadi_interp.plots import save  # noqa: E402

TARGETS = {"paper job": 2.0, "figures + motion.gif": 1.0}  # [s], issue 20


def _wall(argv: list[str], n: int) -> list[float]:
    """Wall times [s] of ``n`` fresh runs of ``argv`` (this checkout first on the path; run
    from the root, as ``python -c`` puts the working folder before PYTHONPATH)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = []
    for _ in range(n):
        with tempfile.TemporaryDirectory() as d:
            args = [a.replace("{out}", str(Path(d) / "out")) for a in argv]
            t = time.perf_counter()
            subprocess.run(args, env=env, cwd=ROOT, check=True, capture_output=True)
            out.append(time.perf_counter() - t)
    return out




def _row(what: str, ts: list[float], base: float | None = None, note: str = "") -> str:
    med = statistics.median(ts)
    ratio = f"{med / base:.2f}" if base else ""
    return f"| {what} | {len(ts)} | {1e3 * med:.0f} | {1e3 * max(ts):.0f} | {ratio} | {note} |"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=3, help="fresh `paper` runs (median)")
    ap.add_argument("--repeat", type=int, default=5, help="in-process renders (median)")
    ap.add_argument("--out", type=Path, help="also write the table here (markdown)")
    a = ap.parse_args(argv)
    py = sys.executable
    cli = [py, "-c", "import sys; from casadi_interp.cli import main; sys.exit(main())"]
    lines = [f"machine: {os.cpu_count()} cores, load average "
             f"{', '.join(f'{x:.2f}' for x in os.getloadavg())} at the start; casadi_interp "
             f"{ci.__version__}, python {sys.version.split()[0]}", "",
             "| what | n | median [ms] | worst [ms] | / baseline | note |",
             "| --- | --- | --- | --- | --- | --- |"]  # fmt: skip
    imp, bare, job = [], [], []  # interleaved: the machine's load drifts between runs
    for _ in range(a.jobs):
        imp += _wall([py, "-c", "import casadi_interp"], 1)
        bare += _wall([*cli, "paper", "--out", "{out}", "--no-figures"], 1)
        job += _wall([*cli, "paper", "--out", "{out}"], 1)
    lines += [_row("`python -c 'import casadi_interp'` (fresh process)", imp),
              _row("`paper --out DIR --no-figures` (baseline)", bare),
              _row("`paper --out DIR` (all 7 files)", job, statistics.median(bare),
                   f"target ≤ {TARGETS['paper job']:g} s")]  # fmt: skip

    res = Planner(ci.load_robot("irb120"), history=True).plan(ci.paper_target(), 2.0)
    save.render(res, "cost.png")  # matplotlib imported and fonts loaded: warm from here on
    per = {}
    for name in (*save.FIGURES, "motion.gif"):
        per[name] = bc.repeat_times(lambda n=name: save.render(res, n), a.repeat)
    serial, conc = [], []
    for _ in range(a.repeat):
        serial += bc.repeat_times(lambda: save.figure_bytes(res, concurrent=False), 1)
        conc += bc.repeat_times(lambda: save.figure_bytes(res, concurrent=True), 1)
    base = statistics.median(serial)
    lines += [_row(f"render {n} (in process, warm)", ts) for n, ts in per.items()]
    lines += [_row("figure_bytes, serial (baseline)", serial),
              _row("figure_bytes, joints.png forked", conc, base,
                   f"target ≤ {TARGETS['figures + motion.gif']:g} s")]  # fmt: skip
    text = "\n".join(lines)
    print(text)
    if a.out:
        a.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
