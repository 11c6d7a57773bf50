"""The generated C planner (ci_plan, through ctypes) against the Python planner, in one run.

    python benchmarks/bench_cplan.py [--reps 200] [--targets 50] [--out benchmarks/results]

Table IV (IRB-120, T = 2 s, from rest): the C plan time, median / p95 over --reps calls; the
random targets (FK of a random in-limit q with the twist of a random |q̇| ≤ 0.3 rad/s, seeds
0..N-1; the tests' set): one C plan per target timed as the median of 5 calls, and the same
targets with the Python planner (solver "sqp", its full plan() and the C planner's stopping
rule, ``reference_plan``). Writes bench_cplan.csv and bench_cplan.md. Targets: Table IV
≤ 2 ms per plan, 95 % of random targets ≤ 5 ms.

Then ``codegen=True`` in this process (solvers/native.py: the same C, compiled into a fresh cache,
loaded by ctypes, judged by verify.check) against the in-memory planner, interleaved: Table IV
(median of --inproc-reps plans each) and --inproc-targets witnessed random targets
(benchmarks/random_targets.py, seed 0; one plan each), medians and ratios, the first build (a
fresh cache: Planner(codegen=True) and its first plan, of which the C planner's compile), what a
compiled Table IV plan spends where (ci_plan_p with its dense check, the Trajectory,
verify.goals_only, the rest), and a yardstick of issue #21: one plain warm Ipopt solve of Table
IV's reach NLP (CasADi defaults).
Targets: Table IV with codegen=True ≤ 2.5 ms and ≥ 5x faster than in memory, the same controls
as the standalone C planner.

    python benchmarks/bench_cplan.py --families "position,via q" [--n 200]

runs only the task families instead (benchmarks/random_tasks.py, seeds 0..n-1, a family name or
a GROUPS letter): per family the C planner codegen=True loads (ci_plan_p, median of 3 calls)
against the Python SQP under the same rule (reference_case, one call): the same success (by C's
own dense check, and by verify.check of the C controls as codegen=True judges them), the
controls' agreement (max |ΔU| / (1 + max |U|)) and the objectives' where both plan, median
times. Writes bench_cplan_families.csv.

    python benchmarks/bench_cplan.py --table4 [--reps 200]

the quick mode: codegen=True on Table IV only (no standalone build, no random targets, no
yardstick; the C planner from $CASADI_INTERP_CACHE when set, else compiled into a fresh cache):
in memory and codegen=True interleaved, codegen=True back to back, ci_plan_p alone interleaved
with codegen=True (the Python around it: the median of each pair's difference), and what
codegen=True runs there, piece by piece.

    python benchmarks/bench_cplan.py --tasks-inproc [--reps 5]

plans one task of each GROUPS structure with Planner(codegen=True) and in memory, interleaved
(after a warm-up plan each), and prints the medians, their ratio and the controls' agreement.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import yardstick  # noqa: E402
from random_targets import witnessed_targets  # noqa: E402
from random_tasks import GROUPS, combined  # noqa: E402

import casadi_interp as ci  # noqa: E402
from casadi_interp import codegen  # noqa: E402
from casadi_interp.check import verify  # noqa: E402
from casadi_interp.codegen.cplan import reference_case, reference_plan, task_case  # noqa: E402
from casadi_interp.compiled import cache
from casadi_interp.motion.trajectory import Trajectory  # noqa: E402
from casadi_interp.nlp.spec import ProblemSpec  # noqa: E402
from casadi_interp.solvers import native  # noqa: E402
from casadi_interp.solvers.cplan_ctypes import CPlanner  # noqa: E402

CFLAGS = ["-std=c99", "-O2", "-fPIC", "-shared"]


def random_target(robot, seed):
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.q_min, robot.q_max)
    tw = robot.twist(q, rng.uniform(-0.3, 0.3, robot.dof))
    return ci.Target.from_pose(robot.fk(q), tw[:3], tw[3:])


def timed(fn, reps):
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        r = fn()
        out.append(time.perf_counter() - t0)
    return r, np.array(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=200)
    ap.add_argument("--targets", type=int, default=50)
    ap.add_argument("--inproc-reps", type=int, default=30)
    ap.add_argument("--inproc-targets", type=int, default=40)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results"))
    ap.add_argument("--families", default="", help="comma-separated task families or groups")
    ap.add_argument("--n", type=int, default=200, help="seeds per family (--families)")
    ap.add_argument("--tasks-inproc", action="store_true",
                    help="codegen=True vs in memory on one task of each GROUPS structure")
    ap.add_argument("--table4", action="store_true",
                    help="quick: codegen=True on Table IV only, vs in memory, piece by piece")
    a = ap.parse_args(argv)
    robot, X0, T = ci.load_robot("irb120"), np.zeros((4, 6)), 2.0
    if a.table4:
        return table4(robot, a.reps)
    if a.families:
        return families(robot, [f.strip() for f in a.families.split(",")], a.n, Path(a.out))
    if a.tasks_inproc:
        return tasks_inproc(robot, a.reps if a.reps != 200 else 5)
    res = ci.plan(robot, ci.paper_target(), T, q0=np.zeros(6), solver="sqp")
    tmp = Path(tempfile.mkdtemp(prefix="bench-cplan-"))
    codegen.generate(res, tmp, planner=True)
    src = ["casadi_interp_plan.c", "casadi_interp_plan_fns.c"]
    subprocess.run(["gcc", *CFLAGS, *src, "-o", "libplan.so", "-lm"], cwd=tmp, check=True)
    cp = CPlanner(tmp / "libplan.so", 6, 4, 6)
    py = ci.Planner(robot, solver="sqp")
    tgt4 = cp.c_target(ci.paper_target())
    cp.plan(tgt4, X0, T)
    (code4, _, info4), t4 = timed(lambda: cp.plan(tgt4, X0, T), a.reps)
    _, p4 = timed(lambda: py.plan(ci.paper_target(), T, q0=np.zeros(6)), 10)
    rows = []
    for s in range(a.targets):
        tg = random_target(robot, s)
        ct = cp.c_target(tg)
        (code, _, info), tc = timed(lambda ct=ct: cp.plan(ct, X0, T), 5)
        (ok_ref, _), tr = timed(lambda tg=tg: reference_plan(py, tg, T, X0), 1)
        r, tp = timed(lambda tg=tg: py.plan(tg, T, q0=np.zeros(6), raise_on_failure=False), 1)
        rows.append({"seed": s, "c_code": code, "c_ms": 1e3 * np.median(tc),
                     "c_iterations": info["iterations"], "python_same_rule_ok": ok_ref,
                     "python_same_rule_ms": 1e3 * tr[0], "python_plan_ok": r.success,
                     "python_plan_ms": 1e3 * tp[0]})  # fmt: skip
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "bench_cplan.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    cms = np.array([r["c_ms"] for r in rows])
    pms = np.array([r["python_plan_ms"] for r in rows])
    rms = np.array([r["python_same_rule_ms"] for r in rows])
    c_ok = sum(r["c_code"] == 0 for r in rows)
    agree = sum((r["c_code"] == 0) == r["python_same_rule_ok"] for r in rows)

    def q(x, p):
        return float(np.percentile(x, p))

    md = [
        "# C planner (ci_plan) vs Python planner",
        "",
        f"Machine: {platform.machine()}, {platform.processor() or platform.platform()};"
        f" Python {platform.python_version()}; gcc {' '.join(CFLAGS[:2])}.",
        "",
        "| case | C median [ms] | C p95 [ms] | C worst [ms] | Python plan() median [ms] | ratio |",
        "|---|---|---|---|---|---|",
        f"| Table IV ({a.reps} reps, code {code4}, {info4['iterations']} SQP iterations) |"
        f" {1e3 * np.median(t4):.3f} | {1e3 * q(t4, 95):.3f} | {1e3 * t4.max():.3f} |"
        f" {1e3 * np.median(p4):.1f} | {np.median(p4) / np.median(t4):.0f}x |",
        f"| {a.targets} random targets (median of 5 calls each) | {np.median(cms):.3f} |"
        f" {q(cms, 95):.3f} | {cms.max():.3f} | {np.median(pms):.1f} |"
        f" {np.median(pms) / np.median(cms):.0f}x |",
        "",
        f"C plans per second: Table IV {1 / np.median(t4):.0f}, random targets (median)"
        f" {1e3 / np.median(cms):.0f}.",
        f"Random targets: C succeeded on {c_ok}/{a.targets}; the Python planner's same rule"
        f" (stage 1, steered reach SQP, dense check) on"
        f" {sum(r['python_same_rule_ok'] for r in rows)} (median"
        f" {np.median(rms):.1f} ms), agreeing with C on {agree}/{a.targets};"
        f" the full Python plan() (with its fallbacks) on"
        f" {sum(r['python_plan_ok'] for r in rows)}.",
        f"Share of random targets planned in C within 5 ms: {np.mean(cms <= 5.0):.0%};"
        f" Table IV within 2 ms: {'yes' if np.median(t4) <= 2e-3 else 'no'} (median).",
    ]
    md += inprocess(robot, cp, a.inproc_reps, a.inproc_targets)
    (out / "bench_cplan.md").write_text("\n".join(md) + "\n")
    print("\n".join(md))
    return 0


def inprocess(robot, standalone: CPlanner, reps: int, n_targets: int) -> list[str]:
    """codegen=True (the C planner in this process) against the in-memory planner."""
    T, q0, tgt = 2.0, np.zeros(6), ci.paper_target()
    os.environ[cache.CACHE_ENV] = tempfile.mkdtemp(prefix="bench-cplan-cache-")
    native.forget()
    c0 = cache.stats["compile_time"]
    t0 = time.perf_counter()
    comp = ci.Planner(robot, codegen=True)
    first = comp.plan(tgt, T, q0=q0)
    first_s = time.perf_counter() - t0
    gcc_s = cache.stats["compile_time"] - c0
    c_planner = native.compiled_planner(robot, ProblemSpec())
    man = json.loads((c_planner.path.parent / "manifest.json").read_text())
    mem = ci.Planner(robot)
    mem.plan(tgt, T, q0=q0)
    tm, tc = [], []
    for _ in range(reps):  # interleaved: the machine's load hits both alike
        rm, t = timed(lambda: mem.plan(tgt, T, q0=q0), 1)
        tm.append(t[0])
        rc, t = timed(lambda: comp.plan(tgt, T, q0=q0), 1)
        tc.append(t[0])
    # back to back (a caller planning with codegen=True only): no in-memory plan between
    # evicts the compiled plan's working set from the caches
    _, tb = timed(lambda: comp.plan(tgt, T, q0=q0), reps)
    _, U_alone, _ = standalone.plan(tgt, np.zeros((4, 6)), T)
    same_alone = float(np.abs(rc.controls - U_alone).max())
    diff_mem = float(np.abs(rc.controls - rm.controls).max())
    # where a compiled Table IV plan spends its time
    X0 = np.zeros((4, 6))
    (_, U, _), t_c = timed(lambda: c_planner.plan(tgt, X0, T), reps)
    # what codegen=True runs on Table IV (no workspace, no path constraints): ci_plan_p with
    # the C's dense check, then the goals by verify.goals_only (verify.check decides only a
    # task with them, after ci_plan_p without the dense check)
    p4 = comp._build(ProblemSpec(), "sqp").problem.parameters(X0, tgt, T, (), None, None)
    (_, U_d, info_d), t_d = timed(lambda: c_planner.plan_p(p4), reps)
    (_, U_p, _), t_p = timed(lambda: c_planner.plan_p(p4, dense_check=False), reps)
    assert np.array_equal(U_p, U) and np.array_equal(U_d, U), "ci_plan_p planned otherwise"
    traj, t_traj = timed(lambda: Trajectory(T, X0, U, robot=robot), reps)
    ratios = {k: info_d[f"max_ratio_{k}"]
              for k in ("position", "velocity", "acceleration", "jerk", "torque")}
    _, t_goal = timed(lambda: verify.goals_only(traj, robot, tgt, ratios,
                                                info_d["dense_samples"]), reps)  # fmt: skip
    _, t_chk = timed(lambda: verify.check(traj, robot, tgt), reps)
    rows, same, by_c = [], 0, 0
    for target, _, _ in witnessed_targets(robot, n_targets, 0):
        a, t_a = timed(lambda g=target: mem.plan(g, T, q0=q0, raise_on_failure=False), 1)
        b, t_b = timed(lambda g=target: comp.plan(g, T, q0=q0, raise_on_failure=False), 1)
        rows.append((t_a[0], t_b[0]))
        same += a.status == b.status
        by_c += b.attempts[0].solver == "c" and b.attempts[0].success
    ra, rb = np.array(rows).T
    yard = yardstick.measure()
    med = np.median
    t4m, t4c = med(tm), med(tc)
    return [
        "",
        "## codegen=True in process (the C planner through ctypes) vs in memory",
        "",
        f"First build on an empty cache: {first_s:.1f} s (Planner(codegen=True) and its first"
        f" Table IV plan: the C planner compiled in {man['compile_time']:.1f} s, all gcc"
        f" {gcc_s:.1f} s; first plan by {first.attempts[0].solver!r}).",
        "",
        "| case | in memory median [ms] | codegen=True median [ms] | in memory / codegen |",
        "|---|---|---|---|",
        f"| Table IV ({reps} interleaved plans each) | {1e3 * t4m:.2f} | {1e3 * t4c:.2f} |"
        f" {t4m / t4c:.1f}x |",
        f"| Table IV, codegen=True back to back ({reps} plans) | | {1e3 * med(tb):.2f} |"
        f" {t4m / med(tb):.1f}x |",
        f"| {n_targets} witnessed random targets (1 plan each) | {1e3 * med(ra):.2f} |"
        f" {1e3 * med(rb):.2f} | {med(ra) / med(rb):.1f}x (per target median"
        f" {med(ra / rb):.1f}x) |",
        "",
        f"Table IV controls: codegen=True vs the standalone C planner (-O2 build of the same"
        f" sources) max |dU| = {same_alone:.1e}; vs in memory {diff_mem:.1e}. Random targets:"
        f" same status {same}/{n_targets}, planned by the C attempt {by_c}/{n_targets}.",
        f"A compiled Table IV plan (median of {reps} each, back to back): ci_plan_p with the"
        f" C's dense check (what codegen=True runs here) {1e3 * med(t_d):.2f} ms (without it"
        f" {1e3 * med(t_p):.2f} ms; ci_plan {1e3 * med(t_c):.2f} ms), Trajectory"
        f" {1e3 * med(t_traj):.2f} ms, verify.goals_only {1e3 * med(t_goal):.2f} ms"
        f" (verify.check, which a task with a workspace or path constraints runs instead:"
        f" {1e3 * med(t_chk):.2f} ms); the rest of an interleaved Planner.plan"
        f" {1e3 * (t4c - med(t_d) - med(t_traj) - med(t_goal)):.2f} ms, back to back"
        f" {1e3 * (med(tb) - med(t_d) - med(t_traj) - med(t_goal)):.2f} ms"
        " (case, parameters, result, loss and objective, and the caches refilled after"
        " the other plan).",
        f"Yardstick (benchmarks/yardstick.py: plain warm Ipopt on the frozen Table IV reach"
        f" NLP): {1e3 * yard:.0f} ms;"
        f" codegen=True Table IV = {t4c / yard:.4f} of it (target 2 ms / 200 ms = 0.01),"
        f" ci_plan alone {med(t_c) / yard:.4f} (target 0.0075).",
        f"Targets: Table IV codegen=True <= 2.5 ms: {'met' if t4c <= 2.5e-3 else 'NOT met'}"
        f" ({1e3 * t4c:.2f} ms); >= 5x in memory: {'met' if t4m / t4c >= 5 else 'NOT met'}"
        f" ({t4m / t4c:.1f}x).",
    ]


def table4(robot, reps: int) -> int:
    """codegen=True on Table IV alone (--table4): the figures of issue #21 in a few seconds."""
    if not os.environ.get(cache.CACHE_ENV):
        os.environ[cache.CACHE_ENV] = tempfile.mkdtemp(prefix="bench-cplan-cache-")
    native.forget()
    T, q0, X0, tgt = 2.0, np.zeros(6), np.zeros((4, 6)), ci.paper_target()
    comp, mem = ci.Planner(robot, codegen=True), ci.Planner(robot)
    rc, rm = comp.plan(tgt, T, q0=q0), mem.plan(tgt, T, q0=q0)
    c_planner = native.compiled_planner(robot, ProblemSpec())
    p4 = comp._build(ProblemSpec(), "sqp").problem.parameters(X0, tgt, T, (), None, None)
    tm, tc, tp, tq = [], [], [], []
    for _ in range(reps):  # interleaved: the machine's load hits all alike
        tm.append(timed(lambda: mem.plan(tgt, T, q0=q0), 1)[1][0])
        tc.append(timed(lambda: comp.plan(tgt, T, q0=q0), 1)[1][0])
        tp.append(timed(lambda: c_planner.plan_p(p4), 1)[1][0])
        tq.append(timed(lambda: comp.plan(tgt, T, q0=q0), 1)[1][0])
    tm, tc, tp, tq = map(np.array, (tm, tc, tp, tq))
    rf, tf = timed(lambda: ci.plan(robot, tgt, T, q0=q0, codegen=True), reps)
    _, tb = timed(lambda: comp.plan(tgt, T, q0=q0), reps)
    (_, U, info), t_d = timed(lambda: c_planner.plan_p(p4), reps)
    _, t_p = timed(lambda: c_planner.plan_p(p4, dense_check=False), reps)
    traj, t_traj = timed(lambda: Trajectory(T, X0, U, robot=robot), reps)
    ratios = {k: info[f"max_ratio_{k}"]
              for k in ("position", "velocity", "acceleration", "jerk", "torque")}
    _, t_goal = timed(lambda: verify.goals_only(traj, robot, tgt, ratios,
                                                info["dense_samples"]), reps)  # fmt: skip
    med = np.median
    same = np.array_equal(rc.controls, U) and np.array_equal(rf.controls, U)
    print(f"Table IV, codegen=True ({reps} plans each; solver of the first attempt"
          f" {rc.attempts[0].solver!r}, winner {rc.winner!r}):")
    print(f"  interleaved: in memory {1e3 * med(tm):.2f} ms, codegen=True {1e3 * med(tc):.2f} ms"
          f" -> {med(tm) / med(tc):.1f}x")
    print(f"  codegen=True back to back {1e3 * med(tb):.2f} ms ({med(tm) / med(tb):.1f}x),"
          f" ci.plan(..., codegen=True) back to back {1e3 * med(tf):.2f} ms")
    print(f"  ci_plan_p alone (interleaved) {1e3 * med(tp):.3f} ms; the Python around it in a"
          f" plan: {1e3 * med(tq - tp):.3f} ms (median of each pair's difference)")
    print(f"  pieces back to back: ci_plan_p {1e3 * med(t_d):.3f} ms (without its dense check"
          f" {1e3 * med(t_p):.3f}), Trajectory {1e3 * med(t_traj):.3f}, verify.goals_only"
          f" {1e3 * med(t_goal):.3f}")
    print(f"  controls: codegen=True = ci_plan_p bit for bit: {same}; vs in memory max |dU| ="
          f" {float(np.abs(rc.controls - rm.controls).max()):.1e}")
    print(f"  targets: <= 2 ms {'met' if med(tc) <= 2e-3 else 'NOT met'}, >= 5x"
          f" {'met' if med(tm) / med(tc) >= 5 else 'NOT met'}")
    return 0


def tasks_inproc(robot, reps: int) -> int:
    """Planner(codegen=True) against the in-memory planner on one task per GROUPS structure."""
    os.environ[cache.CACHE_ENV] = tempfile.mkdtemp(prefix="bench-cplan-cache-")
    native.forget()
    comp, mem, X0 = ci.Planner(robot, codegen=True), ci.Planner(robot), np.zeros((4, 6))
    for grp, seed in (("A", 0), ("B", 0), ("C", 2), ("D", 2), ("E", 0), ("F", 1)):
        goal, kw = combined(robot, grp, seed)
        comp.plan(goal, 2.0, start=X0, **kw)  # the compile and the builds
        mem.plan(goal, 2.0, start=X0, **kw)
        tc, tm = [], []
        for _ in range(reps):
            a, t = timed(lambda g=goal, k=kw: comp.plan(g, 2.0, start=X0, **k), 1)
            tc.append(t[0])
            b, t = timed(lambda g=goal, k=kw: mem.plan(g, 2.0, start=X0, **k), 1)
            tm.append(t[0])
        d = np.abs(a.controls - b.controls).max() / (1 + np.abs(b.controls).max())
        print(f"group {grp} ({', '.join(GROUPS[grp])}) seed {seed}: codegen=True"
              f" {1e3 * np.median(tc):.1f} ms (first attempt {a.attempts[0].solver!r}, success"
              f" {a.success}), in memory {1e3 * np.median(tm):.1f} ms, ratio"
              f" {np.median(tm) / np.median(tc):.1f}x, controls rel. diff {d:.1e}")  # fmt: skip
    return 0


def families(robot, names, n: int, out: Path) -> int:
    """C (ci_plan_p, the codegen=True library) vs the Python SQP under the same rule, per task
    family, on seeds 0..n-1; the printed lines and their totals also go to
    ``bench_cplan_families.md``."""
    os.environ[cache.CACHE_ENV] = tempfile.mkdtemp(prefix="bench-cplan-cache-")
    native.forget()
    py, X0, T = ci.Planner(robot, solver="sqp"), np.zeros((4, 6)), 2.0
    rows, lines = [], [f"# C planner vs Python SQP (same rule) per task family, seeds 0..{n - 1}",
                       "", f"Machine: {platform.machine()}, {platform.processor() or ''};"
                       f" Python {platform.python_version()}.", ""]  # fmt: skip
    for fam in names:
        def case(s, fam=fam):
            goal, kw = combined(robot, fam, s)
            return task_case(py, goal, T, X0, **kw)

        c0 = case(0)
        t0 = time.perf_counter()
        cp = native.compiled_planner(robot, c0.spec)
        compile_s = time.perf_counter() - t0
        built = py._build(c0.spec, "sqp")
        fr = []
        for s in range(n):
            cs = case(s)
            p = cs.params(built)
            (code, U, _), tc = timed(lambda p=p, cp=cp: cp.plan_p(p), 3)
            (ok, Up), tp = timed(lambda cs=cs: reference_case(py, cs), 1)
            judged = cs.check(Trajectory(cs.T, cs.X0, U, robot=robot), robot).ok
            err = obj = np.nan
            if ok and code == 0:
                err = float(np.abs(U - Up).max() / (1 + np.abs(Up).max()))
                fc, fp = (built.backend.objective(V.ravel(), p) for V in (U, Up))
                obj = abs(fc - fp) / abs(fp)
            fr.append({"family": fam, "seed": s, "c_code": code, "python_ok": ok,
                       "c_by_verify_check": judged,
                       "controls_rel": err, "objective_rel": obj,
                       "c_ms": 1e3 * np.median(tc), "python_ms": 1e3 * tp[0]})  # fmt: skip
        rows += fr
        both = [r for r in fr if r["python_ok"] and r["c_code"] == 0]
        errs = np.array([r["controls_rel"] for r in both])
        objs = np.array([r["objective_rel"] for r in both])
        cms = np.array([r["c_ms"] for r in fr])
        pms = np.array([r["python_ms"] for r in fr])
        same = sum((r["c_code"] == 0) == r["python_ok"] for r in fr)
        same_v = sum(r["c_by_verify_check"] == r["python_ok"] for r in fr)
        lines.append(
            f"{fam}: same success {same}/{n} (C plans {sum(r['c_code'] == 0 for r in fr)},"
            f" Python {sum(r['python_ok'] for r in fr)}; C's controls judged by verify.check as"
            f" codegen=True does: {same_v}/{n}); both plan {len(both)}: controls"
            f" <= 1e-8 {int(np.sum(errs <= 1e-8))}, <= 1e-6 {int(np.sum(errs <= 1e-6))},"
            f" max {errs.max(initial=0):.1e}; objectives max rel diff"
            f" {objs.max(initial=0):.1e}; median C {np.median(cms):.2f} ms, Python (same"
            f" rule) {np.median(pms):.1f} ms, ratio {np.median(pms) / np.median(cms):.0f}x;"
            f" C planner compiled in {compile_s:.1f} s")  # fmt: skip
        print(lines[-1], flush=True)
    every = [r for r in rows if r["python_ok"] and r["c_code"] == 0]
    errs = np.array([r["controls_rel"] for r in every])
    objs = np.array([r["objective_rel"] for r in every])
    lines += ["", f"Totals over {len(rows)} seeds: the same success"
              f" {sum((r['c_code'] == 0) == r['python_ok'] for r in rows)} by C's own check,"
              f" {sum(r['c_by_verify_check'] == r['python_ok'] for r in rows)} by verify.check"
              f" (codegen=True's rule); both plan {len(every)}: controls <= 1e-8"
              f" {int(np.sum(errs <= 1e-8))}, <= 1e-6 {int(np.sum(errs <= 1e-6))}, max"
              f" {errs.max(initial=0):.1e}; objectives max rel diff {objs.max(initial=0):.1e}"]
    print(lines[-1], flush=True)
    out.mkdir(parents=True, exist_ok=True)
    (out / "bench_cplan_families.md").write_text("\n".join(lines) + "\n")
    with open(out / "bench_cplan_families.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return 0 if all((r["c_code"] == 0) == r["python_ok"] for r in rows) else 1


if __name__ == "__main__":
    raise SystemExit(main())
