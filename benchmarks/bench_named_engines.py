"""Every solver by name on tight moving starts and witnessed targets: success, status, time.

For each robot (--robots), each name in ``ci.list_solvers()`` (--solvers) plans, with
``raise_on_failure=False``:

* --n-tight tight moving-start cases (tight_targets.tight_cases(robot, n, --seed): a plan of
  the planner's class provably exists at ``case.duration``) at each factor of --factors times
  that duration (default 1.0: feasible, and 0.7: likely infeasible, where a named engine
  should fail in reasonable time and say why);
* --n-witnessed witnessed targets from rest (random_targets.witnessed_targets via
  bench_common.witnesses, T = 2 s).

One planner per robot and engine, built and warmed by an untimed plan first (the times are of
plans, not builds). Prints one line per plan (wall time, status, winner, suggested duration,
the message's start), then a table per (robot, part, factor): successes and the median / max
wall time per engine. --csv PATH also writes every row. --solves also times every single
solve (each guess of each attempt, stage 1 excepted): per engine the solve times of those whose
plan passed the dense check and of those that did not (where a per-solve budget may cut).

    python benchmarks/bench_named_engines.py [--robots irb120 ur5 panda] [--n-tight 3]
        [--n-witnessed 2] [--factors 1.0 0.7] [--solvers ipopt,slsqp] [--seed 0] [--csv f.csv]
        [--solves]
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_common as bc  # noqa: E402
from tight_targets import tight_cases  # noqa: E402

ci = bc.ci
#: (engine, attempt, solve time [s], passed the dense check, solver status, iterations) per
#: solve (--solves)
SOLVES: list[tuple[str, str, float, bool, str, int]] = []
ROBOTS = ("irb120", "ur5", "panda")
COLUMNS = ["robot", "solver", "part", "case", "factor", "duration_s", "success", "status",
           "time_s", "winner", "suggested_duration", "message"]  # fmt: skip


def problems(robot, n_tight: int, n_wit: int, factors, seed: int):
    """(part, case name, factor, target, T, start, q0) per plan, and a warm-up one."""
    cases = tight_cases(robot, n_tight, seed)
    wits = bc.witnesses(robot, n_wit + 1, seed)
    q0 = bc.start_of(robot)
    out = []
    for i, c in enumerate(cases):
        for f in factors:
            out.append(("tight", f"tight{i}", f, c.target, f * c.duration, c.start, None))
    for i, (tg, _, _) in enumerate(wits[:n_wit]):
        out.append(("witnessed", f"wit{i}", 1.0, tg, 2.0, None, q0))
    warm = ("warm", "warm", 1.0, wits[-1][0], 2.0, None, q0)
    return out, warm


def run(robot_name: str, solvers, a) -> list[dict]:
    robot = ci.load_robot(robot_name)
    probs, warm = problems(robot, a.n_tight, a.n_witnessed, a.factors, a.seed)
    rows = []
    for name in solvers:
        planner = ci.Planner(robot, solver=name)
        planner.prepare()
        planner.plan(warm[3], warm[4], q0=warm[6], raise_on_failure=False)  # builds, untimed
        for part, cname, f, tg, T, start, q0 in probs:
            t0 = time.perf_counter()
            res = planner.plan(tg, T, q0=q0, start=start, raise_on_failure=False)
            dt = time.perf_counter() - t0
            sd = res.suggested_duration
            row = {"robot": robot_name, "solver": name, "part": part, "case": cname,
                   "factor": f, "duration_s": round(T, 4), "success": bool(res.success),
                   "status": res.status, "time_s": round(dt, 3), "winner": res.winner or "",
                   "suggested_duration": "" if sd is None else round(sd, 3),
                   "message": "" if res.success else res.message}  # fmt: skip
            rows.append(row)
            print(f"{robot_name:6} {name:11} {cname:7} x{f:<4} T={T:6.3f} {dt:7.2f} s "
                  f"{'ok  ' if res.success else 'FAIL'} {res.status:18} {row['winner']:28} "
                  f"sugg={row['suggested_duration']!s:6} {row['message'][:110]}", flush=True)
    return rows


def table(rows, solvers) -> list[str]:
    """Per (robot, part, factor): planned/total, median and max wall time, per engine."""
    groups = sorted({(r["robot"], r["part"], r["factor"]) for r in rows},
                    key=lambda g: (ROBOTS.index(g[0]), g[1], -g[2]))  # fmt: skip
    head = "| robot | part | × T | " + " | ".join(solvers) + " |"
    out = [head, "|" + "---|" * (3 + len(solvers))]
    for g in groups:
        cells = []
        for s in solvers:
            got = [r for r in rows if (r["robot"], r["part"], r["factor"]) == g
                   and r["solver"] == s]  # fmt: skip
            if not got:
                cells.append("")
                continue
            t = [r["time_s"] for r in got]
            ok = sum(r["success"] for r in got)
            cells.append(f"{ok}/{len(got)} {np.median(t):.2f} s (max {max(t):.2f})")
        out.append(f"| {g[0]} | {g[1]} | {g[2]:g} | " + " | ".join(cells) + " |")
    return out


def time_solves() -> None:
    """Record every solve the attempt loop judges (its ``candidate`` call) into SOLVES."""
    from casadi_interp.planning import attempt_loop

    judge = attempt_loop.candidate

    def recorded(robot, built, attempt, case, p, rep):
        cand = judge(robot, built, attempt, case, p, rep)
        SOLVES.append((attempt.solver, attempt.name, rep.solve_time, cand.check.ok, rep.status,
                       rep.iterations))
        return cand

    attempt_loop.candidate = recorded


def solve_table(solvers) -> list[str]:
    """Per engine: the wall times of single solves whose plan passed and of those that did
    not (most iterations of the passed; the statuses of the others)."""
    out = ["| engine | passed: n, median, p95, max [s], max iterations |"
           " not passed: n, median, max [s], statuses |", "|---|---|---|"]  # fmt: skip
    for s in solvers:
        ok = [r for r in SOLVES if r[0] == s and r[3]]
        bad = [r for r in SOLVES if r[0] == s and not r[3]]
        t_ok, t_bad = [r[2] for r in ok], [r[2] for r in bad]
        a = (f"{len(ok)}, {np.median(t_ok):.2f}, {np.percentile(t_ok, 95):.2f}, {max(t_ok):.2f},"
             f" {max(r[5] for r in ok)}" if ok else "0")  # fmt: skip
        st = sorted({r[4] for r in bad})
        counts = ", ".join(f"{k} ×{sum(r[4] == k for r in bad)}" for k in st)
        b = f"{len(bad)}, {np.median(t_bad):.2f}, {max(t_bad):.2f}, {counts}" if bad else "0"
        out.append(f"| {s} | {a} | {b} |")
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS), choices=ROBOTS)
    ap.add_argument("--solvers", default=",".join(ci.list_solvers()),
                    help="comma-separated names of ci.list_solvers()")
    ap.add_argument("--n-tight", type=int, default=3)
    ap.add_argument("--n-witnessed", type=int, default=2)
    ap.add_argument("--factors", type=float, nargs="+", default=[1.0, 0.7])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--csv", type=Path, default=None, help="also write every row here")
    ap.add_argument("--solves", action="store_true", help="also time every single solve")
    a = ap.parse_args(argv)
    if a.solves:
        time_solves()
    solvers = [s for s in a.solvers.split(",") if s]
    t0 = time.perf_counter()
    rows: list[dict] = []
    for rn in a.robots:
        rows += run(rn, solvers, a)
    print("\n".join(table(rows, solvers)))
    print(f"({time.perf_counter() - t0:.0f} s; cells: planned/plans, median wall time, max)")
    if a.solves:
        print("\n".join(solve_table(solvers)))
    if a.csv is not None:
        with open(a.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, COLUMNS)
            w.writeheader()
            w.writerows(rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
