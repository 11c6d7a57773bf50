"""Planning with a workspace (issue 13): success and time without obstacles, with the floor and with
the floor and one random sphere that blocks the witness path, on seeded witness-feasible cases
(IRB-120, UR5); then the cost of the dense collision check itself.

    python benchmarks/bench_collision.py [--n 50] [--robots irb120 ur5] [--seed 0]
                                         [--repeats 50] [--out DIR]

Cases (fixed seed): witnessed rest-to-rest targets (random_targets, vfrac = 0: full pose, zero
twist) in T = 2 s from a start that clears the floor by the clearance (q = 0 for the IRB-120,
``robot.home`` for the UR5: at q = 0 its wrist is 5.5 cm below z = 0). A case is kept only if
its witness motion (the per-joint quintic, a straight joint-space path) keeps every link
≥ clearance above z = 0 on a 1 kHz grid (the library's exact dense check) and a sphere can be
placed that blocks it: centre near the witness's flange position at a random time in
[0.3 T, 0.7 T], radius 4–8 cm, penetrated by the witness, ≥ 3 cm + clearance clear of the start
and target configurations, not containing the base. Each case is planned three times by one
default Planner per robot: no workspace, ``floor=True``, ``floor=True`` + the sphere
(clearance 0.01 m). Every success is re-checked independently (bench_common.check: 1 kHz +
knots, Pinocchio torques and FK, the library's exact capsule distances on that grid and
Pinocchio's joint origins); a success it rejects is a false success. Ratios are paired (same
cases, same process). The sphere's row includes building its NLP (the obstacle's numbers are
constants of the CasADi graph: one build per new obstacle), reported separately.

Part 2 (``--repeats``, 0 skips it): ``collision.check`` on the IRB-120 Table IV plan against the
per-capsule loop ``min_clearance`` (same exact distances). Writes bench_collision.md,
bench_collision.csv (one row per plan) and bench_collision_check.csv into ``--out``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))
import bench_common as bc  # noqa: E402
import yardstick  # noqa: E402
from random_targets import quintic_coefficients, quintic_eval  # noqa: E402

cs, ci = bc.cs, bc.ci
col = ci.collision

T = 2.0
CLEARANCE = 0.01
VARIANTS = ("none", "floor", "floor + sphere")
COLUMNS = ["robot", "case", "variant", "time_s", "build_s", "planner_success", "status",
           "independent_ok", "false_success", "worst_ratio", "goal_error", "min_distance",
           "plain_hits_floor", "plain_hits_sphere", "sphere_center", "sphere_radius"]  # fmt: skip
OBSTACLES = [col.Box((0.45, -0.30, 0.10), (0.2, 0.2, 0.2)), col.Sphere((0.3, 0.3, 0.5), 0.1),
             col.Capsule((-0.4, 0.0, 0.0), (-0.4, 0.0, 0.6), 0.05)]  # fmt: skip


# ---- the cases ------------------------------------------------------------------------------
def witness_path(q0, qs, t) -> np.ndarray:
    """The witness quintic from rest at q0 to rest at qs in T: q (N, dof) at ``t``."""
    return quintic_eval(quintic_coefficients(q0, qs, np.zeros_like(q0), T), t)[0]


def place_sphere(robot, rng, q0, qs, Qw, tw, tries: int = 60):
    """A sphere that the witness penetrates, clear of the start and target configurations by
    ≥ 3 cm + clearance and not containing the base; None after ``tries`` draws."""
    ends = np.array([q0, qs])
    for _ in range(tries):
        s = rng.uniform(0.3, 0.7)
        p = robot.fk(witness_path(q0, qs, [s * T])[0])[:3, 3]
        r = rng.uniform(0.04, 0.08)
        d = rng.normal(size=3)
        sphere = ci.Sphere(p + d / np.linalg.norm(d) * rng.uniform(0.0, 0.5 * r), r)
        try:
            col.check_obstacles(robot, None, [sphere])
        except ci.InputError:
            continue  # it would contain the base
        if col.check(robot, None, ends, np.array([0.0, T]), [sphere],
                     clearance=CLEARANCE + 0.03).violations:  # fmt: skip
            continue
        if col.check(robot, None, Qw, tw, [sphere], clearance=0.0).violations:
            return sphere
    return None


def cases(robot: ci.Robot, n: int, seed: int, stats: dict) -> list[dict]:
    """``n`` seeded cases {target, q0, qs, sphere}: witnessed, the witness above the floor, a
    blocking sphere placed (see the module docstring). Draws batches of witnesses with the
    seeds seed·1000 + 0, 1, …; ``stats`` gets the counts."""
    q0 = bc.floor_start(robot, CLEARANCE)
    rng = np.random.default_rng(seed + 1)
    tw = bc.dense_grid(T, 1000.0)
    out: list[dict] = []
    stats.update(witnesses=0, floor_ok=0, no_sphere=0, draws=0)
    batch = 0
    while len(out) < n:
        if batch > 200:
            raise ValueError(f"{robot.name}: only {len(out)} of {n} cases in {batch} batches")
        st: dict = {}
        wits = bc.witnessed_targets(robot, 10, seed * 1000 + batch, duration=T, vfrac=0.0,
                                    start=q0, stats=st)  # fmt: skip
        batch += 1
        stats["draws"] += st["draws"]
        for target, qs, _ in wits:
            stats["witnesses"] += 1
            Qw = witness_path(q0, qs, tw)
            if not col.check(robot, None, Qw, tw, floor=True, clearance=CLEARANCE).ok:
                continue
            stats["floor_ok"] += 1
            sphere = place_sphere(robot, rng, q0, qs, Qw, tw)
            if sphere is None:
                stats["no_sphere"] += 1
                continue
            out.append({"target": target, "q0": q0, "qs": qs, "sphere": sphere})
            if len(out) == n:
                break
    return out


# ---- planning -------------------------------------------------------------------------------
def run_robot(rname: str, n: int, seed: int, rows: list[dict]) -> dict:
    robot = ci.load_robot(rname)
    oracle = bc.Oracle(robot)
    st: dict = {}
    t0 = time.perf_counter()
    cs_ = cases(robot, n, seed, st)
    st["case_time_s"] = time.perf_counter() - t0
    planner = ci.Planner(robot)
    q0 = cs_[0]["q0"]
    st["start"] = "q = 0" if not np.any(q0) else "home " + str(np.round(q0, 3).tolist())
    for kw in ({}, {"floor": True}):  # warm-up: the shared builds are not timed
        planner.plan(cs_[0]["target"], T, q0=q0, raise_on_failure=False, **kw)
    for i, c in enumerate(cs_):
        sphere = c["sphere"]
        for variant in VARIANTS:
            kw: dict = {}
            if variant != "none":
                kw = {"floor": True, "clearance": CLEARANCE}
            if variant == "floor + sphere":
                kw["obstacles"] = [sphere]
            res, dt = bc.timed(planner.plan, c["target"], T, q0=q0, raise_on_failure=False, **kw)
            row = {"robot": rname, "case": i, "variant": variant, "time_s": dt,
                   "build_s": max(0.0, res.build_time - planner.build_time),
                   "planner_success": bool(res.success), "status": res.status,
                   "sphere_center": np.round(sphere.center, 4).tolist(),
                   "sphere_radius": round(float(sphere.radius), 4)}  # fmt: skip
            if variant == "none":
                if res.success:
                    traj = res.trajectory
                    row["plain_hits_floor"] = not col.check(robot, None, traj, None, floor=True,
                                                            clearance=CLEARANCE).ok  # fmt: skip
                    row["plain_hits_sphere"] = not col.check(robot, None, traj, None, [sphere],
                                                             clearance=CLEARANCE).ok  # fmt: skip
            if res.success:
                chk = bc.check(oracle, res, c["target"], q0=q0, **kw)
                row.update(independent_ok=chk["ok"], false_success=not chk["ok"],
                           worst_ratio=chk["worst_ratio"], goal_error=chk["goal_error"],
                           min_distance=chk.get("min_distance"))  # fmt: skip
            rows.append(row)
        if (i + 1) % 10 == 0:
            print(f"{rname}: {i + 1}/{len(cs_)} cases, {time.perf_counter() - t0:.0f} s",
                  flush=True)  # fmt: skip
    st["robot"], st["n"] = rname, len(cs_)
    return st


def _sel(rows, rname, variant):
    return {r["case"]: r for r in rows if r["robot"] == rname and r["variant"] == variant}


def summary(rows: list[dict], rname: str) -> list[list[str]]:
    out = []
    for v in VARIANTS:
        rs = list(_sel(rows, rname, v).values())
        s = bc.stats([r["time_s"] for r in rs])
        ok = sum(r["planner_success"] for r in rs)
        ind = sum(bool(r.get("independent_ok")) for r in rs)
        false = sum(bool(r.get("false_success")) for r in rs)
        ms = [f"{s[k] * 1e3:.0f}" for k in ("median", "p95", "max")]
        out.append([rname, v, f"{ok}/{len(rs)}", f"{ind}/{len(rs)}", str(false), *ms])
    return out


def paired(rows: list[dict], rname: str) -> list[str]:
    """floor / none and (floor + sphere) − floor on the cases where both succeeded."""
    none, fl, sp = (_sel(rows, rname, v) for v in VARIANTS)
    both = [c for c in fl if fl[c]["planner_success"] and none[c]["planner_success"]]
    ratio = [fl[c]["time_s"] / none[c]["time_s"] for c in both]
    ratio_of_medians = np.nan
    if both:
        ratio_of_medians = (statistics.median(fl[c]["time_s"] for c in both)
                            / statistics.median(none[c]["time_s"] for c in both))  # fmt: skip
    bs = [c for c in sp if sp[c]["planner_success"] and fl[c]["planner_success"]]
    diff = [sp[c]["time_s"] - fl[c]["time_s"] for c in bs]
    build = [sp[c]["build_s"] for c in bs]
    solve = [sp[c]["time_s"] - sp[c]["build_s"] - fl[c]["time_s"] for c in bs]
    hit = [c for c in sp if none[c].get("plain_hits_sphere")]
    avoided = sum(sp[c]["planner_success"] and bool(sp[c].get("independent_ok")) for c in hit)
    floor_hit = sum(bool(r.get("plain_hits_floor")) for r in none.values())

    def med(x, scale=1.0, fmt=".2f"):
        return format(statistics.median(x) * scale, fmt) if x else "–"

    return [rname, str(len(both)), med(ratio), cs.num(ratio_of_medians, ".2f"),
            f"{floor_hit}/{len(none)}", str(len(bs)), med(diff, 1e3, "+.0f"),
            med(build, 1e3, ".0f"), med(solve, 1e3, "+.0f"),
            f"{len(sp)}/{len(sp)}", f"{len(hit)}/{len(sp)}", f"{avoided}/{len(hit)}"]  # fmt: skip


# ---- part 2: the cost of the dense check ------------------------------------------------------


def check_cost(repeats: int) -> list[dict]:
    robot = ci.load_robot("irb120")
    model = robot.collision_model()
    traj = ci.plan(robot, ci.paper_target(), 2.0).trajectory
    t = traj.dense_times()
    Q = traj.sample(t)[:, 0, :]
    rows = []
    for name, obs in (("floor + self", []), ("floor + self + box, sphere, capsule", OBSTACLES)):
        new = bc.repeat_times(lambda o=obs: col.check(robot, model, Q, t, o, True, True, 0.01),
                              repeats, warm=True)  # fmt: skip
        old = bc.repeat_times(lambda o=obs: col.min_clearance(robot, model, o, Q, True, True),
                              repeats, warm=True)  # fmt: skip
        rows.append({"case": name, "samples": len(t), "repeats": repeats,
                     "check_median_ms": 1e3 * statistics.median(new),
                     "check_worst_ms": 1e3 * max(new),
                     "min_clearance_median_ms": 1e3 * statistics.median(old),
                     "ratio": statistics.median(new) / statistics.median(old)})  # fmt: skip
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=50, help="cases per robot")
    ap.add_argument("--robots", nargs="+", default=["irb120", "ur5"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=50, help="part 2 repeats (0: skip it)")
    ap.add_argument("--out", type=Path, default=HERE / "results")
    a = ap.parse_args(argv)
    yard = yardstick.measure()
    t0 = time.perf_counter()
    rows: list[dict] = []
    stats = [run_robot(r, a.n, a.seed, rows) for r in a.robots]
    elapsed = time.perf_counter() - t0
    L = ["# Planning with a workspace: none, floor, floor + one blocking sphere", "", bc.SHARED, ""]
    header = [*cs.machine_info(),
              ("yardstick Y (benchmarks/yardstick.py, this run)", f"{1e3 * yard:.1f} ms")]
    L += cs.md_table(["machine", ""], [[k, v] for k, v in header]) + [""]
    cfg = [("command", "python benchmarks/bench_collision.py " + " ".join(argv or sys.argv[1:])),
           ("seed", a.seed), ("cases per robot", a.n), ("T", f"{T} s, from rest to rest"),
           ("clearance", f"{CLEARANCE} m"), ("elapsed [s]", f"{elapsed:.0f}")]  # fmt: skip
    for s in stats:
        cfg.append((f"{s['robot']} cases",
                    f"start {s['start']}; {s['witnesses']} witnesses ({s['draws']} draws), "
                    f"{s['floor_ok']} above the floor, {s['no_sphere']} without a blocking "
                    f"sphere; {s['n']} kept"))  # fmt: skip
    L += cs.md_table(["run", ""], [[k, str(v)] for k, v in cfg]) + [""]
    L += ["## Success and wall time per plan", ""]
    L += cs.md_table(["robot", "workspace", "success", "independent ok", "false successes",
                      "median [ms]", "p95 [ms]", "max [ms]"],
                     [x for r in a.robots for x in summary(rows, r)])  # fmt: skip
    L += ["", "## Paired: cost of the floor and of one sphere; blocked paths", ""]
    L += cs.md_table(["robot", "cases", "floor / none (median of ratios)",
                      "floor / none (ratio of medians)", "plain plan below the floor",
                      "cases", "Δ per sphere [ms]", "of which its NLP build [ms]",
                      "Δ without the build [ms]", "sphere blocks the witness",
                      "plain plan hits the sphere", "avoided (independent ok)"],
                     [paired(rows, r) for r in a.robots])  # fmt: skip
    L += ["", "Issue 13's target: floor / none ≤ 1.5× on witness-feasible cases whose witness"
          " stays above the floor."]  # fmt: skip
    cs.atomic_write(a.out / "bench_collision.csv", cs.csv_text(rows, COLUMNS))
    if a.repeats > 0:
        cc = check_cost(a.repeats)
        L += ["", "## collision.check on the IRB-120 Table IV plan (dense grid) against"
              " min_clearance", ""]  # fmt: skip
        L += cs.md_table(["case", "samples", "repeats", "check median [ms]", "check worst [ms]",
                          "min_clearance median [ms]", "ratio"],
                         [[r["case"], str(r["samples"]), str(r["repeats"]),
                           f"{r['check_median_ms']:.2f}", f"{r['check_worst_ms']:.2f}",
                           f"{r['min_clearance_median_ms']:.2f}", f"{r['ratio']:.2f}"]
                          for r in cc])  # fmt: skip
        cs.atomic_write(a.out / "bench_collision_check.csv", cs.csv_text(cc, list(cc[0])))
    cs.atomic_write(a.out / "bench_collision.md", "\n".join(L) + "\n")
    print("\n".join(L))
    return 0


if __name__ == "__main__":
    sys.exit(main())
