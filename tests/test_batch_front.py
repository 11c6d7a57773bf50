"""Batch planning: plan_many on a process pool and a Dask LocalCluster equals serial planning bit
for bit, also after a worker is killed; up-front option errors; feasibility maps. (The jobs'
failures as results: test_batch_jobs.py; the ``batch`` CLI: test_cli_cmd_batch.py.)"""

from __future__ import annotations

import csv
import os
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.batch import front as batch
from casadi_interp.cli import main

ROOT = Path(__file__).resolve().parents[1]


def irb120_targets(n: int = 4, seed: int = 3) -> list[ci.Target]:
    """FK of random joint states within 80 % of the IRB-120's ranges (reachable by design)."""
    robot = ci.load_robot("irb120")
    rng = np.random.default_rng(seed)
    return [ci.Target.from_pose(robot.fk(rng.uniform(0.8 * robot.q_min, 0.8 * robot.q_max)))
            for _ in range(n)]  # fmt: skip


def serial(robot, targets, T=2.0):
    planner = ci.Planner(robot)
    return [planner.plan(t, T, raise_on_failure=False) for t in targets]


def assert_same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.status == y.status
        assert x.controls.tobytes() == y.controls.tobytes()  # bit for bit
        assert x.trajectory.start.tobytes() == y.trajectory.start.tobytes()
        assert dict(x.clearance) == dict(y.clearance)  # a worker's unread report made here


@pytest.fixture(scope="module")
def robot():
    return ci.load_robot("irb120")


@pytest.fixture(scope="module")
def reference(robot):
    targets = irb120_targets()
    return targets, serial(robot, targets)


def test_dask_local_cluster_equals_serial_bit_for_bit(robot, reference):
    import distributed  # the "distributed" extra; imported only here

    targets, ref = reference
    with (
        distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                 dashboard_address=None) as cluster,
        distributed.Client(cluster) as client,
    ):  # fmt: skip
        # pickled by value (a lambda): it runs in each worker process
        def planners_built():
            return client.run(lambda: len(sys.modules["casadi_interp.batch.worker"]
                                          ._WORKER_PLANNERS))  # fmt: skip

        batch.warm_up(client, robot)
        built = planners_built()
        got = ci.plan_many(robot, targets, duration=2.0, executor=client, progress=False)
        # the warm-up built each task thread's planner: the batch built none of its own
        assert planners_built() == built
        assert all(n >= 1 for n in built.values())
    assert_same(got, ref)
    assert all(r.success for r in got)


def test_process_pool_equals_serial_bit_for_bit_in_input_order(robot, reference):
    targets, ref = reference
    got = ci.plan_many(robot, targets, workers=2, chunksize=1, progress=False)
    assert_same(got, ref)
    assert [r.target for r in got] == targets  # the caller's own objects, in input order


def test_a_pool_sends_no_clearance_report_and_the_caller_makes_the_same_one(robot):
    """A worker leaves the clearance report unread (it costs about what the dense check
    does): the caller's result makes it on first read, from the trajectory and the dense
    check's exact distances the worker sent — equal to serial's, the obstacle's included."""
    targets = irb120_targets(2, seed=3)
    ws = {"obstacles": [ci.Sphere(center=[0.45, -0.35, 0.45], radius=0.05)]}
    planner = ci.Planner(robot)
    ref = [planner.plan(t, 2.0, raise_on_failure=False, **ws) for t in targets]
    got = ci.plan_many(robot, targets, workers=2, chunksize=1, progress=False, **ws)
    assert all(r.clearance.pending for r in got)
    assert_same(got, ref)
    assert all(r.success and "floor" in r.clearance and "obstacle 0" in r.clearance
               for r in got)  # fmt: skip


def test_plan_many_with_a_planner_serial_with_per_target_dicts(robot, reference):
    targets, ref = reference
    items = [{"target": t.to_dict(), "duration": 2.0} for t in targets]
    got = ci.plan_many(robot, items, planner=ci.Planner(robot), progress=False)
    assert_same(got, ref)


def test_options_that_fail_every_plan_raise_up_front(robot):
    t = irb120_targets(1)
    with pytest.raises(ci.CasadiInterpError, match="solver"):
        ci.plan_many(robot, t, solver="nonsense", workers=2)
    with pytest.raises(ci.InputError, match="unknown plan option"):
        ci.plan_many(robot, t, colour="red")
    with pytest.raises(ci.InputError, match="workers"):
        ci.plan_many(robot, t, workers=0)
    with pytest.raises(ci.InputError, match="workers"):
        ci.plan_many(robot, t, workers=-2)


# ---- helpers of the CLI tests (also used by test_cli_cmd_batch.py) --------------------------
def write_csv(path: Path, targets, durations=None, extra_lines=()):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["x", "y", "z", "qw", "qx", "qy", "qz", "duration"])
        for i, t in enumerate(targets):
            q = _quat(t.orientation)
            T = "" if durations is None else durations[i]
            w.writerow([*t.position.tolist(), *q, T])
        for line in extra_lines:
            f.write(line + "\n")


def _quat(R) -> list[float]:
    w = 0.5 * np.sqrt(max(1e-12, 1 + np.trace(R)))
    if w > 0.1:
        return [w, (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w),
                (R[1, 0] - R[0, 1]) / (4 * w)]  # fmt: skip
    i = int(np.argmax(np.diag(R)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = 2 * np.sqrt(1 + R[i, i] - R[j, j] - R[k, k])
    v = [0.0, 0.0, 0.0]
    v[i], v[j], v[k] = 0.25 * s, (R[j, i] + R[i, j]) / s, (R[k, i] + R[i, k]) / s
    return [(R[k, j] - R[j, k]) / s, *v]


def rows(out: Path) -> list[dict]:
    with open(out / "summary.csv", newline="") as f:
        return list(csv.DictReader(f))


def test_feasibility_map_and_reachmap_cli(tmp_path, robot):
    fmap = ci.feasibility_map(robot, duration=2.0, x=(0.3, 0.4, 0.1), y=[0.0], z=0.5,
                              rpy=(np.pi, 0, 0), progress=False)  # fmt: skip
    assert fmap["success"].shape == (1, 1, 2)
    assert fmap["binding"].shape == (1, 1, 2) and fmap["solve_time"].min() > 0
    out = tmp_path / "rm"
    argv = ["reachmap", "--robot", "irb120", "--rpy", "180", "0", "0", "--deg", "--duration",
            "2", "--grid", "0.3:0.4:0.1,0:0:1,0.5", "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    with open(out / "reachmap.csv", newline="") as f:
        cells = list(csv.DictReader(f))
    assert [c["success"] for c in cells] == [str(int(s)) for s in fmap["success"].ravel()]
    assert (out / "reachmap.png").stat().st_size > 0
    page = (out / "reachmap.html").read_text(encoding="utf-8")
    assert '"kind":"reachmap"' in page and '"robot":{"name":"irb120"' in page


def test_a_worker_killed_mid_batch_costs_no_result(robot):
    """SIGKILL one process of the owned pool while it plans: the pool is restarted and every
    target still gets its plan (the same as serial), none is lost or raised."""
    import multiprocessing
    import threading

    targets = irb120_targets(6, seed=5)
    # 0.3 s with effort="best": failures that run every attempt (Ipopt included), seconds
    # each, so the workers are still planning when one is killed
    durations = [0.3, 2.0, 0.3, 2.0, 0.3, 2.0]
    items = [{"target": t, "duration": T} for t, T in zip(targets, durations)]
    out: dict = {}
    th = threading.Thread(target=lambda: out.update(
        res=ci.plan_many(robot, items, workers=2, chunksize=1, progress=False,
                         effort="best")))  # fmt: skip
    th.start()
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not multiprocessing.active_children():
        time.sleep(0.02)
    time.sleep(1.0)  # the workers have started planning
    victims = multiprocessing.active_children()
    assert victims, "no worker process to kill"
    os.kill(victims[0].pid, signal.SIGKILL)
    th.join(timeout=300)
    got = out["res"]
    planner = ci.Planner(robot, effort="best")
    ref = [planner.plan(t, T, raise_on_failure=False) for t, T in zip(targets, durations)]
    assert_same(got, ref)


def test_process_pool_equals_serial_after_the_parent_planned_other_things(robot):
    """Bit-identical to serial whatever this process planned before: real Ipopt and SLSQP
    back-ends built and solved here first; via-point targets (the default intervals, 6 + 3 per
    via-point, once became a fixed 6 in the workers)."""
    ci.plan(robot, ci.paper_target(), 2.0, solver="ipopt")
    ci.plan(robot, irb120_targets(1, seed=9)[0], 2.0, solver="slsqp", raise_on_failure=False)
    targets = irb120_targets(2, seed=7)
    mids = irb120_targets(2, seed=8)
    items = [{"target": t, "duration": 2.0, "via": [ci.Waypoint(time=1.0, target=m)]}
             for t, m in zip(targets, mids)]  # fmt: skip
    planner = ci.Planner(robot)
    ref = [planner.plan(i["target"], 2.0, via=i["via"], raise_on_failure=False) for i in items]
    got = ci.plan_many(robot, items, workers=2, chunksize=1, progress=False)
    assert_same(got, ref)
    assert all(r.controls.shape == (9, 6) for r in got)
