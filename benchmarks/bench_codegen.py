"""Generated C against in-memory CasADi: the compiled planner's first compile, cached load and
plan() time against the in-memory planner (Table IV and seeded witnessed random targets), and
the embeddable sampler's cost per call.

    python benchmarks/bench_codegen.py [--repeats 10] [--random 20] [--seed 0] [--out DIR]

The first compile uses a fresh, empty cache (a temporary folder); the cached load clears the
process's loaded solvers and reloads every structure Table IV uses from that cache. Plan times are
wall times of ``Planner.plan`` after a warm-up, the two planners interleaved; the ratio is
compiled / in-memory (< 1: compiled is faster). The sampler is timed in a C loop of 2·10⁶ calls.
OPENBLAS_NUM_THREADS defaults to 1 here (the threaded BLAS under MUMPS spins on a busy machine and
slows both planners alike); set it to measure otherwise. Writes ``bench_codegen.md`` and
``bench_codegen.csv`` into ``--out`` (default benchmarks/results/), atomically.
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # before casadi loads Ipopt/MUMPS

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))
from bench_model import machine  # noqa: E402
from random_targets import witnessed_targets  # noqa: E402

import casadi_interp as ci  # noqa: E402
from casadi_interp import codegen  # noqa: E402
from casadi_interp._util import atomic_write  # noqa: E402
from casadi_interp.compiled import cache, compiler  # noqa: E402
from casadi_interp.planning import attempt  # noqa: E402

TARGETS = {"compiled Table IV plan [s]": 0.040, "speed-up in memory / compiled": 2.0,
           "first compile [s]": 30.0}  # fmt: skip
LOOP_C = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>
#include "casadi_interp_traj.h"
int main(void) {
    const long n = 2000000;
    double out[(CI_ORDER + 1) * CI_DOF], acc = 0.0;
    struct timespec a, b;
    long i;
    clock_gettime(CLOCK_MONOTONIC, &a);
    for (i = 0; i < n; ++i) {
        ci_traj_sample(ci_traj_controls, ci_traj_start, CI_DURATION * (double)(i % 1000) / 999.0,
                       out);
        acc += out[0];
    }
    clock_gettime(CLOCK_MONOTONIC, &b);
    printf("%.4f %g\n", ((double)(b.tv_sec - a.tv_sec) * 1e9 + (double)(b.tv_nsec - a.tv_nsec))
           / (double)n, acc);
    return 0;
}
"""


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def first_compile(robot, target) -> tuple[list[dict], dict]:
    """Compile every structure a Table IV plan uses into the (empty) cache."""
    base = dict(cache.stats)
    planner, t_init = timed(lambda: ci.Planner(robot, codegen=True))
    res, t_plan = timed(lambda: planner.plan(target, 2.0))
    rows = []
    for man in sorted(Path(os.environ[cache.CACHE_ENV]).glob("*/manifest.json")):
        m = json.loads(man.read_text())
        files = m["files"]
        rows.append({"solver": m["solver"], "formulation": m["spec"]["formulation"],
                     "constraint_points": m["spec"]["constraint_points"],
                     "compile_s": m["compile_time"],
                     "c_MB": files["nlp.c"]["size"] / 1e6,
                     "so_MB": files[m["library"]]["size"] / 1e6})  # fmt: skip
    total = {"compiles": cache.stats["compiles"] - base["compiles"],
             "compile_s": cache.stats["compile_time"] - base["compile_time"],
             "first_use_s": t_init + t_plan, "plan_s": res.solve_time}  # fmt: skip
    return rows, total


def cached_load(robot, target) -> float:
    """Build time of every structure of a Table IV plan from the warm cache, fresh process state."""
    attempt.clear_built()
    planner, t_init = timed(lambda: ci.Planner(robot, codegen=True))
    res = planner.plan(target, 2.0)
    return res.build_time


def plan_times(memory, compiled, target, repeats: int):
    """Interleaved plan() wall times [s] and the largest control difference."""
    memory.plan(target, 2.0, raise_on_failure=False)
    compiled.plan(target, 2.0, raise_on_failure=False)
    tm, tc, diff, status = [], [], 0.0, None
    for _ in range(repeats):
        a, t = timed(lambda: memory.plan(target, 2.0, raise_on_failure=False))
        tm.append(t)
        b, t = timed(lambda: compiled.plan(target, 2.0, raise_on_failure=False))
        tc.append(t)
        diff = max(diff, float(np.abs(a.controls - b.controls).max()))
        status = (a.status, b.status)
    return tm, tc, diff, status


def nlp_solve(planner, result, repeats: int) -> dict:
    """The default NLP alone: ``backend.solve`` from the Table IV answer perturbed by 5 %
    (seeded), median wall time, iterations, and the share spent in the NLP's functions."""
    problem, backend = planner.problem, planner.backend
    p = problem.parameters(result.trajectory.start, result.target, result.trajectory.duration)
    x0 = result.controls.ravel() * (1 + 0.05 * np.random.default_rng(1).standard_normal(36))
    backend.solve(x0, p)
    walls, evals = [], []
    for _ in range(repeats):
        (_, info), t = timed(lambda: backend.solve(x0, p))
        st = backend.solver.stats()
        walls.append(t)
        evals.append(sum(v for k, v in st.items() if k.startswith(("t_wall_nlp", "t_wall_call"))))
    return {"wall_s": statistics.median(walls), "iterations": info["iterations"],
            "functions_s": statistics.median(evals)}  # fmt: skip


def sampler_cost(result, folder: Path) -> tuple[float, float]:
    """ns per ci_traj_sample call (C loop) and µs per scalar Trajectory.sample (Python)."""
    cc = shutil.which(os.environ.get("CC", "") or "gcc") or "cc"
    codegen.generate(result, folder)
    (folder / "loop.c").write_text(LOOP_C)
    exe = folder / "loop"
    subprocess.run([cc, "-std=c99", "-O2", f"-I{folder}", str(folder / "loop.c"),
                    str(folder / "casadi_interp_traj.c"), "-o", str(exe), "-lm"],
                   check=True)  # fmt: skip
    ns = min(float(subprocess.run([str(exe)], capture_output=True, text=True,
                                  check=True).stdout.split()[0]) for _ in range(3))  # fmt: skip
    traj = result.trajectory
    ts = np.linspace(0, traj.duration, 2000)
    _, t = timed(lambda: [traj.sample(x) for x in ts])
    return ns, t / len(ts) * 1e6


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=10, help="timed Table IV plans per planner")
    ap.add_argument("--random", type=int, default=20, help="witnessed random targets")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=HERE / "results")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.random < 0:
        ap.error("--repeats must be >= 1 and --random >= 0")

    robot, table4 = ci.load_robot("irb120"), ci.paper_target()
    work = Path(tempfile.mkdtemp(prefix="ci-bench-codegen-"))
    os.environ[cache.CACHE_ENV] = str(work / "cache")
    try:
        structures, first = first_compile(robot, table4)
        load_s = cached_load(robot, table4)
        memory, build_mem = timed(lambda: ci.Planner(robot))
        compiled = ci.Planner(robot, codegen=True)
        tm, tc, diff4, st4 = plan_times(memory, compiled, table4, args.repeats)
        rand = []
        for k, (target, _, _) in enumerate(witnessed_targets(robot, args.random, args.seed)):
            m, c, d, st = plan_times(memory, compiled, target, 1)
            rand.append({"target": k, "memory_s": m[0], "compiled_s": c[0], "ratio": c[0] / m[0],
                         "max_control_diff": d, "status_memory": st[0],
                         "status_compiled": st[1]})  # fmt: skip
        res4 = compiled.plan(table4, 2.0)
        nlp = {"in memory": nlp_solve(memory, res4, args.repeats),
               "compiled": nlp_solve(compiled, res4, args.repeats)}  # fmt: skip
        ns, py_us = sampler_cost(res4, work / "gen")
    finally:
        shutil.rmtree(work, ignore_errors=True)

    med = statistics.median
    t4 = {"memory_median_s": med(tm), "memory_worst_s": max(tm), "compiled_median_s": med(tc),
          "compiled_worst_s": max(tc), "ratio": med(tc) / med(tm)}  # fmt: skip
    rm = [r["memory_s"] for r in rand]
    rc = [r["compiled_s"] for r in rand]
    md = io.StringIO()
    w = md.write
    w("# Generated C vs in-memory CasADi (IRB-120)\n\n")
    w("| machine | |\n|---|---|\n")
    for k, v in [*machine(), ("OPENBLAS_NUM_THREADS", os.environ["OPENBLAS_NUM_THREADS"]),
                 ("C flags (NLP)", " ".join(compiler.CFLAGS)), ("Table IV repeats", args.repeats),
                 ("random targets", f"{args.random} witnessed, seed {args.seed}")]:  # fmt: skip
        w(f"| {k} | {v} |\n")
    w("\n## First compile (fresh cache) and cached load\n\n")
    w("| solver | formulation | constraint points | compile [s] | C [MB] | .so [MB] |\n")
    w("|---|---|---|---|---|---|\n")
    for r in structures:
        w(f"| {r['solver']} | {r['formulation']} | {r['constraint_points']} |"
          f" {r['compile_s']:.1f} | {r['c_MB']:.2f} | {r['so_MB']:.2f} |\n")  # fmt: skip
    w(f"\nfirst Table IV plan on an empty cache (compiled_planner() + plan(): generate, compile"
      f" and load {first['compiles']} structures, then solve): {first['first_use_s']:.1f} s, of"
      f" which gcc {first['compile_s']:.1f} s;"
      f" cached load of the same structures {load_s:.3f} s; in-memory build"
      f" {build_mem:.2f} s (first structure).\n")  # fmt: skip
    w("\n## plan() wall time\n\n")
    w("| targets | in memory [ms] | compiled [ms] | compiled / in memory |\n")
    w("|---|---|---|---|\n")
    w(f"| Table IV, median of {args.repeats} (worst) | {t4['memory_median_s'] * 1e3:.1f}"
      f" ({t4['memory_worst_s'] * 1e3:.1f}) | {t4['compiled_median_s'] * 1e3:.1f}"
      f" ({t4['compiled_worst_s'] * 1e3:.1f}) | {t4['ratio']:.2f} |\n")  # fmt: skip
    if rand:
        w(f"| {len(rand)} random, median (worst) | {med(rm) * 1e3:.1f} ({max(rm) * 1e3:.1f}) |"
          f" {med(rc) * 1e3:.1f} ({max(rc) * 1e3:.1f}) | {med(rc) / med(rm):.2f}"
          f" (per target median {med([r['ratio'] for r in rand]):.2f}) |\n")  # fmt: skip
        same = sum(r["status_memory"] == r["status_compiled"] for r in rand)
        w(f"\nrandom targets: same status {same}/{len(rand)}, solved (compiled)"
          f" {sum(r['status_compiled'] == 'solved' for r in rand)}/{len(rand)}, largest control"
          f" difference {max(r['max_control_diff'] for r in rand):.1e};"
          f" Table IV {st4[1]}, control difference {diff4:.1e}.\n")  # fmt: skip
    w("\n## The default NLP alone (Table IV, reach, 3 points per interval)\n\n")
    w("| | solve [ms] | iterations | in the NLP's functions [ms] | rest: Ipopt, MUMPS [ms] |\n")
    w("|---|---|---|---|---|\n")
    for k, r in nlp.items():
        w(f"| {k} | {r['wall_s'] * 1e3:.1f} | {r['iterations']} | {r['functions_s'] * 1e3:.1f} |"
          f" {(r['wall_s'] - r['functions_s']) * 1e3:.1f} |\n")  # fmt: skip
    w(f"\ncompiled / in memory: solve {nlp['compiled']['wall_s'] / nlp['in memory']['wall_s']:.2f},"
      f" functions {nlp['compiled']['functions_s'] / nlp['in memory']['functions_s']:.2f}"
      f" (median of {args.repeats}).\n")  # fmt: skip
    w(f"\n## Sampler\n\nci_traj_sample: {ns:.1f} ns per call (C loop, -O2); Trajectory.sample"
      f" of one time in Python: {py_us:.1f} µs.\n")  # fmt: skip
    w("\n## Against the issue's targets\n\n")
    measured = {"compiled Table IV plan [s]": t4["compiled_median_s"],
                "speed-up in memory / compiled": 1 / t4["ratio"],
                "first compile [s]": max(r["compile_s"] for r in structures)}  # fmt: skip
    for k, goal in TARGETS.items():
        ok = measured[k] >= goal if k.startswith("speed") else measured[k] <= goal
        w(f"- {k}: {measured[k]:.3g} (target {'≥' if k.startswith('speed') else '≤'} {goal:g})"
          f" {'met' if ok else 'NOT met'}\n")  # fmt: skip
    text = md.getvalue()
    print(text)
    buf = io.StringIO()
    cw = csv.DictWriter(
        buf,
        fieldnames=[
            "case",
            "memory_s",
            "compiled_s",
            "ratio",
            "max_control_diff",
            "status_memory",
            "status_compiled",
        ],
    )
    cw.writeheader()  # fmt: skip
    for t_m, t_c in zip(tm, tc):
        cw.writerow({"case": "table4", "memory_s": t_m, "compiled_s": t_c, "ratio": t_c / t_m,
                     "max_control_diff": diff4, "status_memory": st4[0],
                     "status_compiled": st4[1]})  # fmt: skip
    for r in rand:
        cw.writerow({"case": f"random-{r['target']}", **{k: v for k, v in r.items()
                                                          if k != "target"}})  # fmt: skip
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write(args.out / "bench_codegen.md", text)
    atomic_write(args.out / "bench_codegen.csv", buf.getvalue())
    print(f"wrote {args.out / 'bench_codegen.md'} and bench_codegen.csv")
    return 0


if __name__ == "__main__":
    sys.exit(main())
