"""Fast-core targets of the default planner, in one process, every success re-checked at 1 kHz.

    python benchmarks/bench_fastcore.py [--runs 30] [--n 100] [--n-other 20] [--seed 0]

1. Table IV (IRB-120, T = 2 s) on one in-memory Planner: median / p95 of --runs plans, against
   solver="ipopt" timed interleaved in the same run (the ratio).
2. The same with codegen=True after the first compile (a fresh CASADI_INTERP_CACHE temp dir, so
   the first compile is a real one), against the in-memory default of step 1.
3. --n witnessed IRB-120 targets (T = 2 s, from rest at q = 0): success, median, p95.
4. --n-other witnessed UR5 (from q = 0) and Panda (from robot.home) targets: p95 and max as
   multiples of the Table IV time of step 1.
5. Needless turns in every successful plan of 3-4; 6. Table IV at T = 0.9 s (below its minimum
   time, 0.96 s): time to the failure, the suggested duration, and a plan there; Table IV at
   T = 1 s (feasible on 24 intervals, not on the default 6): a plan, by the finer-grid attempts;
   7. false successes (all of the above).

Writes bench_fastcore.md and bench_fastcore.csv (one row per plan) into --out.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_common as bc  # noqa: E402
import yardstick  # noqa: E402

cs, ci = bc.cs, bc.ci
COLUMNS = ["part", "robot", "problem", "solver", "backend", "duration_s", "time_s",
           "planner_success", "status", "attempt", "independent_ok", "false_success",
           "worst_ratio", "worst_ratio_of", "goal_error", "needless_turn_joints"]  # fmt: skip


def plan_row(part, planner, oracle, target, T, q0, **kw) -> dict:
    res, dt = bc.timed(planner.plan, target, T, q0=q0, raise_on_failure=False)
    row = {"part": part, "robot": planner.robot.name, "duration_s": T, "time_s": dt,
           "planner_success": bool(res.success), "status": res.status,
           "attempt": res.extras.get("attempt", res.winner), "result": res, **kw}  # fmt: skip
    if res.success:
        c = bc.check(oracle, res, target, q0=q0)
        row.update(independent_ok=c["ok"], false_success=not c["ok"],
                   worst_ratio=c["worst_ratio"], worst_ratio_of=c["worst_ratio_of"],
                   goal_error=c["goal_error"])  # fmt: skip
        end = res.trajectory.state(res.duration)[0]
        row["needless_turn_joints"] = " ".join(
            str(j + 1) for j in bc.needless_turn(planner.robot, q0, end)
        )
    return row


def verdict(ok: bool) -> str:
    return "met" if ok else "**missed**"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--n", type=int, default=100, help="witnessed IRB-120 targets")
    ap.add_argument("--n-other", type=int, default=20, help="witnessed UR5 and Panda targets each")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=bc.HERE / "results")
    a = ap.parse_args(argv)
    t_run = time.perf_counter()
    header = cs.machine_info()
    yard = yardstick.measure()
    rows: list[dict] = []
    checks: list[list[str]] = []  # target, goal, measured, verdict
    robot = ci.load_robot("irb120")
    oracle = bc.Oracle(robot)
    t4, zero = ci.paper_target(), np.zeros(robot.dof)

    # 1. Table IV in memory, default vs ipopt interleaved
    planners = {"auto": ci.Planner(robot), "ipopt": ci.Planner(robot, solver="ipopt")}
    for name, p in planners.items():  # first plans absorb the lazy builds
        rows.append(plan_row("table4 first call", p, oracle, t4, 2.0, zero, problem="table4",
                             solver=name, backend="in-memory"))  # fmt: skip
    times = {k: [] for k in planners}
    for _ in range(a.runs):
        for name, p in planners.items():
            r = plan_row("table4", p, oracle, t4, 2.0, zero, problem="table4", solver=name,
                         backend="in-memory")  # fmt: skip
            rows.append(r)
            times[name].append(r["time_s"])
    s_def, s_ip = bc.stats(times["auto"]), bc.stats(times["ipopt"])
    t4_time = s_def["median"]
    print(
        f"Table IV default {s_def['median'] * 1e3:.1f} ms (p95 {s_def['p95'] * 1e3:.1f}),"
        f" ipopt {s_ip['median'] * 1e3:.1f} ms: ×{s_ip['median'] / t4_time:.1f}",
        flush=True,
    )
    checks.append([f"Table IV default, in memory (median of {a.runs})", "≤ 10 ms",
                   f"{s_def['median'] * 1e3:.1f} ms (p95 {s_def['p95'] * 1e3:.1f}; ipopt"
                   f" {s_ip['median'] * 1e3:.1f} ms, ×{s_ip['median'] / t4_time:.1f} slower)",
                   verdict(s_def["median"] <= 0.010)])  # fmt: skip

    # 2. compiled, fresh cache
    old = os.environ.get("CASADI_INTERP_CACHE")
    with tempfile.TemporaryDirectory(prefix="ci-cache-") as cache:
        os.environ["CASADI_INTERP_CACHE"] = cache
        t0 = time.perf_counter()
        try:
            pc = ci.Planner(robot, codegen=True)
            first = plan_row("table4 first call", pc, oracle, t4, 2.0, zero, problem="table4",
                             solver="auto", backend="codegen")  # fmt: skip
            compile_s = time.perf_counter() - t0
            rows.append(first)
            tc, td = [], []
            for _ in range(a.runs):
                for p, sink, be in ((pc, tc, "codegen"), (planners["auto"], td, "in-memory")):
                    r = plan_row("table4 codegen vs in-memory", p, oracle, t4, 2.0, zero,
                                 problem="table4", solver="auto", backend=be)  # fmt: skip
                    rows.append(r)
                    sink.append(r["time_s"])
            s_c, s_d2 = bc.stats(tc), bc.stats(td)
            checks.append([f"Table IV default, codegen (median of {a.runs}, after the first"
                           " compile)", "≤ 5 ms",
                           f"{s_c['median'] * 1e3:.1f} ms (p95 {s_c['p95'] * 1e3:.1f}; in memory"
                           f" interleaved {s_d2['median'] * 1e3:.1f} ms, ×"
                           f"{s_d2['median'] / s_c['median']:.2f}); first compile + plan"
                           f" {compile_s:.1f} s", verdict(s_c["median"] <= 0.005)])  # fmt: skip
        except ci.CasadiInterpError as e:
            checks.append(["Table IV default, codegen", "≤ 5 ms", f"unavailable: {e}",
                           "**missed**"])  # fmt: skip
        finally:
            if old is None:
                os.environ.pop("CASADI_INTERP_CACHE", None)
            else:
                os.environ["CASADI_INTERP_CACHE"] = old
    print(checks[-1], flush=True)

    # 3-4. witnessed targets, one default planner per robot
    per_robot = {}
    for rname, n in (("irb120", a.n), ("ur5", a.n_other), ("panda", a.n_other)):
        rb = robot if rname == "irb120" else ci.load_robot(rname)
        orc = oracle if rname == "irb120" else bc.Oracle(rb)
        p = planners["auto"] if rname == "irb120" else ci.Planner(rb)
        q0, st = bc.start_of(rb), {}
        p.prepare()  # the denser re-solve's back-end: built here, not in the first timed plan
        wits = bc.witnessed_targets(rb, n, a.seed, duration=2.0, start=q0, stats=st)
        if rname != "irb120":  # the build's first use, not timed: a Table-IV-like warm-up
            p.plan(wits[0][0], 2.0, q0=q0, raise_on_failure=False)
        got = []
        for i, (tg, _, _) in enumerate(wits):
            got.append(plan_row("witnessed", p, orc, tg, 2.0, q0, problem=f"rand{i:03d}",
                                solver="auto", backend="in-memory"))  # fmt: skip
        rows += got
        per_robot[rname] = (got, st)
        s = bc.stats([r["time_s"] for r in got])
        ok = sum(r["planner_success"] for r in got)
        print(f"{rname}: {ok}/{n} median {s['median'] * 1e3:.0f} ms p95 {s['p95'] * 1e3:.0f}"
              f" max {s['max'] * 1e3:.0f}", flush=True)  # fmt: skip
        if rname == "irb120":
            checks.append(
                [
                    f"{n} witnessed IRB-120 targets (T = 2 s): success",
                    "≥ 99 %",
                    f"{ok}/{n} ({100 * ok / n:.0f} %)",
                    verdict(ok >= 0.99 * n),
                ]
            )
            checks.append(["… median", "≤ 15 ms", f"{s['median'] * 1e3:.1f} ms",
                           verdict(s["median"] <= 0.015)])  # fmt: skip
            checks.append(
                [
                    "… p95",
                    "≤ 50 ms",
                    f"{s['p95'] * 1e3:.1f} ms (max {s['max'] * 1e3:.0f} ms)",
                    verdict(s["p95"] <= 0.050),
                ]
            )
        else:
            p95x, maxx = s["p95"] / t4_time, s["max"] / t4_time
            checks.append(
                [
                    f"{n} witnessed {rname} targets: p95 / Table IV time (success"
                    f" {ok}/{n}, median {s['median'] * 1e3:.0f} ms)",
                    "≤ 3×",
                    f"{p95x:.1f}× ({s['p95'] * 1e3:.0f} ms)",
                    verdict(p95x <= 3),
                ]
            )
            checks.append(
                [
                    f"… {rname} max / Table IV time",
                    "≤ 10×",
                    f"{maxx:.1f}× ({s['max'] * 1e3:.0f} ms)",
                    verdict(maxx <= 10),
                ]
            )

    # 5. needless turns
    succ = [r for r in rows if r["part"] == "witnessed" and r["planner_success"]]
    turns = [r for r in succ if r.get("needless_turn_joints")]
    checks.append([f"needless turns (of {len(succ)} successful witnessed plans)", "0",
                   str(len(turns)) + (" : " + ", ".join(f"{r['robot']}/{r['problem']} joint"
                                                         f" {r['needless_turn_joints']}"
                                                         for r in turns[:5]) if turns else ""),
                   verdict(not turns)])  # fmt: skip

    # 6. infeasible duration: Table IV at T = 0.9 s (its minimum time is 0.96 s); at T = 1 s
    # (feasible on 24 intervals only) a plan
    one = plan_row("table4 T = 1 s", planners["auto"], oracle, t4, 1.0, zero, problem="table4",
                   solver="auto", backend="in-memory")  # fmt: skip
    rows.append(one)
    checks.append(["Table IV at T = 1 s (minimum time 0.96 s on 24 intervals) plans",
                   "a plan, independently checked",
                   f"{bool(one['planner_success'] and one.get('independent_ok'))} in"
                   f" {one['time_s']:.2f} s ({one['result'].winner})",
                   verdict(bool(one["planner_success"] and one.get("independent_ok")))])
    fail_t, sugg, after = [], None, None
    for _ in range(3):
        r = plan_row("table4 T = 0.9 s", planners["auto"], oracle, t4, 0.9, zero,
                     problem="table4", solver="auto", backend="in-memory")  # fmt: skip
        res = r["result"]
        rows.append(r)
        fail_t.append(r["time_s"])
        sugg = res.suggested_duration
    s_f = bc.stats(fail_t)
    if sugg is not None:
        after = plan_row("table4 at the suggested duration", planners["auto"], oracle, t4, sugg,
                         zero, problem="table4", solver="auto", backend="in-memory")  # fmt: skip
        rows.append(after)
    failed = not any(r["planner_success"] for r in rows if r["part"] == "table4 T = 0.9 s")
    plans_there = after is not None and after["planner_success"] and after.get("independent_ok")
    checks.append(["Table IV at T = 0.9 s: time to the failure (median of 3)", "≤ 1 s",
                   f"{s_f['median']:.2f} s (max {s_f['max']:.2f}); failed: {failed}; suggested"
                   f" {cs.num(sugg, '.3f')} s, plans there: {bool(plans_there)}"
                   + ("" if after is None else f" ({after['time_s'] * 1e3:.0f} ms)"),
                   verdict(s_f["max"] <= 1.0 and failed and bool(plans_there))])  # fmt: skip

    # 7. false successes
    fs = [r for r in rows if r.get("false_success")]
    nsucc = sum(bool(r["planner_success"]) for r in rows)
    checks.append([f"false successes (of {nsucc} reported successes, all parts)", "0",
                   str(len(fs)), verdict(not fs)])  # fmt: skip

    elapsed = time.perf_counter() - t_run
    L = ["# Fast-core benchmark", "", bc.SHARED, "", yardstick.line(yard), "",
         f"Table IV default in memory {t4_time * 1e3:.1f} ms = {t4_time / yard:.3f} Y (target"
         " 0.05 Y); every time below divided by Y compares across machines.", ""]
    L += cs.md_table(["machine", ""], [[k, v] for k, v in header]) + [""]
    cfg = [("seed", a.seed), ("Table IV plans per solver", a.runs),
           ("witnessed targets", f"IRB-120 {a.n}; UR5, Panda {a.n_other} each (T = 2 s, q* in 80 %"
            " of the range, |q̇*| ≤ 0.1 v_max; from rest at q = 0, the Panda at robot.home)"),
           ("times", "wall clock around Planner.plan (dense verification included), one Planner"
            " per robot built before timing"),
           ("independent check", "1 kHz + knots, Pinocchio torques and FK (tool included), start"
            " state, every limit"), ("elapsed [s]", f"{elapsed:.0f}")]  # fmt: skip
    L += cs.md_table(["run", ""], [[k, str(v)] for k, v in cfg]) + [""]
    L += ["## Targets", ""]
    L += cs.md_table(["target", "goal", "measured", "verdict"], checks) + [""]
    L += ["## Witnessed targets per robot", ""]
    tab = []
    for rname, (got, st) in per_robot.items():
        s = bc.stats([r["time_s"] for r in got])
        tab.append([rname, f"{sum(r['planner_success'] for r in got)}/{len(got)}",
                    str(sum(bool(r.get('independent_ok')) for r in got)),
                    f"{st.get('kept', '?')}/{st.get('draws', '?')}",
                    f"{s['median'] * 1e3:.1f}", f"{s['p95'] * 1e3:.1f}", f"{s['max'] * 1e3:.0f}",
                    f"{s['median'] / t4_time:.1f}", f"{s['p95'] / t4_time:.1f}",
                    f"{s['max'] / t4_time:.1f}"])  # fmt: skip
    L += cs.md_table(
        [
            "robot",
            "success",
            "independent ok",
            "witness draws kept",
            "median [ms]",
            "p95 [ms]",
            "max [ms]",
            "median / T4",
            "p95 / T4",
            "max / T4",
        ],
        tab,
    )
    fails = [r for r in rows if r["part"] == "witnessed" and not r["planner_success"]]
    if fails:
        L += ["", "Failures:", ""] + [f"- {r['robot']}/{r['problem']}: {r['status']}"
                                      for r in fails]  # fmt: skip
    L += ["", f"T4 = the Table IV default median in memory, {t4_time * 1e3:.1f} ms, this run."]
    cs.atomic_write(a.out / "bench_fastcore.md", "\n".join(L) + "\n")
    cs.atomic_write(a.out / "bench_fastcore.csv", cs.csv_text(rows, COLUMNS))
    print("\n".join(cs.md_table(["target", "goal", "measured", "verdict"], checks)))
    print(f"wrote {a.out / 'bench_fastcore.md'} ({elapsed:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
