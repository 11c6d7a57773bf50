"""What a batch's worker process receives and runs.

Work travels in compact form: the robot as
:func:`~casadi_interp.results.serialize.robot_to_dict` (plus its collision shapes), targets as
:meth:`Target.to_dict`, results back as :func:`~casadi_interp.results.serialize.result_to_dict`;
never pickled CasADi objects. Each worker process
builds its :class:`Planner` once per robot fingerprint and options (``_WORKER_PLANNERS``).
"""

from __future__ import annotations

import dataclasses
import logging
import multiprocessing
import os
import threading
import time
from collections.abc import Mapping

import numpy as np
from threadpoolctl import threadpool_limits

from ..planning.planner import Planner
from ..results.serialize import result_to_dict, robot_from_dict, robot_to_dict
from ..robot.model import CollisionShape, Robot
from ..task.target import JointTarget, Target, target_from_dict
from .jobs import plan_one

#: one logger for the whole batch (configured by that name, e.g. by the batch command)
log = logging.getLogger("casadi_interp.batch.front")


# ---- wire format --------------------------------------------------------------------------------
def robot_wire(robot: Robot) -> dict:
    """The robot as plain data (robot_to_dict plus collision shapes); the fingerprint of the
    rebuilt robot is checked, and a fresh copy without cached CasADi functions is sent where
    the dictionary would not rebuild it exactly."""
    d = robot_to_dict(robot)
    d["collision_shapes"] = [
        {"link": s.link, "body": s.body, "kind": s.kind, "origin": s.origin.tolist(),
         "params": dict(s.params), "name": s.name}
        for s in robot.collision_shapes
    ]  # fmt: skip
    back = robot_from_wire(d)
    if back.fingerprint != robot.fingerprint or not _same_home(back, robot):
        log.debug("robot %s does not round-trip through robot_to_dict: sent as a copy", robot.name)
        return {"copy": dataclasses.replace(robot), "fingerprint": robot.fingerprint}
    return d


def _same_home(a: Robot, b: Robot) -> bool:
    if a.home is None or b.home is None:
        return a.home is None and b.home is None
    return bool(np.array_equal(a.home, b.home))


def robot_from_wire(d: Mapping) -> Robot:
    if "copy" in d:
        return d["copy"]
    r = robot_from_dict(dict(d))
    shapes = tuple(CollisionShape(**s) for s in d.get("collision_shapes", ()))
    return dataclasses.replace(r, collision_shapes=shapes) if shapes else r


def target_wire(t: Target) -> dict:
    return t.to_dict()


def target_from_wire(d: Mapping) -> Target | JointTarget:
    """The exact Target (or JointTarget) of ``target_wire``: the constructor keeps an
    orthonormal matrix bit for bit, so the plan is the one the caller would get."""
    return target_from_dict(dict(d))


# ---- in a worker process ------------------------------------------------------------------------
_WORKER_PLANNERS: dict[tuple, Planner] = {}
_WORKER_ROBOTS: dict[str, Robot] = {}


#: the worker process's BLAS thread pools held at one thread (threadpoolctl; set once)
_BLAS: list = []


def _one_blas_thread() -> None:
    """A worker's BLAS runs single-threaded: its matrices are ~36×36, and two workers' OpenBLAS
    pools (one thread per core each) spun against each other and the other worker's plans on
    a 2-core machine (bench_batch.py --n 200: each plan in a worker 1.7× the serial one, the
    pool 1.20× serial; with one BLAS thread 1.39×).
    Only in a child process (a pool's or a Dask nanny's worker): a thread executor's workers
    share the caller's own process, whose BLAS is the caller's to set."""
    if not _BLAS and multiprocessing.parent_process() is not None:
        _BLAS.append(threadpool_limits(limits=1, user_api="blas"))


def _worker_planner(robot_d: Mapping, options: dict) -> Planner:
    _one_blas_thread()
    fp = robot_d["fingerprint"]
    # per thread: a planner's back-ends hold evaluation buffers (a Dask worker may run threads)
    key = (fp, repr(sorted(options.items())), threading.get_ident())
    planner = _WORKER_PLANNERS.get(key)
    if planner is None:
        robot = _WORKER_ROBOTS.get(fp)
        if robot is None:
            robot = _WORKER_ROBOTS[fp] = robot_from_wire(robot_d)
        planner = _WORKER_PLANNERS[key] = Planner(robot, **options)
    return planner


def plan_chunk(robot_d: Mapping, options: dict, jobs: list[tuple]) -> list[tuple[int, dict]]:
    """Run in a worker: plan ``jobs`` [(index, target dict or error, duration, kwargs)]."""
    planner = _worker_planner(robot_d, options)
    out = []
    for index, tgt, T, kw in jobs:
        target = tgt if isinstance(tgt, str) else target_from_wire(tgt)
        res = plan_one(planner, target, T, kw)
        out.append((index, result_to_dict(res, wire=True)))
    return out


#: glibc's malloc trim threshold, when the worker's environment sets one (Dask's nannies set
#: 65536 for their workers): with it set, every freed block above 128 KiB goes back to the OS
#: and is faulted in again (glibc's dynamic mmap threshold is off), and the dense check's
#: temporaries make each plan slower (benchmarks/bench_dask_trim.py: 1.33x in a plain process;
#: a Dask worker 1.68x with it, 1.24x without)
TRIM_ENV = "MALLOC_TRIM_THRESHOLD_"


def warm_worker(robot_d: Mapping, options: dict, _slot: int = 0) -> tuple[int, str | None]:
    """Build the worker's planner (and import everything) before the clock starts
    (``_slot``: which of a Dask worker's threads this task is meant for; only makes the tasks
    distinct); (its pid, its :data:`TRIM_ENV` if set)."""
    _worker_planner(robot_d, options).prepare()
    time.sleep(0.2)  # so that the next warm-up task goes to another worker
    return os.getpid(), os.environ.get(TRIM_ENV)
