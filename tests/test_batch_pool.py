"""batch_pool: the executors of a batch (an owned process pool, a Dask scheduler) and their
up-front errors."""

from __future__ import annotations

import logging
import time

import pytest

import casadi_interp as ci
from casadi_interp.batch.pool import _n_workers, check_workers, process_pool
from casadi_interp.cli import main

from .test_batch_front import ROOT, irb120_targets


@pytest.fixture(scope="module")
def robot():
    return ci.load_robot("irb120")


def test_unreachable_scheduler_is_a_clear_input_error_within_10_s(robot):
    t0 = time.perf_counter()
    with pytest.raises(ci.InputError, match="cannot reach the Dask scheduler"):
        ci.plan_many(robot, irb120_targets(1), executor="tcp://127.0.0.1:9", progress=False)
    assert time.perf_counter() - t0 < 10.0
    t0 = time.perf_counter()
    rc = main(["batch", str(ROOT / "tests" / "data" / "missing.csv"), "--out", "unused",
               "--scheduler", "tcp://127.0.0.1:9"])  # fmt: skip
    assert rc == 1 and time.perf_counter() - t0 < 10.0


def test_workers_must_be_a_positive_integer():
    for bad in (0, -2, 1.5, True, "2", None):
        with pytest.raises(ci.InputError, match=r"workers: .* must be an integer >= 1"):
            check_workers(bad)
    check_workers(1)


def test_the_owned_pool_spawns_no_fork_of_this_process():
    pool = process_pool(3)
    try:
        assert _n_workers(pool) == 3
        assert pool._mp_context.get_start_method() in ("forkserver", "spawn")
    finally:
        pool.shutdown(wait=True)
    with pytest.raises(ci.InputError, match="workers"):
        process_pool(0)


def test_warm_up_warns_of_a_malloc_trim_threshold_in_the_workers(robot, monkeypatch, caplog):
    """Workers whose environment sets MALLOC_TRIM_THRESHOLD_ (Dask's nannies: 65536) plan
    slower (benchmarks/bench_dask_trim.py): warm_up says so and how to unset it; without it,
    no warning. (A thread pool: its worker shares this process's environment.)"""
    import concurrent.futures as cf

    from casadi_interp.batch.pool import warm_up
    from casadi_interp.batch.worker import TRIM_ENV

    caplog.set_level(logging.WARNING, logger="casadi_interp.batch.front")
    with cf.ThreadPoolExecutor(1) as ex:
        monkeypatch.delenv(TRIM_ENV, raising=False)
        warm_up(ex, robot)
        assert not [r for r in caplog.records if TRIM_ENV in r.getMessage()]
        monkeypatch.setenv(TRIM_ENV, "65536")
        warm_up(ex, robot)
    msgs = [r.getMessage() for r in caplog.records if TRIM_ENV in r.getMessage()]
    assert len(msgs) == 1 and "=65536" in msgs[0] and "pre-spawn-environ" in msgs[0]


def test_chunk_bounds_cover_every_target_once_guided_or_fixed():
    """Guided chunks: contiguous, covering 0..n once, never longer than MAX_CHUNK, never
    growing, ending in single targets (no worker idles behind a long last chunk); a given
    chunksize is kept (the last chunk takes the rest)."""
    from casadi_interp.batch.pool import MAX_CHUNK, chunk_bounds

    for n, w in ((1, 2), (7, 2), (60, 2), (1000, 4)):
        b = chunk_bounds(n, w)
        assert b[0][0] == 0 and b[-1][1] == n
        assert all(x[1] == y[0] for x, y in zip(b, b[1:]))
        sizes = [y - x for x, y in b]
        assert max(sizes) <= MAX_CHUNK and sizes == sorted(sizes, reverse=True)
        assert sizes[-1] == 1
    assert [y - x for x, y in chunk_bounds(60, 2)][:3] == [15, 12, 9]  # ceil(left / 4)
    assert [y - x for x, y in chunk_bounds(10, 2, chunksize=4)] == [4, 4, 2]


def _blas_threads(_: int = 0) -> int:
    from threadpoolctl import threadpool_info

    return max(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")


def test_a_pool_worker_runs_blas_on_one_thread_and_leaves_this_process_alone(robot):
    """After warm-up, each process-pool worker's BLAS has one thread (two workers' OpenBLAS
    pools spun against each other on 2 cores); a thread executor, which runs in this very
    process, leaves this process's BLAS threads as they were."""
    import concurrent.futures as cf

    from casadi_interp.batch.pool import warm_up

    before = _blas_threads()
    pool = process_pool(2)
    try:
        warm_up(pool, robot)
        assert list(pool.map(_blas_threads, range(4))) == [1] * 4
    finally:
        pool.shutdown(wait=True)
    with cf.ThreadPoolExecutor(1) as ex:
        warm_up(ex, robot)
    assert _blas_threads() == before
