"""Minimum time on the paper's Table IV: duration="min" against plain bisection, in one process.

    python benchmarks/bench_mintime.py [--runs 5] [--n 10]

Table IV (IRB-120, start and target of the paper, full pose and twist). For each method: T*,
the median wall time over --runs (each run a fresh plan call; built problems are cached
after a warm-up run), T* checked independently by Pinocchio on a 1 kHz grid (torque,
velocity) and whether a plain plan at 0.98·T* and at 0.97·T* on the same intervals fails.

- duration="min" (the library: bracketing at k = 6, then the free-time SQP on 24 intervals);
- the same search forced to bisect (casadi_interp.planning.duration.bisect_min_time) at k = 6;
- plain bisection of [0.3 s, 2 s] with full default plans, at k = 6 and at k = 24 (the
  baseline, implemented here), to 1 % or 5 ms.

Then --n witnessed random targets per robot (IRB-120 from q = 0, UR5 from home; full pose and
twist, seed 0): T*, the time of duration="min", and whether a plain plan (the full planner) on
T*'s intervals still plans at 0.98·T* and at 0.99·T* (it should not: T* within 1 %).

Issue #12's target: T* <= 1.0 s "in about a second" (Drake's trajectory optimisation found
0.933 s in 11–116 s, 1.03× over its torque limit between samples).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))
import yardstick  # noqa: E402
from bench_common import floor_start  # noqa: E402
from random_targets import witnessed_targets  # noqa: E402

import casadi_interp as ci  # noqa: E402
from casadi_interp.planning import duration  # noqa: E402
from casadi_interp.planning.inputs import make_case  # noqa: E402


def pin_ratios(robot, res) -> tuple[float, float]:
    """Max |τ|/τ_max and |q̇|/v_max on a 1 kHz grid, torques by Pinocchio (independent)."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from oracles import PinIRB120  # the test oracle: Pinocchio built from the DH table

    T = res.problem["duration"]
    S = res.trajectory.sample(np.linspace(0.0, T, int(T * 1000) + 1))
    pin = PinIRB120()
    tau = np.array([pin.rnea(s[0], s[1], s[2]) for s in S])
    return (float(np.max(np.abs(tau) / robot.tau_max)),
            float(np.max(np.abs(S[:, 1]) / robot.v_max)))  # fmt: skip


def plain_bisection(robot, target, intervals, lo=0.3, hi=2.0):
    """The baseline: bisect [lo, hi] with full plans until hi - lo <= max(1 % lo, 5 ms)."""
    planner = ci.Planner(robot, intervals=intervals)
    best = None
    while hi - lo > max(0.01 * lo, 0.005):
        mid = 0.5 * (lo + hi)
        res = planner.plan(target, mid, raise_on_failure=False)
        if res.success:
            hi, best = mid, res
        else:
            lo = mid
    return best if best is not None else planner.plan(target, hi, raise_on_failure=False)


def forced_bisection(robot, target):
    planner = ci.Planner(robot)
    case = make_case(robot, planner.spec, False, target, "min", None, None, (), "free", (),
                     False, False, 0.01, None, (), 10.0)  # fmt: skip
    return duration.bisect_min_time(planner, case, 10.0, time.perf_counter(), False)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--n", type=int, default=10, help="random cases per robot")
    a = ap.parse_args(argv)
    robot, target = ci.load_robot("irb120"), ci.paper_target()
    yard = yardstick.measure()
    print(yardstick.line(yard), flush=True)
    methods = {
        'duration="min"': lambda: ci.plan(robot, target, "min", raise_on_failure=False),
        "bisect_min_time, k = 6": lambda: forced_bisection(robot, target),
        "plain bisection, k = 6": lambda: plain_bisection(robot, target, 6),
        "plain bisection, k = 24": lambda: plain_bisection(robot, target, 24),
    }
    rows, base = [], None
    for name, fn in methods.items():
        fn()  # warm-up: builds the problems once
        times, res = [], None
        for _ in range(a.runs):
            t0 = time.perf_counter()
            res = fn()
            times.append(time.perf_counter() - t0)
        med = statistics.median(times)
        base = med if base is None else base
        T, k = res.problem["duration"], res.problem["intervals"]
        tau, vel = pin_ratios(robot, res)
        short = ci.plan(robot, target, 0.98 * T, intervals=k, raise_on_failure=False)
        short97 = ci.plan(robot, target, 0.97 * T, intervals=k, raise_on_failure=False)
        rows.append((name, res.success, T, k, med, med / base, tau, vel, not short.success))
        print(f"{name:26s} ok {res.success!s:5s} T* {T:.4f} s  k {k:2d}  median {med:6.2f} s"
              f" = {med / yard:.2f} Y ({med / base:4.1f}× duration=\"min\")  max τ/τmax {tau:.4f}"
              f"  max q̇/vmax {vel:.4f}  plan at 0.98 T* fails: {not short.success}, at 0.97 T*:"
              f" {not short97.success}", flush=True)
    for name in ("irb120", "ur5"):
        random_cases(ci.load_robot(name), a.n)
    return 0


def random_cases(robot, n: int) -> None:
    q0 = floor_start(robot, 0.01)
    planner = ci.Planner(robot)
    times, Ts, still = [], [], {0.98: 0, 0.99: 0}
    for tg, _, _ in witnessed_targets(robot, n, seed=0, start=q0):
        t0 = time.perf_counter()
        res = planner.plan(tg, "min", q0=q0, raise_on_failure=False)
        times.append(time.perf_counter() - t0)
        T, k = res.problem["duration"], res.problem["intervals"]
        Ts.append(T)
        for f in still:
            still[f] += ci.plan(robot, tg, f * T, q0=q0, intervals=k,
                                raise_on_failure=False).success  # fmt: skip
    print(f"{robot.name}: {n} random cases, T* median {np.median(Ts):.3f} s (range"
          f" {min(Ts):.2f}–{max(Ts):.2f}); duration=\"min\" median {np.median(times):.2f} s,"
          f" p95 {np.percentile(times, 95):.2f} s, max {max(times):.2f} s; a plain plan still"
          f" plans at 0.98·T* on {still[0.98]}/{n}, at 0.99·T* on {still[0.99]}/{n}", flush=True)


if __name__ == "__main__":
    raise SystemExit(main())
