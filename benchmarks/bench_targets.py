"""Issue #21's speed targets, as ratios to the frozen Ipopt yardstick timed in the same run.

    python benchmarks/bench_targets.py [--quick] [--n 100] [--n-other 20] [--n-tight 20]

1. The yardstick (benchmarks/yardstick.py): measured at the start and the end, and one solve
   between every 5 Table IV plans and after each part (the machine's load drifts); Y = the
   median of them all.
2. Table IV (IRB-120, T = 2 s, from rest): the default planner in memory and ``codegen=True``
   (the generated C planner in process, after its first build), --runs plans each, interleaved.
3. --n witnessed IRB-120 targets (random_targets, T = 2 s, from rest): success, median, p95.
4. --n-other witnessed UR5 and Panda targets: p95 and max as multiples of the Table IV time.
5. --n-tight tight moving-start problems per robot (tight_targets: an in-class control sequence
   time-scaled to a peak limit ratio of 0.85–0.95; IRB-120, UR5, Panda): % planned, p95 / Table
   IV time.

Every success is re-checked independently (bench_common.check: Pinocchio, 1 kHz + knots, every
limit; the moving start by the trajectory's own state at t = 0). Writes bench_targets.md and
bench_targets.csv (bench_targets_quick.* with --quick) into --out. --quick (what
tests/test_benchmarks.py runs, with --robots irb120): 3 Table IV plans, 3 + 2 witnessed, 2
tight per robot, one timed yardstick solve. --robots: a subset of irb120 ur5 panda.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_common as bc  # noqa: E402
import yardstick  # noqa: E402
from tight_targets import tight_cases  # noqa: E402

cs, ci = bc.cs, bc.ci
COLUMNS = ["part", "robot", "problem", "backend", "duration_s", "time_s", "ratio_to_yardstick",
           "planner_success", "status", "attempt", "first_solver", "independent_ok",
           "false_success", "worst_ratio", "worst_ratio_of", "goal_error",
           "witness_peak"]  # fmt: skip
QUICK = {"runs": 3, "n": 3, "n_other": 2, "n_tight": 2, "yard_reps": 1}
ROBOTS = ("irb120", "ur5", "panda")


def plan_row(part, planner, oracle, target, T, *, q0=None, start=None, **kw) -> dict:
    """One timed plan and its independent check."""
    res, dt = bc.timed(planner.plan, target, T, q0=q0, start=start, raise_on_failure=False)
    row = {"part": part, "robot": planner.robot.name, "duration_s": T, "time_s": dt,
           "planner_success": bool(res.success), "status": res.status,
           "attempt": res.winner, "first_solver": res.attempts[0].solver if res.attempts else "",
           **kw}  # fmt: skip
    if res.success:
        c = bc.check(oracle, res, target, q0=q0)
        ok = c["ok"]
        if start is not None:  # the moving start: q, q̇, q̈, q⃛ at t = 0
            s0 = res.trajectory.sample(np.array([0.0]))[0][: start.shape[0]]
            ok = ok and float(np.abs(s0 - start).max()) <= 1e-9 * (1 + np.abs(start).max())
        row.update(independent_ok=ok, false_success=not ok, worst_ratio=c["worst_ratio"],
                   worst_ratio_of=c["worst_ratio_of"], goal_error=c["goal_error"])  # fmt: skip
    return row


def verdict(ok: bool) -> str:
    return "met" if ok else "**missed**"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a small run (tests)")
    ap.add_argument("--runs", type=int, default=20, help="Table IV plans per backend")
    ap.add_argument("--n", type=int, default=100, help="witnessed IRB-120 targets")
    ap.add_argument("--n-other", type=int, default=20, help="witnessed UR5 and Panda targets")
    ap.add_argument("--n-tight", type=int, default=20, help="tight moving-start cases per robot")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS), choices=ROBOTS)
    ap.add_argument("--no-codegen", action="store_true")
    ap.add_argument("--out", type=Path, default=bc.HERE / "results")
    a = ap.parse_args(argv)
    a.yard_reps = 5
    if a.quick:
        for k, v in QUICK.items():
            setattr(a, k, v)
    t_run = time.perf_counter()
    header = cs.machine_info()
    yards = [yardstick.measure(a.yard_reps)]  # and one solve between each part and plan group
    print(yardstick.line(yards[0]), flush=True)
    rows: list[dict] = []
    robot = ci.load_robot("irb120")
    oracle = bc.Oracle(robot)
    t4, zero = ci.paper_target(), np.zeros(robot.dof)

    # 2. Table IV: in memory and codegen=True, interleaved after their first plans
    planners = {"in-memory": ci.Planner(robot)}
    if not a.no_codegen:
        try:
            planners["codegen"] = ci.Planner(robot, codegen=True)
        except ci.CasadiInterpError as e:
            print(f"codegen unavailable: {e}", flush=True)
    for be, p in list(planners.items()):
        r = plan_row("table4 first call", p, oracle, t4, 2.0, q0=zero, problem="table4",
                     backend=be)  # fmt: skip
        rows.append(r)
        if be == "codegen" and r["first_solver"] != "c":
            print("codegen=True did not plan with the C planner (no compiler?)", flush=True)
    times: dict[str, list[float]] = {k: [] for k in planners}
    for i in range(a.runs):
        if i % 5 == 0:
            yards.append(yardstick.solve_once()[0])
        for be, p in planners.items():
            r = plan_row("table4", p, oracle, t4, 2.0, q0=zero, problem="table4", backend=be)
            rows.append(r)
            times[be].append(r["time_s"])
    t4_time = bc.stats(times["in-memory"])["median"]

    # 3-4. witnessed targets from rest
    for rname in a.robots:
        n = a.n if rname == "irb120" else a.n_other
        rb = robot if rname == "irb120" else ci.load_robot(rname)
        orc = oracle if rname == "irb120" else bc.Oracle(rb)
        p = planners["in-memory"] if rname == "irb120" else ci.Planner(rb)
        q0 = bc.start_of(rb)
        wits = bc.witnesses(rb, n + 1, a.seed)
        p.prepare()  # the SQP attempts' back-ends (the denser re-solve's) built, untimed
        p.plan(wits[-1][0], 2.0, q0=q0, raise_on_failure=False)  # builds, untimed
        for i, (tg, _, _) in enumerate(wits[:n]):
            rows.append(plan_row("witnessed", p, orc, tg, 2.0, q0=q0, problem=f"rand{i:03d}",
                                 backend="in-memory"))  # fmt: skip
        yards.append(yardstick.solve_once()[0])
        print(f"{rname} witnessed: done", flush=True)

    # 5. tight moving-start problems
    tight_stats = {}
    for rname in a.robots:
        rb = ci.load_robot(rname)
        orc, p, st = bc.Oracle(rb), ci.Planner(rb), {}
        cases = tight_cases(rb, a.n_tight + 1, a.seed, stats=st)
        tight_stats[rname] = st
        w = cases[-1]
        p.prepare()
        p.plan(w.target, w.duration, start=w.start, raise_on_failure=False)  # builds, untimed
        for i, c in enumerate(cases[: a.n_tight]):
            rows.append(plan_row("tight", p, orc, c.target, c.duration, start=c.start,
                                 problem=f"tight{i:03d}", backend="in-memory",
                                 witness_peak=f"{c.peak:.3f} {c.peak_of}"))  # fmt: skip
        yards.append(yardstick.solve_once()[0])
        print(f"{rname} tight: done", flush=True)

    yards.append(yardstick.measure(a.yard_reps))
    yard = float(np.median(yards))
    for r in rows:
        r["ratio_to_yardstick"] = r["time_s"] / yard
    elapsed = time.perf_counter() - t_run
    L = report(a, rows, yard, yards, t4_time, times, header, tight_stats, elapsed)
    stem = "bench_targets_quick" if a.quick else "bench_targets"
    cs.atomic_write(a.out / f"{stem}.md", "\n".join(L) + "\n")
    cs.atomic_write(a.out / f"{stem}.csv", cs.csv_text(rows, COLUMNS))
    print("\n".join(L))
    print(f"wrote {a.out / (stem + '.md')} ({elapsed:.0f} s)")
    return 0


def report(a, rows, yard, yards, t4_time, times, header, tight_stats, elapsed):
    y, ref = yard, yardstick.REFERENCE_S

    def ms_y(t):  # "12.3 ms (0.061 Y)"
        return f"{t * 1e3:.1f} ms ({t / y:.3f} Y)"

    checks = []
    s = bc.stats(times["in-memory"])
    checks.append(
        [
            f"Table IV default, in memory (median of {a.runs})",
            "≤ 10 ms @ 200 ms Y = 0.05 Y",
            ms_y(s["median"]),
            verdict(s["median"] / y <= 0.010 / ref),
        ]
    )
    if "codegen" in times:
        s = bc.stats(times["codegen"])
        checks.append([f"Table IV codegen=True, dense check included (median of {a.runs})",
                       "≤ 2 ms = 0.01 Y", ms_y(s["median"]),
                       verdict(s["median"] / y <= 0.002 / ref)])  # fmt: skip
    tab = []
    for part in ("witnessed", "tight"):
        for rname in ("irb120", "ur5", "panda"):
            got = [r for r in rows if r["part"] == part and r["robot"] == rname]
            if not got:
                continue
            st = bc.stats([r["time_s"] for r in got])
            ok = sum(bool(r.get("independent_ok")) for r in got)
            fs = sum(bool(r.get("false_success")) for r in got)
            tab.append([part, rname, f"{ok}/{len(got)}", str(fs), ms_y(st["median"]),
                        ms_y(st["p95"]), ms_y(st["max"]), f"{st['p95'] / t4_time:.1f}",
                        f"{st['max'] / t4_time:.1f}"])  # fmt: skip
            pct = 100.0 * ok / len(got)
            if part == "witnessed" and rname == "irb120":
                checks.append(
                    [
                        f"{len(got)} witnessed IRB-120 targets: median",
                        "≤ 12 ms = 0.06 Y",
                        ms_y(st["median"]),
                        verdict(st["median"] / y <= 0.012 / ref),
                    ]
                )
                checks.append(["… p95", "≤ 40 ms = 0.2 Y", ms_y(st["p95"]),
                               verdict(st["p95"] / y <= 0.040 / ref)])  # fmt: skip
            elif part == "witnessed":
                checks.append(
                    [
                        f"{len(got)} witnessed {rname} targets: p95 / max over the Table IV time",
                        "≤ 3× / ≤ 10×",
                        f"{st['p95'] / t4_time:.1f}× / {st['max'] / t4_time:.1f}×",
                        verdict(st["p95"] <= 3 * t4_time and st["max"] <= 10 * t4_time),
                    ]
                )
            else:
                lim = 10 if rname == "panda" else 5
                checks.append([f"{len(got)} tight moving-start {rname}: planned; p95 / Table IV",
                               f"≥ 99 %; ≤ {lim}×", f"{pct:.0f} %; {st['p95'] / t4_time:.1f}×",
                               verdict(pct >= 99 and st["p95"] <= lim * t4_time)])  # fmt: skip
    fails = [r for r in rows if r["part"] in ("witnessed", "tight") and not r.get("independent_ok")]
    L = ["# bench_targets: issue #21's speed targets against the frozen yardstick", "", bc.SHARED,
         "", yardstick.line(y), "",
         "Yardstick solves through the run (start, every 5 Table IV plans, after each part, end):"
         f" {', '.join(f'{1e3 * x:.0f}' for x in yards)} ms; Y = their median {1e3 * y:.1f} ms."
         " T4 = the Table IV default median in memory,"
         f" {1e3 * t4_time:.1f} ms ({t4_time / y:.3f} Y).", ""]  # fmt: skip
    L += cs.md_table(["machine", ""], [[k, v] for k, v in header]) + [""]
    L += ["## Targets (issue #21's milliseconds are for Y = 200 ms)", ""]
    L += cs.md_table(["target", "goal", "measured", "verdict"], checks) + [""]
    L += ["## Per robot", ""]
    L += cs.md_table(["problems", "robot", "independently ok", "false successes", "median", "p95",
                      "max", "p95 / T4", "max / T4"], tab)  # fmt: skip
    L += [
        "",
        "Tight cases: "
        + "; ".join(
            f"{k} {v.get('kept')}/{v.get('draws')} draws kept" for k, v in tight_stats.items()
        ),
    ]
    if fails:
        L += ["", "Not planned (or not independently ok):", ""]
        L += [f"- {r['robot']}/{r['problem']} (T = {r['duration_s']:.2f} s): {r['status']}"
              + (f", witness peak {r['witness_peak']}" if r.get("witness_peak") else "")
              for r in fails]  # fmt: skip
    L += ["", f"Elapsed {elapsed:.0f} s."]
    return L


if __name__ == "__main__":
    sys.exit(main())
