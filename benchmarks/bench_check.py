"""The cost of the independent dense check (issue 21): ``verify.check`` and the clearance report
of one plan, against the previous (per-quantity, per-joint, 3-vector RNEA) algorithm frozen below.

    python benchmarks/bench_check.py [--runs 30] [--n 20] [--seed 0] [--out DIR]

Plans (made once): Table IV (IRB-120, ``ci.paper_target()``, T = 2 s, the default plan) and
``--n`` witnessed IRB-120 targets from rest at q = 0 (random_targets, T = 2 s). On each plan's
trajectory the new ``verify.check`` and the frozen ``old_check`` run interleaved ``--runs`` times
(their medians, and the ratio old / new per plan), after asserting that both find the same
violations, ratios and goal errors; the clearance report every result carries
(``outcome.clearance_report``) likewise against the frozen ``old_report``. Then the whole
default Table IV plan (``ci.plan``), ``--runs`` times, for scale. Prints the figures and writes
bench_check.md into ``--out``.

The baseline is a frozen copy of the library's code at cf12bfe (verify.check, robot/rnea.py,
the clearance report's link frames and rows): it exists only here, as the yardstick, and in the
tests that assert the new check decides as it did.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
if str(HERE.parent) not in sys.path:
    sys.path.insert(0, str(HERE.parent))
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

import yardstick  # noqa: E402

import casadi_interp as ci  # noqa: E402
from casadi_interp.check import verify  # noqa: E402
from casadi_interp.check.workspace import dense_check  # noqa: E402
from casadi_interp.collision import kernels  # noqa: E402
from casadi_interp.collision.smooth import obstacle_groups  # noqa: E402
from casadi_interp.planning import outcome  # noqa: E402
from casadi_interp.task.goal import goal_errors  # noqa: E402

# ---- the frozen baseline (cf12bfe) ------------------------------------------------------------


def _cross(a, b):
    a = a.reshape(3, -1) if a.ndim == 1 else a
    b = b.reshape(3, -1) if b.ndim == 1 else b
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])  # fmt: skip


def _rot(R, v):
    return (R * v[None]).sum(axis=1)


def _rot_t(R, v):
    return (R * v[:, None]).sum(axis=0)


def _joint_transform(joint, qi):
    Ro, po = joint.origin[:3, :3], joint.origin[:3, 3]
    if joint.kind == "revolute":
        a = joint.axis
        K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
        aa = np.outer(a, a)
        c, s = np.cos(qi), np.sin(qi)
        M = aa[:, :, None] + (np.eye(3) - aa)[:, :, None] * c + K[:, :, None] * s
        return np.tensordot(Ro, M, axes=(1, 0)), po[:, None]
    N = qi.shape[0]
    return np.broadcast_to(Ro[:, :, None], (3, 3, N)), po[:, None] + np.outer(Ro @ joint.axis, qi)


def old_rnea(robot, q, qd, qdd) -> np.ndarray:
    """cf12bfe's robot.rnea.inverse_dynamics: τ (N, m), 3-vector recursion over (3, N) arrays."""
    q, qd, qdd = (np.atleast_2d(np.asarray(x, float)).T for x in (q, qd, qdd))
    m, N = q.shape
    Rb = robot.base[:3, :3]
    w = np.zeros((3, N))
    dw = np.zeros((3, N))
    dv = np.repeat((-(Rb.T @ robot.gravity))[:, None], N, axis=1)
    rel, F, Nm = [], [], []
    for i, (joint, link) in enumerate(zip(robot.joints, robot.links)):
        R, p = _joint_transform(joint, q[i])
        a = joint.axis[:, None]
        dv = _rot_t(R, dv + _cross(dw, p) + _cross(w, _cross(w, p)))
        aqd = a * qd[i]
        if joint.kind == "revolute":
            w_in = _rot_t(R, w)
            w = w_in + aqd
            dw = _rot_t(R, dw) + a * qdd[i] + _cross(w_in, aqd)
        else:
            w = _rot_t(R, w)
            dw = _rot_t(R, dw)
            dv = dv + 2 * _cross(w, aqd) + a * qdd[i]
        c, Ic = link.com, link.inertia
        dvc = dv + _cross(dw, c) + _cross(w, _cross(w, c))
        F.append(link.mass * dvc)
        Nm.append(Ic @ dw + _cross(w, Ic @ w))
        rel.append((R, p))
    tau = np.empty((N, m))
    f = np.zeros((3, N))
    mo = np.zeros((3, N))
    for i in reversed(range(m)):
        c = robot.links[i].com
        if i + 1 < m:
            R1, p1 = rel[i + 1]
            f1 = _rot(R1, f)
            mo = Nm[i] + _rot(R1, mo) + _cross(c, F[i]) + _cross(p1, f1)
            f = F[i] + f1
        else:
            mo = Nm[i] + _cross(c, F[i])
            f = F[i]
        a = robot.joints[i].axis
        tau[:, i] = a @ (mo if robot.joints[i].kind == "revolute" else f)
    return tau


def old_check(traj, robot, target, points_per_interval: int = 50, rate: float = 1000.0, *,
              via: tuple = (), collision=None) -> verify.Check:  # fmt: skip
    """cf12bfe's verify.check: Horner sampling per sample, the torques by :func:`old_rnea`,
    every quantity and joint in a Python loop, the goal on the robot's CasADi FK."""
    t = traj.dense_times(points_per_interval, rate)
    S = traj.sample(t)
    qdd = S[:, 2, :] if traj.order >= 2 else np.zeros_like(S[:, 0, :])
    tau = old_rnea(robot, S[:, 0, :], S[:, 1, :], qdd)
    lim = robot.limits
    n = traj.order
    series = [("position", S[:, 0, :], lim.q_min, lim.q_max),
              ("velocity", S[:, 1, :] if n >= 1 else None, -lim.v_max, lim.v_max),
              ("acceleration", S[:, 2, :] if n >= 2 else None, -lim.a_max, lim.a_max),
              ("jerk", S[:, 3, :] if n >= 3 else None, -lim.j_max, lim.j_max),
              ("torque", tau, -lim.tau_max, lim.tau_max)]  # fmt: skip
    out, ratios = [], {}
    for name, vals, lo, hi in series:
        if vals is None:
            continue
        if name == "position":
            mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
            with np.errstate(invalid="ignore", divide="ignore"):
                r = np.where(np.isfinite(half), np.abs(vals - mid) / np.where(half > 0, half, 1), 0)
        else:
            with np.errstate(invalid="ignore", divide="ignore"):
                r = np.where(np.isfinite(hi), np.abs(vals) / hi, 0.0)
        if np.all(~np.isfinite(hi)) and np.all(~np.isfinite(lo)):
            continue
        ratios[name] = float(np.max(r))
        slack_lo = lo - verify.LIMIT_RTOL * np.abs(lo) - verify.LIMIT_ATOL
        slack_hi = hi + verify.LIMIT_RTOL * np.abs(hi) + verify.LIMIT_ATOL
        for j in range(robot.dof):
            over = np.maximum(vals[:, j] - slack_hi[j], slack_lo[j] - vals[:, j])
            i = int(np.argmax(over))
            if over[i] > 0:
                v = float(vals[i, j])
                limit = float(hi[j] if v > hi[j] else lo[j])
                out.append(verify.Violation(robot.joint_names[j], j, name, float(t[i]), v, limit))
    clear: dict = {}
    if collision is not None:
        hits, clear = dense_check(robot, collision, t, S[:, 0, :])
        out.extend(hits)
    qT, qdT = S[-1, 0, :], S[-1, 1, :]
    e = goal_errors(robot, target, qT, qdT)
    wp = []
    for w in via:
        Sw = traj.sample(w.time)[0]
        wp.append((w.time, goal_errors(robot, w.target, Sw[0], Sw[1])))
    return verify.Check(violations=tuple(out), position_error=e.position,
                        rotation_error=e.rotation, twist_error=e.twist, max_ratio=ratios,
                        n_samples=len(t), waypoint_errors=tuple(wp),
                        clearance=clear)  # fmt: skip


def _old_link_frames(robot, Q):
    """cf12bfe's collision.frames.link_frames_np."""
    Q = np.asarray(Q, float)
    N = Q.shape[0]
    R = np.broadcast_to(robot.base[:3, :3], (N, 3, 3))
    p = np.broadcast_to(robot.base[:3, 3], (N, 3))
    Rs, ps = np.empty((N, robot.dof, 3, 3)), np.empty((N, robot.dof, 3))

    def times(M, K):
        return (M.reshape(3 * N, 3) @ K).reshape(N, 3, -1)

    for i, j in enumerate(robot.joints):
        Ro, po = j.origin[:3, :3], j.origin[:3, 3]
        M = times(np.ascontiguousarray(R), Ro)
        if j.kind == "revolute":
            a = j.axis
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            p = p + times(np.ascontiguousarray(R), po[:, None])[..., 0]
            th = Q[:, i, None, None]
            R = M + np.sin(th) * times(M, K) + (1 - np.cos(th)) * times(M, K @ K)
        else:
            p = p + times(np.ascontiguousarray(R), po[:, None])[..., 0]
            p = p + Q[:, i, None] * times(M, j.axis[:, None])[..., 0]
            R = M
        Rs[:, i], ps[:, i] = R, p
    return Rs, ps


def _old_rows(robot, model, Q, obstacles, floor, self_collision):
    """cf12bfe's collision.checker._rows (index lists rebuilt on every call; now
    collision.pair_rows.pair_rows)."""
    groups = obstacle_groups(model, obstacles, floor)
    owner = np.array([i for i, caps in enumerate(model.capsules) for _ in caps])
    r = np.array([c.radius for cs in model.capsules for c in cs])
    R, p = _old_link_frames(robot, Q)
    N = Q.shape[0]
    ends = []
    for i, cs in enumerate(model.capsules):
        local = np.array([x for c in cs for x in (c.a, c.b)]).T
        w = (R[:, i].reshape(N * 3, 3) @ local).reshape(N, 3, -1)
        ends.append((w + p[:, i, :, None]).transpose(1, 2, 0))
    W = np.concatenate(ends, axis=1)
    Aw, Bw = W[:, 0::2], W[:, 1::2]
    out = []

    def least(d, ids):
        uniq, first = np.unique(ids, return_index=True)
        return uniq, np.minimum.reduceat(d, first, axis=0)

    for key, ob in groups:
        ks = np.array([k for k in range(len(r)) if model.links[owner[k]] not in ob.exempt])
        if ks.size:
            uniq, d = least(kernels.obstacle_distances(Aw[:, ks], Bw[:, ks], r[ks], ob),
                            owner[ks])  # fmt: skip
            out += [(key, model.links[u], key, d[row]) for row, u in enumerate(uniq)]
    if self_collision:
        pairs = model.checked_pairs()
        k1_list, k2_list, pid = [], [], []
        for n, (i, j) in enumerate(pairs):
            for a in np.flatnonzero(owner == i):
                for b in np.flatnonzero(owner == j):
                    k1_list.append(int(a))
                    k2_list.append(int(b))
                    pid.append(n)
        if pid:
            k1, k2 = np.array(k1_list), np.array(k2_list)
            d = kernels.segment_distances(Aw[:, k1], Bw[:, k1], Aw[:, k2], Bw[:, k2])
            d -= (r[k1] + r[k2])[:, None]
            uniq, d = least(d, pid)
            for row, n in enumerate(uniq):
                la, lb = model.links[pairs[n][0]], model.links[pairs[n][1]]
                out.append((f"self {la}/{lb}", la, lb, d[row]))
    return out


_OLD_MODELS: dict = {}


def old_report(robot, traj) -> dict[str, float]:
    """cf12bfe's clearance report of a plan without a workspace (outcome.clearance_report)."""
    t = traj.dense_times(5, 100.0)
    Q = traj.position(t)
    model = _OLD_MODELS.get(robot.fingerprint)
    if model is None:
        model = _OLD_MODELS[robot.fingerprint] = ci.collision.collision_model(
            robot, default_radius=0.0, shapes={})
    report: dict[str, float] = {}
    for key, _, _, d in _old_rows(robot, model, Q, (), True, True):
        report[key] = min(report.get(key, math.inf), float(np.min(d)))
    return report


# ---- comparison and timing --------------------------------------------------------------------


def same_decisions(a: verify.Check, b: verify.Check, rtol: float = 1e-9) -> list[str]:
    """What differs between two checks beyond round-off (empty: the same decisions)."""
    bad = []
    key = [(v.joint_index, v.quantity) if isinstance(v, verify.Violation) else (v.body_a, v.body_b)
           for v in a.violations]  # fmt: skip
    key_b = [(v.joint_index, v.quantity) if isinstance(v, verify.Violation)
             else (v.body_a, v.body_b) for v in b.violations]  # fmt: skip
    if key != key_b:
        bad.append(f"violations {key} != {key_b}")
    else:
        for u, v in zip(a.violations, b.violations):
            if u.time != v.time or not math.isclose(u.value, v.value, rel_tol=rtol, abs_tol=1e-12):
                bad.append(f"violation {u} != {v}")
    if a.max_ratio.keys() != b.max_ratio.keys():
        bad.append(f"ratios {sorted(a.max_ratio)} != {sorted(b.max_ratio)}")
    for k in a.max_ratio.keys() & b.max_ratio.keys():
        if not math.isclose(a.max_ratio[k], b.max_ratio[k], rel_tol=rtol, abs_tol=1e-12):
            bad.append(f"max_ratio[{k}] {a.max_ratio[k]} != {b.max_ratio[k]}")
    for f in ("position_error", "rotation_error", "twist_error"):
        if not math.isclose(getattr(a, f), getattr(b, f), rel_tol=1e-6, abs_tol=1e-12):
            bad.append(f"{f} {getattr(a, f)} != {getattr(b, f)}")
    if a.n_samples != b.n_samples or a.ok != b.ok or a.target_reached != b.target_reached:
        bad.append(f"n/ok/reached ({a.n_samples}, {a.ok}, {a.target_reached}) != "
                   f"({b.n_samples}, {b.ok}, {b.target_reached})")  # fmt: skip
    return bad


def interleaved(fns: dict, runs: int) -> dict[str, float]:
    """Median wall time [s] of each function (key k) and its median process CPU time
    (key "k cpu": less sensitive to a shared machine's other jobs), the calls interleaved run
    by run."""
    wall: dict[str, list[float]] = {k: [] for k in fns}
    cpu: dict[str, list[float]] = {k: [] for k in fns}
    for f in fns.values():  # warm
        f()
    for _ in range(runs):
        for k, f in fns.items():
            c0, t0 = time.process_time(), time.perf_counter()
            f()
            wall[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
    out = {k: statistics.median(v) for k, v in wall.items()}
    out.update({f"{k} cpu": statistics.median(v) for k, v in cpu.items()})
    return out


def timed_calls(robot, traj, target, chk) -> dict:
    """The four timed calls on one plan: the old and new check, the old and new report."""
    return {"old check": lambda: old_check(traj, robot, target),
            "check": lambda: verify.check(traj, robot, target),
            "old report": lambda: old_report(robot, traj),
            "report": lambda: outcome.clearance_report(robot, traj, chk.clearance)}  # fmt: skip


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=HERE, text=True,
                             capture_output=True, timeout=10)  # fmt: skip
        return out.stdout.strip() or "?"
    except (OSError, subprocess.SubprocessError):
        return "?"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=30)
    ap.add_argument("--n", type=int, default=20, help="random witnessed IRB-120 targets")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=HERE / "results")
    a = ap.parse_args(argv)
    from random_targets import witnessed_targets

    yard = yardstick.measure()
    robot = ci.load_robot("irb120")
    table4 = ci.paper_target()
    plans = [("Table IV", table4, ci.plan(robot, table4, 2.0))]
    for i, (tg, _, _) in enumerate(witnessed_targets(robot, a.n, a.seed, duration=2.0)):
        plans.append((f"random {i}", tg, ci.plan(robot, tg, 2.0, raise_on_failure=False)))
    rows = []
    for name, tg, res in plans:
        traj = res.trajectory
        new, old = verify.check(traj, robot, tg), old_check(traj, robot, tg)
        diff = same_decisions(new, old)
        if diff:
            raise SystemExit(f"{name}: the new check decides otherwise: {diff}")
        rep_new = outcome.clearance_report(robot, traj, new.clearance)
        rep_old = old_report(robot, traj)
        if rep_new.keys() != rep_old.keys() or any(
                abs(rep_new[k] - rep_old[k]) > 1e-12 for k in rep_new):  # fmt: skip
            raise SystemExit(f"{name}: the clearance report differs: {rep_new} != {rep_old}")
        calls = timed_calls(robot, traj, tg, new)
        if not rows:  # Table IV: the yardstick interleaved with its calls, under the same load
            calls["yardstick"] = lambda: yardstick.solve_once()
        m = interleaved(calls, a.runs)
        rows.append({"plan": name, "samples": new.n_samples, "success": res.success, **m})
    ci.plan(robot, table4, 2.0, codegen=True)  # compiled once (disk cache) before timing
    whole = interleaved({"plan": lambda: ci.plan(robot, table4, 2.0),
                         "plan, clearance read": lambda: dict(ci.plan(robot, table4, 2.0)
                                                              .clearance),
                         "plan codegen": lambda: ci.plan(robot, table4, 2.0, codegen=True),
                         "yardstick": lambda: yardstick.solve_once()}, a.runs)  # fmt: skip
    plan_t, cg_t = whole["plan"], whole["plan codegen"]
    # the machine's load drifts within a run: each figure against the yardstick timed
    # interleaved with it (the Table IV check's own; the random plans' and the whole plans':
    # the one interleaved with the whole plans, timed right after the random plans)
    yard_start, yard_t4, yard = yard, rows[0]["yardstick"], whole["yardstick"]

    def med(key, sel):
        return statistics.median(r[key] for r in sel)

    groups = [("Table IV", rows[:1]), (f"{a.n} random targets (median of medians)", rows[1:])]
    lines = ["# bench_check: the dense check and the clearance report (issue 21)", "",
             f"{cpu_model()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f};"
             f" Python {platform.python_version()}, numpy {np.__version__}; commit {commit()};"
             f" {a.runs} interleaved runs per plan, seed {a.seed}. Baseline: the frozen cf12bfe"
             " per-sample code in this file.", "", yardstick.line(yard)
             + f" That is the median of the solves interleaved with the whole plans; the Table"
             f" IV rows are against the solves interleaved with their own calls"
             f" ({yard_t4 * 1e3:.1f} ms); alone before everything: {yard_start * 1e3:.1f} ms.",
             "",
             "| plans | samples | clock | old check [ms] | check [ms] | old/new | check / Y |"
             " old report [ms] | report [ms] | old/new | check + report [ms] | (check +"
             " report) / Y |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    for (label, sel), y in zip(groups, (yard_t4, yard)):
        if not sel:
            continue
        for clock, suffix in (("wall", ""), ("CPU", " cpu")):
            oc, nc, orp, nr = (med(k + suffix, sel) * 1e3
                               for k in ("old check", "check", "old report", "report"))
            lines.append(f"| {label} | {int(med('samples', sel))} | {clock} | {oc:.3f} |"
                         f" {nc:.3f} | {oc / nc:.2f} | {nc / 1e3 / y:.4f} | {orp:.3f} |"
                         f" {nr:.3f} | {orp / nr:.2f} | {nc + nr:.3f} |"
                         f" {(nc + nr) / 1e3 / y:.4f} |")  # fmt: skip
    t4 = rows[0]
    pc = whole["plan cpu"]
    target = yardstick.REFERENCE_S
    lines += ["", f"Whole Table IV plans (`ci.plan(robot, paper_target(), 2.0)`, median of"
              f" {a.runs}, interleaved):", "",
              "| plan | wall [ms] | / Y | CPU [ms] | issue target (at Y = 200 ms) |",
              "|---|---|---|---|---|",
              f"| in memory | {plan_t * 1e3:.2f} | {plan_t / yard:.4f} | {pc * 1e3:.2f} |"
              f" ≤ 10 ms = {0.010 / target:.4f} Y |",
              f"| in memory, `result.clearance` read | {whole['plan, clearance read'] * 1e3:.2f}"
              f" | {whole['plan, clearance read'] / yard:.4f} |"
              f" {whole['plan, clearance read cpu'] * 1e3:.2f} | |",
              f"| `codegen=True` | {cg_t * 1e3:.2f} | {cg_t / yard:.4f} |"
              f" {whole['plan codegen cpu'] * 1e3:.2f} | ≤ 2.5 ms = {0.0025 / target:.4f} Y"
              " (issue 19), ≤ 2 ms (issue 21) |", "",
              f"The Table IV check (CPU) {t4['check cpu'] * 1e3:.3f} ms ="
              f" {t4['check cpu'] / pc:.1%} of the in-memory plan (the old check"
              f" {t4['old check cpu'] * 1e3:.3f} ms); issue 21's target for the check and the"
              f" report: ≤ 1 ms = {0.001 / target:.4f} Y. The report is made only when"
              " `result.clearance` (or the summary) is first read.",
              "Every plan: the same violations, ratios and goal errors by both checks, the same"
              " clearance report (1e-12 m)."]  # fmt: skip
    text = "\n".join(lines)
    print(text)
    a.out.mkdir(parents=True, exist_ok=True)
    tmp = a.out / "bench_check.md.tmp"
    tmp.write_text(text + "\n")
    tmp.replace(a.out / "bench_check.md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
