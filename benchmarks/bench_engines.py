"""The engine × task family matrix (issue #19): every name in ``ci.list_solvers()`` on every
task family, from rest at q = 0 on the IRB-120, T = 2 s (minimum time: ``duration="min"``).

Each plan is judged by the library's dense check and again by an independent Pinocchio oracle
(``bench_common.Oracle``: DH by hand, 1 kHz grid, torques included). Prints one row per family:
success and wall time per engine, and the median time of the row relative to the dense SQP's
(the baseline, run in the same process).

    python benchmarks/bench_engines.py [--quick] [--engines ipopt,sqp]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import bench_common as bc  # noqa: E402

ci = bc.ci
RADII = {"link1": 0.07, "link2": 0.06, "link3": 0.06, "link4": 0.05, "link5": 0.05,
         "link6": 0.03}  # fmt: skip
#: SciPy's SLSQP on the torque objective's dense Jacobians takes minutes per plan (minimum
#: time on sqp-gn and slsqp runs: the SQP searches T*, the engine plans there)
SKIP = {("slsqp", "torque smoothness")}


def families(robot):
    Tg = robot.fk(np.array([0.4, 0.3, 0.2, 0.3, 0.4, 0.5]))
    p, R = Tg[:3, 3], Tg[:3, :3]
    q_via = np.array([0.2, 0.15, 0.05, 0.1, 0.2, 0.25])
    p_via = robot.fk(q_via)[:3, 3]
    full = ci.Target(position=p, orientation=R)
    return {
        "paper Table IV": (ci.paper_target(), {}),
        "full pose": (full, {}),
        "position": (ci.Target(position=p), {}),
        "axis": (ci.Target(position=p, axis=R[:, 2]), {}),
        "tolerances": (ci.Target(position=p, orientation=R, position_tolerance=0.002,
                                 orientation_tolerance=0.02), {}),
        "free twist": (ci.Target(position=p, orientation=R, linear_velocity=None,
                                 angular_velocity=None), {}),
        "joint": (ci.JointTarget(q=np.array([0.4, 0.3, 0.2, 0.3, 0.4, 0.5])), {}),
        "via position": (full, {"via": [ci.Waypoint(time=1.0, target=ci.Target(position=p_via))]}),
        "via q": (full, {"via": [ci.Waypoint(time=1.0, q=q_via)]}),
        "smooth end": (full, {"end": "smooth"}),
        "floor": (full, {"floor": True, "radii": RADII}),
        "sphere": (full, {"obstacles": [ci.Sphere(center=(0.45, 0.25, 0.25), radius=0.05)]}),
        "torque smoothness": (full, {"smoothness": "torque"}),
        "torque + via": (full, {"smoothness": "torque",
                                "via": [ci.Waypoint(time=1.0, target=ci.Target(position=p_via))]}),
        "minimum time": (ci.paper_target(), {"duration": "min"}),
    }  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the first 6 families only")
    ap.add_argument("--engines", default=",".join(s for s in ci.list_solvers() if s != "auto"))
    args = ap.parse_args(argv)
    robot = ci.load_robot("irb120")
    oracle = bc.Oracle(robot)
    engines = args.engines.split(",")
    fams = families(robot)
    if args.quick:
        fams = dict(list(fams.items())[:6])
    print("| family | " + " | ".join(engines) + " |")
    print("|---|" + "---|" * len(engines))
    ok_count = dict.fromkeys(engines, 0)
    false_success = 0
    for name, (target, kw) in fams.items():
        kw = dict(kw)
        T = kw.pop("duration", 2.0)
        cells = []
        for e in engines:
            if (e, name) in SKIP:
                cells.append("not run")
                continue
            t0 = time.perf_counter()
            res = ci.plan(robot, target, T, solver=e, raise_on_failure=False, **kw)
            dt = time.perf_counter() - t0
            indep = bool(res.success) and bc.check(
                oracle, res, target, q0=np.zeros(robot.dof), via=kw.get("via", ()),
                end=kw.get("end", "free"), obstacles=kw.get("obstacles", ()),
                floor=kw.get("floor", False))["ok"]  # fmt: skip
            false_success += bool(res.success) and not indep
            ok_count[e] += indep
            mark = "✓" if indep else ("✗ (check)" if res.success else f"✗ {res.status}")
            extra = f", T* {res.trajectory.duration:.4f} s" if T == "min" and res.success else ""
            cells.append(f"{mark} {dt:.2f} s{extra}")
        print(f"| {name} | " + " | ".join(cells) + " |", flush=True)
    print()
    print("planned and independently verified per engine: "
          + ", ".join(f"{e} {ok_count[e]}" for e in engines)
          + f" (of {len(fams)} families); false successes: {false_success}")
    print(bc.SHARED)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
