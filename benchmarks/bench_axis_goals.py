"""Position + tool-axis goals on a 5-joint arm (issue #20 item 3): success and time per plan.

    python benchmarks/bench_axis_goals.py [--n 40] [--seed 11]

Witnessed targets: q uniform in 0.7 of each range of tests/data/arm5.urdf, the goal FK
position and the tool axis there (T = 2 s from the robot's home at rest), for three tools:
the flange z axis (on-axis), the flange x axis, and an offset tool (5 cm across, 10 cm along)
with its x axis. Each success has passed the planner's dense check; the end pose is
re-checked here with the numpy FK to 1e-8.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

import casadi_interp as ci

ARM5 = Path(__file__).resolve().parents[1] / "tests" / "data" / "arm5.urdf"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--seed", type=int, default=11)
    a = ap.parse_args()
    warnings.simplefilter("ignore", ci.ModelWarning)
    arm = ci.load_robot(ARM5)
    tool = np.eye(4)
    tool[:3, 3] = [0.05, 0.0, 0.1]
    variants = {"on-axis (flange z)": (arm, np.array([0.0, 0.0, 1.0])),
                "flange x axis": (arm, np.array([1.0, 0.0, 0.0])),
                "offset tool, x axis": (arm.with_tool(tool), np.array([1.0, 0.0, 0.0]))}
    print(f"{'tool':22s} {'planned':>8s} {'median ms':>10s} {'p95 ms':>8s} {'max ms':>8s}")
    for name, (rb, ta) in variants.items():
        rng = np.random.default_rng(a.seed)
        planner = ci.Planner(rb)
        ok, times = 0, []
        for _ in range(a.n):
            q = rng.uniform(0.7 * rb.q_min, 0.7 * rb.q_max)
            F = rb.fk(q)
            tgt = ci.Target(position=F[:3, 3], axis=F[:3, :3] @ ta, tool_axis=ta)
            t0 = time.perf_counter()
            r = planner.plan(tgt, 2.0, raise_on_failure=False)
            times.append(time.perf_counter() - t0)
            if r.success:
                Fe = rb.fk(r.trajectory.state(2.0)[0])
                good = (np.linalg.norm(Fe[:3, 3] - tgt.position) < 1e-8
                        and np.linalg.norm(Fe[:3, :3] @ ta - tgt.axis) < 1e-8)  # fmt: skip
                ok += bool(good)
        ms = 1e3 * np.array(times)
        print(f"{name:22s} {ok:>4d}/{a.n:<3d} {np.median(ms):10.1f} {np.percentile(ms, 95):8.1f}"
              f" {ms.max():8.1f}")


if __name__ == "__main__":
    main()
