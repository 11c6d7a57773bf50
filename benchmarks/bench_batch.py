"""Batch planning: serial vs a 2-process pool vs a 2-worker Dask LocalCluster on N witnessed
IRB-120 targets (T = 2 s, from rest at q = 0).

Reports each mode's wall time, the one-time worker start-up (spawn, imports, planner build)
separately, the speed-up over serial excluding start-up, and the overhead per target:
(workers × wall − Σ plan times) / N, the worker time not spent planning (transport, scheduling,
idle tails). Checks that every mode's controls and statuses equal the serial ones bit for bit.
The Dask cluster's workers start without Dask's MALLOC_TRIM_THRESHOLD_ (see the README: with it
every plan takes ~35 % longer).

    python benchmarks/bench_batch.py --n 200          # writes results/bench_batch.{md,csv}
    python benchmarks/bench_batch.py --n 10000 --modes dask --name bench_batch_10000

``--modes``: any of serial, pool, dask (default all three; without serial the speed-up column
is against nothing and says so). Every row also gives targets per second per core (excluding
start-up) and the success rate.
"""

from __future__ import annotations

import argparse
import csv
import os
import platform
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import yardstick  # noqa: E402
from random_targets import witnessed_targets  # noqa: E402

import casadi_interp as ci  # noqa: E402
from casadi_interp.batch import front as batch  # noqa: E402


def _same(a, b) -> int:
    return sum(x.status != y.status or x.controls.tobytes() != y.controls.tobytes()
               for x, y in zip(a, b))  # fmt: skip


def run(n: int, seed: int, workers: int, chunksize: int | None,
        modes: tuple[str, ...] = ("serial", "pool", "dask")) -> list[dict]:  # fmt: skip
    robot = ci.load_robot("irb120")
    targets = [t for t, _, _ in witnessed_targets(robot, n, seed)]
    rows = []
    ref = None
    if "serial" in modes:
        t0 = time.perf_counter()
        planner = ci.Planner(robot)
        planner.prepare()  # as warm as the pool's and the cluster's workers (warm_up)
        startup = time.perf_counter() - t0
        t0 = time.perf_counter()
        ref = ci.plan_many(robot, targets, planner=planner, progress=False)
        wall = time.perf_counter() - t0
        rows.append(_row("serial", 1, startup, wall, ref, ref, n))
    if "pool" in modes:
        pool = batch.process_pool(workers)
        try:
            startup = batch.warm_up(pool, robot)
            t0 = time.perf_counter()
            got = ci.plan_many(robot, targets, executor=pool, chunksize=chunksize,
                               progress=False)  # fmt: skip
            wall = time.perf_counter() - t0
        finally:
            pool.shutdown()
        rows.append(_row(f"process pool ({workers})", workers, startup, wall, got, ref, n))
    if "dask" in modes:
        rows.append(_dask(robot, targets, workers, chunksize, ref, n))
    base = rows[0]["wall_s"] if ref is not None else None
    for r in rows:
        r["speedup"] = base / r["wall_s"] if base else float("nan")
    return rows


def _dask(robot, targets, workers: int, chunksize: int | None, ref, n: int) -> dict:
    import dask
    import distributed

    # Dask's nannies start workers with MALLOC_TRIM_THRESHOLD_=65536, which makes every plan
    # ~35 % slower (casadi_interp.batch.worker.TRIM_ENV): unset, as the README recommends
    dask.config.set({"distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None})
    t0 = time.perf_counter()
    with (
        distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                 dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):  # fmt: skip
        batch.warm_up(client, robot)
        startup = time.perf_counter() - t0
        trim = client.submit(os.environ.get, "MALLOC_TRIM_THRESHOLD_", pure=False).result()
        t0 = time.perf_counter()
        got = ci.plan_many(robot, targets, executor=client, chunksize=chunksize, progress=False)
        wall = time.perf_counter() - t0
    note = "trim threshold unset" if trim is None else f"MALLOC_TRIM_THRESHOLD_={trim}"
    return _row(f"Dask LocalCluster ({workers}; {note})", workers, startup, wall, got, ref, n)


def _row(mode, w, startup, wall, got, ref, n) -> dict:
    plan_sum = sum(r.solve_time for r in got)
    over = (w * wall - plan_sum) / n * 1e3
    return {"mode": mode, "workers": w, "targets": n, "startup_s": startup, "wall_s": wall,
            "plan_time_sum_s": plan_sum, "overhead_ms_per_target": over,
            "targets_per_s_per_core": n / wall / w,
            "solved": sum(r.success for r in got),
            "differ_from_serial": _same(got, ref) if ref is not None else "-"}  # fmt: skip


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200, help="number of targets (default 200)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chunksize", type=int, default=None, help="default: plan_many's choice")
    ap.add_argument("--out", type=Path, default=HERE / "results")
    ap.add_argument("--modes", default="serial,pool,dask", help="any of serial, pool, dask")
    ap.add_argument("--name", default="bench_batch", help="output file stem")
    a = ap.parse_args(argv)
    modes = tuple(m.strip() for m in a.modes.split(",") if m.strip())
    bad = [m for m in modes if m not in ("serial", "pool", "dask")]
    if bad or not modes:
        ap.error(f"--modes: {bad or a.modes!r} not known; valid: serial, pool, dask")
    yard = yardstick.measure()
    rows = run(a.n, a.seed, a.workers, a.chunksize, modes)
    load = os.getloadavg() if hasattr(os, "getloadavg") else ("?",) * 3
    machine = (f"{platform.machine()}, {os.cpu_count()} logical CPUs, Python"
               f" {platform.python_version()}, load average at the end {load[0]:.2f}")  # fmt: skip
    md = [f"# bench_batch: {a.n} witnessed IRB-120 targets, T = 2 s, seed {a.seed}", "",
          f"Machine: {machine}. One run per mode; the serial run is the baseline.", "",
          yardstick.line(yard) + f" Per target ({rows[0]['mode']}, wall / targets):"
          f" {rows[0]['wall_s'] / a.n * 1e3:.1f} ms = {rows[0]['wall_s'] / a.n / yard:.3f} Y.",
          "",
          "| mode | start-up [s] | wall [s] | speed-up vs serial (excl. start-up) |"
          " overhead / target [ms] | targets / s / core | solved | differ from serial |",
          "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]  # fmt: skip
    for r in rows:
        md.append(f"| {r['mode']} | {r['startup_s']:.2f} | {r['wall_s']:.2f} |"
                  f" {r['speedup']:.2f}× | {r['overhead_ms_per_target']:.1f} |"
                  f" {r['targets_per_s_per_core']:.1f} |"
                  f" {r['solved']}/{r['targets']} ({100 * r['solved'] / r['targets']:.2f} %) |"
                  f" {r['differ_from_serial']} |")  # fmt: skip
    text = "\n".join(md) + "\n"
    print(text)
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / f"{a.name}.md").write_text(text)
    with open(a.out / f"{a.name}.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
