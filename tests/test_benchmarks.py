"""The benchmark scripts run and write what they promise; witnessed targets are truly witnessed."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import casadi_interp as ci

from .oracles import UR5, PinIRB120, pin_urdf_rnea, quintic_bpoly

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))

import compare_solvers  # noqa: E402
import random_targets  # noqa: E402


def _run(*args, timeout=150):
    env = {**os.environ, "PYTHONPATH": str(BENCH.parent)}
    return subprocess.run(
        [sys.executable, str(BENCH / "compare_solvers.py"), *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_compare_solvers_quick_writes_one_row_per_problem_and_solver(tmp_path):
    """--quick with N = 1: CSV and markdown exist, have the expected columns, and hold exactly
    one row per (problem, solver, backend), the conventional baseline included."""
    robots = ["irb120", "ur5"]
    proc = _run(
        "--quick",
        "--n",
        "1",
        "--repeats",
        "1",
        "--solvers",
        "ipopt",
        "--no-codegen",
        "--robots",
        *robots,
        "--seed",
        "3",
        "--out",
        str(tmp_path),
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    with open(tmp_path / "compare_solvers_quick.csv", newline="") as f:
        reader = csv.DictReader(f)
        assert reader.fieldnames == compare_solvers.COLUMNS
        rows = list(reader)
    problems = [("irb120", "table4"), ("irb120", "rand00")]
    problems += [("ur5", "rand00")] if "ur5" in robots else []
    keys = [(r["robot"], r["problem"], r["solver"], r["backend"]) for r in rows]
    expected = {
        (rb, p, s, b)
        for rb, p in problems
        for s, b in (("ik+quintic", "ik+quintic"), ("ipopt", "in-memory"))
    }
    assert len(keys) == len(set(keys)) and set(keys) == expected
    for r in rows:
        assert r["status"] not in ("", "error", "build error"), r
        assert r["success"] in ("True", "False")
        if r["solver"] == "ipopt":
            assert int(r["iterations"]) > 0 and float(r["solve_median_s"]) > 0
            assert float(r["jerk2_integral"]) > 0 and r["ratio_torque"] != ""
    md = (tmp_path / "compare_solvers_quick.md").read_text()
    for needle in (
        "from the paper, another machine",
        "## Summary per robot and solver",
        "git commit",
        "casadi",
        "numpy",
        "ik+quintic",
        "**complete**",
    ):
        assert needle in md
    assert (tmp_path / "compare_solvers_quick.png").stat().st_size > 1000


@pytest.mark.parametrize("flag, name", [("--solvers", "nosuch"), ("--robots", "r2d2")])
def test_unknown_names_give_one_line_and_exit_2(tmp_path, flag, name):
    proc = _run(flag, name, "--out", str(tmp_path), timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and name in lines[0] and "valid:" in lines[0]
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("robot_name", ["irb120", "ur5"])
def test_witnessed_targets_pass_an_independent_dense_check(robot_name):
    """Every witness (SciPy's quintic, Pinocchio torques, 1 kHz) stays within every limit,
    FK(q*) and J(q*) q̇* give the target, q* and q̇* lie in the sampled boxes."""
    if robot_name == "ur5":
        robot = ci.load_robot(UR5, base="base_link", tip="tool0")
        pytest.importorskip("pinocchio")
        rnea = pin_urdf_rnea(UR5)
    else:
        pytest.importorskip("pinocchio")
        robot, pin = ci.load_robot("irb120"), PinIRB120()
        rnea = pin.rnea
    T, frac, vfrac = 2.0, 0.8, 0.1
    out = random_targets.witnessed_targets(robot, 5, seed=11, duration=T, frac=frac, vfrac=vfrac)
    assert len(out) == 5
    t = np.linspace(0.0, T, 2001)
    mid, half = 0.5 * (robot.q_min + robot.q_max), 0.5 * (robot.q_max - robot.q_min)
    for target, qs, vs in out:
        assert np.all(np.abs(qs - mid) <= frac * half) and np.all(np.abs(vs) <= vfrac * robot.v_max)
        q, qd, qdd = quintic_bpoly(np.zeros(robot.dof), qs, vs, T, t)
        assert np.all(q >= robot.q_min) and np.all(q <= robot.q_max)
        assert np.all(np.abs(qd) <= robot.v_max)
        tau = np.array([rnea(a, b, c) for a, b, c in zip(q, qd, qdd)])
        assert np.all(np.abs(tau) <= robot.tau_max * (1 + 1e-9))
        np.testing.assert_allclose(q[-1], qs, atol=1e-12)
        np.testing.assert_allclose(qd[-1], vs, atol=1e-12)
        F = robot.fk(qs)
        np.testing.assert_allclose(F[:3, 3], target.position, atol=1e-12)
        np.testing.assert_allclose(F[:3, :3], target.orientation, atol=1e-9)
        np.testing.assert_allclose(robot.jacobian(qs) @ vs, target.twist, atol=1e-12)


def test_witnessed_targets_are_seeded():
    robot = ci.load_robot("irb120")
    a = random_targets.witnessed_targets(robot, 3, seed=5)
    b = random_targets.witnessed_targets(robot, 3, seed=5)
    c = random_targets.witnessed_targets(robot, 3, seed=6)
    assert all(np.array_equal(x[1], y[1]) and np.array_equal(x[2], y[2]) for x, y in zip(a, b))
    assert not np.array_equal(a[0][1], c[0][1])


def test_witnessed_targets_refuse_an_impossible_request():
    """A duration far too short for any draw ends with a clear error, not an endless loop."""
    robot = ci.load_robot("irb120")
    with pytest.raises(ValueError, match="witnessed targets in 50 draws"):
        random_targets.witnessed_targets(robot, 2, seed=0, duration=0.05, max_draws=50)


def test_jerk_integrals_are_exact():
    """∫ jerk² from Gauss–Legendre equals a fine trapezoid rule (trajectory and quintic)."""
    rng = np.random.default_rng(2)
    traj = ci.Trajectory(2.0, rng.normal(size=(4, 3)), rng.normal(size=(6, 3)))
    t = np.linspace(0, 2.0, 600_001)
    ref = np.trapezoid(np.sum(traj.jerk(t) ** 2, axis=1), t)
    assert compare_solvers.jerk2_trajectory(traj) == pytest.approx(ref, rel=1e-8)
    c = random_targets.quintic_coefficients(
        np.zeros(3), rng.normal(size=3), rng.normal(size=3), 2.0
    )
    jerk = random_targets.quintic_eval(c, t)[3]
    ref = np.trapezoid(np.sum(jerk**2, axis=1), t)
    assert compare_solvers.jerk2_quintic(c, 2.0) == pytest.approx(ref, rel=1e-8)


def test_bench_planner_random_part_writes_markdown_and_csv(tmp_path):
    """bench_planner.py (b) alone, 2 targets: the table and the CSV of per-target rows exist."""
    env = {**os.environ, "PYTHONPATH": str(BENCH.parent)}
    proc = subprocess.run(
        [
            sys.executable,
            str(BENCH / "bench_planner.py"),
            "--no-table4",
            "--random",
            "2",
            "--seed",
            "4",
            "--out",
            str(tmp_path),
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=150,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    md = (tmp_path / "bench_planner.md").read_text()
    assert "2 witnessed random IRB-120 targets" in md and "**complete**" in md
    with open(tmp_path / "bench_planner_random.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["problem"] for r in rows] == ["rand000", "rand001"]
    assert all(r["false_success"] in ("True", "False") for r in rows)


def test_bench_check_compares_the_old_and_new_check_and_writes_markdown(tmp_path):
    """bench_check.py on Table IV and 1 random target, 1 run: both checks agreed (the script
    exits non-zero otherwise) and the tables have both rows and the whole plans, in memory
    and with codegen=True, as ratios to the yardstick."""
    env = {**os.environ, "PYTHONPATH": str(BENCH.parent)}
    proc = subprocess.run([sys.executable, str(BENCH / "bench_check.py"), "--runs", "1", "--n",
                           "1", "--out", str(tmp_path)], env=env, capture_output=True, text=True,
                          timeout=150)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    md = (tmp_path / "bench_check.md").read_text()
    assert "| Table IV | 2005 | wall |" in md and "| 1 random targets" in md
    assert "Whole Table IV plans" in md and "the same clearance report" in md
    assert "| in memory |" in md and "| `codegen=True` |" in md and "Yardstick" in md


def test_path_judge_executes_samples_by_quintic_hermite():
    """Samples of one quintic, interpolated by path_judge.hermite, give that quintic back (and
    its derivatives) between the samples."""
    import path_judge

    rng = np.random.default_rng(3)
    c = rng.normal(size=(6, 2))
    ts = np.array([0.0, 0.13, 0.5, 0.61, 1.0])
    t = np.linspace(0.0, 1.0, 997)
    P = [np.polynomial.polynomial.Polynomial(c[:, j]) for j in range(2)]
    ref = [np.array([p.deriv(d)(t) for p in P]).T for d in range(4)]
    smp = [np.array([p.deriv(d)(ts) for p in P]).T for d in range(3)]
    out = path_judge.hermite(ts, *smp, t)
    for d in range(4):
        np.testing.assert_allclose(out[d], ref[d], atol=1e-9 * 10**d)


def test_path_judge_on_the_baseline_and_on_a_plain_plan():
    """One UR5 straight-line move of bench_paths: the baseline's IK points lie on the line (FK
    by the library), its sampled trajectory passes the judge with a tube far below 1 mm; a plain
    joint-space plan to the same target is judged to be within the limits (as the planner says)
    but off the line, and the judge's tube error (Pinocchio) equals the library's FK on the same
    grid."""
    pytest.importorskip("pinocchio")
    pytest.importorskip("toppra")
    import bench_paths
    import cartesian_baseline
    import path_judge

    robot = ci.load_robot("ur5")
    oracle = bench_paths.bc.Oracle(robot)
    mv = bench_paths.moves(robot, oracle, 1, 1, {})[0]
    pts, why = cartesian_baseline.cartesian_ik(robot, mv["q_start"], mv["p1"])
    assert why is None
    P = np.array([robot.fk(q)[:3, 3] for q in pts])
    assert path_judge.segment_distance(P, mv["p0"], mv["p1"]).max() < 1e-9
    np.testing.assert_allclose(P[-1], mv["p1"], atol=1e-9)
    fn = lambda q, v, a: oracle.pin.rnea(oracle.model, oracle.data, q, v, a)  # noqa: E731
    smp = cartesian_baseline.retime(robot, pts, torque_fn=fn)
    base = path_judge.judge(oracle, mv, path_judge.sampled_states(smp), 1e-3, 0.01)
    assert base["ok"] and base["tube_m"] < 1e-4 and base["orientation_rad"] < 1e-4
    target = ci.Target(position=mv["p1"], orientation=mv["R0"])
    res = ci.plan(robot, target, 2.0, q0=mv["q_start"], raise_on_failure=False)
    assert res.success
    states = path_judge.trajectory_states(res.trajectory)
    plain = path_judge.judge(oracle, mv, states, 1e-3, 0.01)
    assert plain["ok_motion"] and not plain["ok"]
    P = np.array([robot.fk(q)[:3, 3] for q in states[1]])
    ref = path_judge.segment_distance(P, mv["p0"], mv["p1"]).max()
    assert plain["tube_m"] == pytest.approx(ref, abs=1e-9) and ref > 1e-3


def test_bench_paths_quick_writes_markdown_and_csv(tmp_path):
    """bench_paths.py --quick: 2 IRB-120 moves, the three methods per move, every row judged."""
    pytest.importorskip("toppra")
    env = {**os.environ, "PYTHONPATH": str(BENCH.parent)}
    proc = subprocess.run([sys.executable, str(BENCH / "bench_paths.py"), "--quick", "--out",
                           str(tmp_path)], env=env, capture_output=True, text=True,
                          timeout=240)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    with open(tmp_path / "bench_paths_quick.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    keys = [(r["move"], r["method"]) for r in rows]
    methods = ["baseline", "baseline+tau", "casadi_interp"]
    assert keys == [(m, k) for m in ("m000", "m001") for k in methods]
    assert all(r["ok"] in ("True", "False") and float(r["time_s"]) > 0 for r in rows)
    assert all(r["tube_m"] != "" for r in rows if r["status"] != "failed")
    md = (tmp_path / "bench_paths_quick.md").read_text()
    assert "## Summary" in md and "git commit" in md and "wall time casadi_interp" in md


def _jounce_states(T, X0, U, t):
    """q, q̇, q̈ at times t of piecewise-constant jounce U (k, m) on k uniform intervals from the
    state X0 (4, m): exact Taylor steps in numpy (independent of casadi_interp.Trajectory)."""
    k = U.shape[0]
    h = T / k
    starts = [np.array(X0, float)]
    for i in range(k):  # the state at each knot
        x, u = starts[-1], U[i]
        starts.append(np.array([x[0] + h * x[1] + h**2 / 2 * x[2] + h**3 / 6 * x[3] + h**4 / 24 * u,
                                x[1] + h * x[2] + h**2 / 2 * x[3] + h**3 / 6 * u,
                                x[2] + h * x[3] + h**2 / 2 * u, x[3] + h * u]))  # fmt: skip
    out = []
    for ti in t:
        i = min(int(ti / h), k - 1)
        s, x, u = ti - i * h, starts[i], U[i]
        out.append([x[0] + s * x[1] + s**2 / 2 * x[2] + s**3 / 6 * x[3] + s**4 / 24 * u,
                    x[1] + s * x[2] + s**2 / 2 * x[3] + s**3 / 6 * u,
                    x[2] + s * x[3] + s**2 / 2 * u])  # fmt: skip
    return np.array(out).transpose(1, 0, 2)


def test_tight_cases_are_in_class_tight_and_end_at_their_target():
    """IRB-120: each case's own controls from its moving start (integrated here) stay within
    every position and velocity limit, peak at 0.85-0.95 of the velocity or torque limit
    (Pinocchio), and end at the target's pose and twist (Pinocchio)."""
    pytest.importorskip("pinocchio")
    import tight_targets

    robot, pin = ci.load_robot("irb120"), PinIRB120()
    cases = tight_targets.tight_cases(robot, 3, seed=1)
    assert len(cases) == 3
    for c in cases:
        assert np.abs(c.start[1:]).max() > 0  # a moving start
        t = np.linspace(0.0, c.duration, 1501)
        q, qd, qdd = _jounce_states(c.duration, c.start, c.controls, t)
        assert np.all(q >= robot.q_min) and np.all(q <= robot.q_max)
        tau = np.array([pin.rnea(a, b, d) for a, b, d in zip(q, qd, qdd)])
        peak = max(np.max(np.abs(qd) / robot.v_max), np.max(np.abs(tau) / robot.tau_max),
                   np.max(np.abs(qdd) / robot.a_max))  # fmt: skip
        assert 0.84 <= peak <= 0.951, peak  # the generator's 1 kHz grid vs this one
        F, tw = pin.pose_twist(q[-1], qd[-1])
        np.testing.assert_allclose(F[:3, 3], c.target.position, atol=1e-9)
        np.testing.assert_allclose(F[:3, :3], c.target.orientation, atol=1e-9)
        np.testing.assert_allclose(tw, c.target.twist, atol=1e-8)


def test_the_frozen_yardstick_nlp_solves_to_table4():
    """The frozen NLP is Table IV's (rest at q = 0, T = 2 s) and Ipopt's solution, integrated
    here, ends at the paper's target pose and twist (Pinocchio)."""
    pytest.importorskip("pinocchio")
    import json

    import yardstick

    nums = json.loads(yardstick.NUMBERS.read_text())
    p = np.array(nums["p"])
    assert np.all(p[:24] == 0.0) and p[-1] == 2.0
    dt, st = yardstick.solve_once()
    assert st["success"] and dt > 0
    S, args = yardstick._solver()
    U = np.asarray(S(**args)["x"]).reshape(6, 6)
    q, qd, _ = _jounce_states(2.0, np.zeros((4, 6)), U, np.array([2.0]))
    F, tw = PinIRB120().pose_twist(q[-1], qd[-1])
    tgt = ci.paper_target()
    np.testing.assert_allclose(F[:3, 3], tgt.position, atol=1e-6)
    np.testing.assert_allclose(F[:3, :3], tgt.orientation, atol=1e-6)
    np.testing.assert_allclose(tw, tgt.twist, atol=1e-6)


def test_bench_targets_quick_writes_its_targets_and_rows(tmp_path):
    """bench_targets.py --quick on the IRB-120: the yardstick line, the targets table and one CSV
    row per plan (Table IV, witnessed, tight); no reported success fails the independent check."""
    env = {**os.environ, "PYTHONPATH": str(BENCH.parent)}
    proc = subprocess.run([sys.executable, str(BENCH / "bench_targets.py"), "--quick", "--robots",
                           "irb120", "--no-codegen", "--out", str(tmp_path)], env=env,
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-2000:]
    md = (tmp_path / "bench_targets_quick.md").read_text()
    assert "Yardstick (benchmarks/yardstick.py" in md and "## Targets" in md
    with open(tmp_path / "bench_targets_quick.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    parts = [r["part"] for r in rows]
    assert parts.count("table4") == 3 and parts.count("witnessed") == 3
    assert parts.count("tight") == 2
    assert all(r["false_success"] != "True" for r in rows)
    assert all(float(r["ratio_to_yardstick"]) > 0 for r in rows)


def test_check_samples_judges_a_sampled_trajectory_between_its_samples():
    """bench_common.check_samples (the peers' judge): a witness's quintic passes; the same path
    2.5x faster breaks a limit; a start away from q0 misses."""
    pytest.importorskip("pinocchio")
    import bench_common as bc

    robot = ci.load_robot("irb120")
    oracle = bc.Oracle(robot)
    (target, qs, vs), = random_targets.witnessed_targets(robot, 1, seed=2)  # fmt: skip
    c = random_targets.quintic_coefficients(np.zeros(6), qs, vs, 2.0)
    t = np.linspace(0, 2.0, 2001)
    q, qd, qdd, jerk = random_targets.quintic_eval(c, t)
    assert bc.check_samples(oracle, target, q, qd, qdd, jerk, q0=np.zeros(6))["ok"]
    k = 2.5  # the same path in T / k: q̇ k, q̈ k², q⃛ k³ (the end twist k times too)
    fast = bc.check_samples(oracle, target, q, k * qd, k**2 * qdd, k**3 * jerk)
    assert not fast["limits_ok"] and fast["worst_ratio"] > 1
    assert not bc.check_samples(oracle, target, q, qd, qdd, jerk, q0=np.full(6, 0.1))["ok"]
