"""What Dask's MALLOC_TRIM_THRESHOLD_ costs a plan: the same plans timed in a plain process and in
a one-worker Dask LocalCluster, each with the variable at Dask's value (65536) and without it.

    python benchmarks/bench_dask_trim.py [--n 40] [--reps 3]

--n witnessed IRB-120 targets (T = 2 s, from rest at q = 0) planned by one warmed Planner, --reps
times; per setting the median wall time of a pass, and its ratio to the plain process without
the variable (the baseline, run in the same script). Dask's nannies set the variable for every
worker unless ``distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_`` is None.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
TRIM = "MALLOC_TRIM_THRESHOLD_"


def passes(n: int, reps: int) -> list[float]:
    """Wall times [s] of ``reps`` passes over ``n`` witnessed targets (in this process)."""
    if str(HERE) not in sys.path:
        sys.path.insert(0, str(HERE))
    import numpy as np
    from random_targets import witnessed_targets

    import casadi_interp as ci

    robot = ci.load_robot("irb120")
    targets = [t[0] for t in witnessed_targets(robot, n, seed=0)]
    planner = ci.Planner(robot)
    planner.prepare()
    zero = np.zeros(robot.dof)
    for t in targets[:5]:
        planner.plan(t, 2.0, q0=zero, raise_on_failure=False)
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for t in targets:
            planner.plan(t, 2.0, q0=zero, raise_on_failure=False)
        out.append(time.perf_counter() - t0)
    return out


def in_process(n: int, reps: int, trim: str | None) -> list[float]:
    env = {k: v for k, v in os.environ.items() if k != TRIM}
    if trim is not None:
        env[TRIM] = trim
    code = f"import bench_dask_trim as b; print(*b.passes({n}, {reps}))"
    done = subprocess.run([sys.executable, "-c", code], cwd=HERE, env=env, check=True,
                          capture_output=True, text=True)  # fmt: skip
    return [float(x) for x in done.stdout.split()]


def dask_passes(n: int, reps: int, unset: bool) -> list[float]:
    """:func:`passes` in a one-worker LocalCluster started by this process (call it in a fresh
    process: the nanny's spawn environment is read when the first cluster starts)."""
    import dask
    import distributed

    if unset:  # process-wide, before any cluster, as the README says
        dask.config.set({f"distributed.nanny.pre-spawn-environ.{TRIM}": None})
    with (
        distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                 dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):  # fmt: skip
        client.run(sys.path.insert, 0, str(HERE))
        trim = client.submit(os.environ.get, TRIM, pure=False).result()
        if (trim is None) != unset:
            raise RuntimeError(f"the Dask worker has {TRIM}={trim!r}, expected it "
                               + ("unset" if unset else "set"))
        return client.submit(passes, n, reps, pure=False).result()


def in_dask(n: int, reps: int, unset: bool) -> list[float]:
    env = {k: v for k, v in os.environ.items() if k != TRIM}
    code = f"import bench_dask_trim as b; print(*b.dask_passes({n}, {reps}, {unset}))"
    done = subprocess.run([sys.executable, "-c", code], cwd=HERE, env=env, check=True,
                          capture_output=True, text=True)  # fmt: skip
    return [float(x) for x in done.stdout.split()]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=40)
    ap.add_argument("--reps", type=int, default=3)
    a = ap.parse_args(argv)
    rows = [("plain process (baseline)", in_process(a.n, a.reps, None)),
            (f"plain process, {TRIM}=65536", in_process(a.n, a.reps, "65536")),
            ("Dask worker (Dask's default: 65536)", in_dask(a.n, a.reps, unset=False)),
            (f"Dask worker, {TRIM} unset", in_dask(a.n, a.reps, unset=True))]
    base = statistics.median(rows[0][1])
    print(f"{a.n} witnessed IRB-120 plans per pass, {a.reps} passes; median wall time per pass")
    print("| setting | median [s] | / baseline | passes [s] |")
    print("|---|---|---|---|")
    for name, t in rows:
        med = statistics.median(t)
        print(f"| {name} | {med:.3f} | {med / base:.2f} | {', '.join(f'{x:.3f}' for x in t)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
