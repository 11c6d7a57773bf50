"""The executors of a batch: a process pool it owns (restarted when a worker dies) or a Dask
cluster; the chunks it sends them, and the results it gets back."""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import logging
import multiprocessing
import time
from typing import Any

import numpy as np

from ..errors import InputError
from ..planning.outcome import remade_clearance_report
from ..planning.planner import Planner
from ..results.result import result_from_dict
from ..robot.model import Robot
from ..task.target import Target
from .jobs import Job, failed_result, planner_options, split_options
from .worker import TRIM_ENV, plan_chunk, robot_wire, target_wire, warm_worker

#: one logger for the whole batch (configured by that name, e.g. by the batch command)
log = logging.getLogger("casadi_interp.batch.front")

#: seconds to wait for a Dask scheduler before giving up
SCHEDULER_TIMEOUT = 5.0
#: statuses of targets lost with their worker: planned again when a CLI batch resumes
TRANSIENT = ("worker_lost",)
#: how often an owned process pool is restarted after a worker died
_RESTARTS = 2


def _is_dask_client(executor: Any) -> bool:
    return type(executor).__module__.split(".")[0] == "distributed" and hasattr(
        executor, "get_executor"
    )


def connect(address: str, timeout: float = SCHEDULER_TIMEOUT):
    """A ``distributed.Client`` of the scheduler at ``address``; InputError if there is none
    within ``timeout`` [s] or Dask is not installed."""
    try:
        import distributed
    except ImportError as e:
        raise InputError(
            "a Dask scheduler needs the distributed extra: pip install 'casadi-interp[distributed]'"
        ) from e
    try:
        return distributed.Client(address, timeout=f"{timeout}s")
    except (OSError, TimeoutError, ValueError) as e:
        raise InputError(
            f"cannot reach the Dask scheduler at {address!r} within {timeout:g} s"
            f" ({type(e).__name__}: {' '.join(str(e).split())[:200]})"
        ) from e


def check_workers(workers: Any) -> None:
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers <= 0:
        raise InputError(f"workers: {workers!r} must be an integer >= 1")


def process_pool(workers: int) -> cf.ProcessPoolExecutor:
    """A pool of ``workers`` processes (forkserver where available, else spawn: no fork of a
    process that holds CasADi and solver state)."""
    check_workers(workers)
    methods = multiprocessing.get_all_start_methods()
    ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
    if ctx.get_start_method() == "forkserver":
        ctx.set_forkserver_preload(["casadi_interp.batch.front"])
    return cf.ProcessPoolExecutor(int(workers), mp_context=ctx)


def _n_workers(executor: Any) -> int:
    if _is_dask_client(executor):
        try:
            return max(1, len(executor.scheduler_info()["workers"]))
        except Exception:  # noqa: BLE001 - only a chunk-size hint
            return 2
    return int(getattr(executor, "_max_workers", 2) or 2)


#: guided chunks: each a 1/GUIDED share of the targets left per worker, at most MAX_CHUNK
GUIDED, MAX_CHUNK = 2, 16


def chunk_bounds(n: int, n_workers: int, chunksize: int | None = None) -> list[tuple[int, int]]:
    """[start, stop) of each chunk of ``n`` targets: ``chunksize`` each if given, else guided
    (OpenMP's schedule): each chunk ceil(left / (GUIDED · workers)) targets, at most
    MAX_CHUNK, so the first chunks amortise the pool's per-task round trip and the last are
    short enough that no worker idles long at the end (chunks of 1 pay the round trip per
    target; long fixed chunks leave a worker idle behind the last one)."""
    out, a = [], 0
    while a < n:
        size = chunksize or min(MAX_CHUNK, -(-(n - a) // (GUIDED * n_workers)))
        out.append((a, min(n, a + size)))
        a += size
    return out


def plan_parallel(planner: Planner, jobs: list[Job], executor, workers, chunksize):
    robot = planner.robot
    rd = robot_wire(robot)
    opts = planner_options(planner)
    owned, client = None, None
    if isinstance(executor, str):
        client = executor = connect(executor)
    if executor is None:
        owned = executor = process_pool(workers)
    try:
        pool = executor.get_executor(pure=False) if _is_dask_client(executor) else executor
        n_workers = _n_workers(executor)
        by_index = {j.index: j for j in jobs}
        wire = [(j.index, j.target if isinstance(j.target, str) else target_wire(j.target),
                 j.duration, j.kwargs) for j in jobs]  # fmt: skip
        pending = [wire[a:b] for a, b in chunk_bounds(len(wire), n_workers, chunksize)]
        restarts = 0
        while pending:
            futures = {pool.submit(plan_chunk, rd, opts, chunk): chunk for chunk in pending}
            pending = []
            for fut in cf.as_completed(futures):
                chunk = futures[fut]
                try:
                    rows = fut.result()
                except Exception as e:  # noqa: BLE001 - a lost worker, never a lost batch
                    broken = isinstance(e, cf.BrokenExecutor)
                    if broken and owned is not None and restarts < _RESTARTS:
                        pending.append(chunk)
                        continue
                    log.warning("%d targets lost with their worker: %s: %s", len(chunk),
                                type(e).__name__, e)  # fmt: skip
                    for index, *_ in chunk:
                        j = by_index[index]
                        tgt = j.target if isinstance(j.target, Target) else None
                        yield index, failed_result(planner, tgt, j.duration, "worker_lost",
                                                   f"{type(e).__name__}: {e}")  # fmt: skip
                    continue
                for index, d in rows:
                    j = by_index[index]
                    res = result_from_dict(d, robot)
                    changes: dict[str, Any] = {}
                    if isinstance(j.target, Target):  # the caller's own object
                        changes["target"] = j.target
                    if "clearance_recipe" in d:  # unread in the worker: lazy here too
                        changes["clearance"] = remade_clearance_report(
                            robot, res.trajectory, d["clearance_recipe"])
                    yield index, dataclasses.replace(res, **changes) if changes else res
            if pending:  # a worker died and broke the pool: a fresh pool for the rest
                assert owned is not None  # chunks are re-queued only for a pool we own
                restarts += 1
                log.warning("a worker process died: restarting the pool for %d chunks",
                            len(pending))  # fmt: skip
                owned.shutdown(wait=False, cancel_futures=True)
                owned = pool = executor = process_pool(workers)
    finally:
        if owned is not None:
            owned.shutdown(wait=True, cancel_futures=True)
        if client is not None:
            client.close()


def warm_up(executor, robot: Robot, **options) -> float:
    """Start the workers of ``executor`` and build their planners; the seconds it took. Warns
    (the batch logger) when the workers run with a malloc trim threshold set
    (:data:`~casadi_interp.batch.worker.TRIM_ENV`, Dask's default), which slows every plan."""
    t0 = time.perf_counter()
    ctor, _ = split_options(options)
    rd, opts = robot_wire(robot), planner_options(Planner(robot, **ctor))
    if _is_dask_client(executor):
        # as tasks, one per worker thread: a planner's back-ends are per thread, and
        # Client.run would build them in the worker's event-loop thread, which plans nothing
        # (each task thread then built its own on its first chunk: ~0.25 s per worker)
        info = executor.scheduler_info()["workers"]
        futures = [executor.submit(warm_worker, rd, opts, i, pure=False, workers=[addr],
                                   allow_other_workers=False)
                   for addr, w in info.items() for i in range(int(w.get("nthreads", 1)))]
        answers = executor.gather(futures)
    else:
        n = _n_workers(executor)
        answers = list(executor.map(warm_worker, [rd] * (4 * n), [opts] * (4 * n)))
    trims = sorted({trim for _, trim in answers if trim is not None})
    if trims:
        log.warning("the workers run with %s=%s (Dask's nannies set 65536): plans there take"
                    " ~1.3x as long; start the cluster after dask.config.set({'distributed"
                    ".nanny.pre-spawn-environ.%s': None}) (or null in the Dask config file)",
                    TRIM_ENV, "/".join(trims), TRIM_ENV)  # fmt: skip
    return time.perf_counter() - t0
