"""Re-planning from mid-motion: success and time per plan on moving starts.

    python benchmarks/bench_replan.py [--n 20] [--out DIR]

Each case (irb120, ur5, panda in turn): witnessed targets from ``robot.home``
(random_targets); a first plan to one of them in 2 s; its state (q, q̇, q̈, q⃛) at a time in
0.6–1.2 s is the start of a second plan to another target at a duration in 1.2–2.0 s. Every
success is re-checked here on 5000 points (q, q̇, q̈, q⃛ and the torques against the limits,
the pose and twist at T), and its start against the state it was given. Prints one line per
case and the success count and median time per plan; ``--out``: a CSV of the cases.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from random_targets import witnessed_targets  # noqa: E402

import casadi_interp as ci  # noqa: E402

ROBOTS = ("irb120", "ur5", "panda")
MID_TIMES = (0.6, 0.9, 1.2)
DURATIONS = (1.2, 1.3, 1.5, 2.0)


def cases(n: int) -> list[tuple[ci.Robot, ci.Target, np.ndarray, float, str]]:
    """``n`` moving-start cases (robot, target, start (order, dof), T [s], label), seeded."""
    out = []
    robots = {name: ci.load_robot(name) for name in ROBOTS}
    firsts: dict[str, list] = {}
    for i in range(n):
        name = ROBOTS[i % len(ROBOTS)]
        r = robots[name]
        if name not in firsts:
            tg = witnessed_targets(r, 14, seed=11, start=r.home)
            firsts[name] = [t for t, _, _ in tg]
        tg = firsts[name]
        j = i // len(ROBOTS)
        first = ci.plan(r, tg[j % 7], 2.0, q0=r.home, raise_on_failure=False)
        if not first.success:
            continue
        t_mid = MID_TIMES[j % len(MID_TIMES)]
        T = DURATIONS[j % len(DURATIONS)]
        start = first.trajectory.state(t_mid)
        out.append((r, tg[7 + j % 7], start, T, f"{name} #{j} mid {t_mid} T {T}"))
    return out


def honest(res: ci.PlanResult, robot: ci.Robot, target: ci.Target, start: np.ndarray,
           n: int = 5000, rtol: float = 1e-3) -> str:  # fmt: skip
    """"" if ``res``'s trajectory meets every limit on ``n`` points, starts at ``start`` and
    reaches ``target``'s pose and twist at T (1 mm, 1 mrad, 1e-3); else what fails."""
    tr = res.trajectory
    t = np.linspace(0.0, tr.duration, n)
    S = tr.sample(t)
    lim = robot.limits
    bad = []
    if np.any(S[:, 0] > robot.q_max * (1 + rtol) + rtol) or np.any(
            S[:, 0] < robot.q_min * (1 + rtol) - rtol):  # fmt: skip
        bad.append("position")
    for name, k, cap in (("velocity", 1, robot.v_max), ("acceleration", 2, lim.a_max),
                         ("jerk", 3, lim.j_max)):  # fmt: skip
        if k < S.shape[1] and np.any(np.abs(S[:, k]) > cap * (1 + rtol)):
            bad.append(name)
    if np.any(np.abs(tr.torques(t)) > robot.tau_max * (1 + rtol)):
        bad.append("torque")
    s0 = tr.state(0.0)
    if np.abs(s0 - start).max() > 1e-9 * (1 + np.abs(start).max()):
        bad.append("start")
    end = tr.state(tr.duration)
    F = robot.fk(end[0])
    if np.linalg.norm(F[:3, 3] - target.position) > 1e-3:
        bad.append("target position")
    R = F[:3, :3].T @ target.orientation
    if np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)) > 1e-3:
        bad.append("target orientation")
    tw = np.r_[target.linear_velocity, target.angular_velocity]
    if np.linalg.norm(robot.twist(end[0], end[1]) - tw) > 1e-3:
        bad.append("target twist")
    return ", ".join(bad)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=20)
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args(argv)
    rows = []
    for r, target, start, T, label in cases(a.n):
        t0 = time.perf_counter()
        res = ci.plan(r, target, T, start=start, raise_on_failure=False)
        dt = time.perf_counter() - t0
        why = honest(res, r, target, start) if res.success else ""
        rows.append({"case": label, "success": res.success, "honest": res.success and not why,
                     "status": res.status, "winner": res.winner or "",
                     "intervals": res.controls.shape[0], "time_s": dt})  # fmt: skip
        print(f"{label:28s} {res.status:20s} {res.winner or '-':28s} k={res.controls.shape[0]:2d}"
              f" {dt:6.2f} s {('NOT HONEST: ' + why) if why else ''}", flush=True)
    ok = sum(r["honest"] for r in rows)
    false = sum(r["success"] and not r["honest"] for r in rows)
    times = np.array([r["time_s"] for r in rows])
    print(f"planned {ok}/{len(rows)} (false successes {false}); time per plan median"
          f" {np.median(times):.3f} s, of the successes"
          f" {np.median([r['time_s'] for r in rows if r['honest']] or [np.nan]):.3f} s,"
          f" max {times.max():.2f} s")  # fmt: skip
    if a.out is not None:
        with open(a.out, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return 0 if false == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
