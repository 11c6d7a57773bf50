"""verify: the dense check with the numpy RNEA against the CasADi torques, violations and ratios."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.check import verify
from casadi_interp.motion.trajectory import Trajectory


@pytest.mark.parametrize("case", range(4))
def test_dense_check_gives_the_same_result_as_with_the_casadi_torques(irb120, case, monkeypatch):
    """verify.check with the numpy RNEA against the same check on the CasADi RNEA (map)."""
    rng = np.random.default_rng(case)
    X0 = np.zeros((4, irb120.dof))
    U = rng.normal(scale=[2.0, 20.0, 400.0, 200.0][case], size=(6, irb120.dof))
    traj = Trajectory([2.0, 2.0, 1.0, 0.7][case], X0, U, robot=irb120)
    new = verify.check(traj, irb120, ci.paper_target())

    def casadi_torques(robot, q, qd, qdd):  # (m, N) columns
        return np.asarray(robot.symbolic["inverse_dynamics"].map(q.shape[1])(q, qd, qdd))

    monkeypatch.setattr(verify.rnea, "inverse_dynamics_cols", casadi_torques)
    old = verify.check(traj, irb120, ci.paper_target())
    assert len(new.violations) == len(old.violations)
    for a, b in zip(new.violations, old.violations):
        assert (a.joint_index, a.quantity, a.time) == (b.joint_index, b.quantity, b.time)
        assert abs(a.value - b.value) <= 1e-9 * (1 + abs(b.value))
    assert new.max_ratio.keys() == old.max_ratio.keys()
    for k in new.max_ratio:
        assert abs(new.max_ratio[k] - old.max_ratio[k]) <= 1e-12 * (1 + old.max_ratio[k])
    assert case == 0 or any(v.quantity == "torque" for v in new.violations), new.violations


# ---- the batched check decides as the per-quantity, per-joint check did ----------------------


def _bench_check():
    import sys
    from pathlib import Path

    bench = str(Path(__file__).resolve().parents[1] / "benchmarks")
    if bench not in sys.path:
        sys.path.insert(0, bench)
    import bench_check  # the frozen cf12bfe check, the benchmark's baseline
    import random_targets

    return bench_check, random_targets


def _time_scaled(traj, lam: float) -> Trajectory:
    """The same path λ times faster: q_λ(t) = q(λ t) (derivative d scaled by λ^d)."""
    n = traj.order
    X0 = traj.start * (lam ** np.arange(n))[:, None]
    return Trajectory(traj.duration / lam, X0, traj.controls * lam**n)


@pytest.fixture(scope="module")
def plans():
    """(name, robot, target, trajectory): Table IV, 3 random witnessed IRB-120 targets, a UR5
    and a Panda plan, and the Table IV path sped up until its velocity breaks the limit by
    1e-4 between knots (torque limits ×100, so that the velocity is what breaks)."""
    import dataclasses

    _, rt = _bench_check()
    irb, ur5, panda = (ci.load_robot(n) for n in ("irb120", "ur5", "panda"))
    t4 = ci.paper_target()
    out = [("Table IV", irb, t4, ci.plan(irb, t4, 2.0).trajectory)]
    for i, (tg, _, _) in enumerate(rt.witnessed_targets(irb, 3, 5, duration=2.0)):
        out.append((f"random {i}", irb, tg, ci.plan(irb, tg, 2.0, raise_on_failure=False)
                    .trajectory))  # fmt: skip
    (tg, _, _), = rt.witnessed_targets(ur5, 1, 3, duration=2.0)
    out.append(("ur5", ur5, tg, ci.plan(ur5, tg, 2.0, raise_on_failure=False).trajectory))
    home = np.asarray(panda.home, float)
    (tg, _, _), = rt.witnessed_targets(panda, 1, 4, duration=2.0, start=home)
    out.append(("panda", panda, tg,
                ci.plan(panda, tg, 2.0, q0=home, raise_on_failure=False).trajectory))
    strong = dataclasses.replace(irb, limits=dataclasses.replace(
        irb.limits, tau_max=100 * irb.limits.tau_max))  # fmt: skip
    base = out[0][3]
    lo, hi = 1.0, 3.0
    for _ in range(60):  # the speed-up where the velocity ratio is 1 + 1e-4
        lam = 0.5 * (lo + hi)
        r = verify.check(_time_scaled(base, lam), strong, t4).max_ratio["velocity"]
        lo, hi = (lo, lam) if r > 1 + 1e-4 else (lam, hi)
    out.append(("between knots", strong, t4, _time_scaled(base, hi)))
    return out


def test_batched_check_finds_the_same_violations_as_the_per_joint_check(plans):
    """On every plan, and on each sped up 2.5× (violations of several quantities and joints):
    the same violations (joint, quantity, sample, value), ratios, goal errors and verdict as
    the frozen per-quantity, per-joint check with the 3-vector RNEA."""
    bench, _ = _bench_check()
    broken = 0
    for name, robot, target, traj in plans + [(f"{n} x2.5", r, tg, _time_scaled(tr, 2.5))
                                              for n, r, tg, tr in plans]:  # fmt: skip
        new, old = verify.check(traj, robot, target), bench.old_check(traj, robot, target)
        broken += len(new.violations)
        assert new.n_samples == old.n_samples >= 50 * traj.intervals + 1, name
        assert bench.same_decisions(new, old) == [], name
        for a, b in zip(new.violations, old.violations):
            assert (a.joint_index, a.quantity, a.time, a.limit) == (
                b.joint_index, b.quantity, b.time, b.limit), name  # fmt: skip
    assert broken >= 20  # the comparison saw many violations, not only clean plans


def test_a_limit_broken_between_knots_only_is_found_where_the_knots_are_clean(plans):
    """The sped-up path breaks the velocity limit only between knots: the dense check names the
    joint and a time away from every knot, a knots-only check finds nothing."""
    name, robot, target, traj = plans[-1]
    chk = verify.check(traj, robot, target)
    vel = [v for v in chk.violations if v.quantity == "velocity"]
    assert vel and not chk.ok
    assert all(np.min(np.abs(traj.knot_times - v.time)) > 1e-3 for v in vel)
    assert all(abs(v.value) > abs(v.limit) for v in vel)
    knots = verify.check(traj, robot, target, points_per_interval=1, rate=1e-3)
    assert knots.n_samples == traj.intervals + 1 and not knots.violations


def test_dense_samples_equal_sample_on_the_dense_grid():
    """Trajectory.dense_samples: the times of dense_times and the derivatives of sample there
    (orders 1-4, several grids), to round-off."""
    rng = np.random.default_rng(3)
    for order, k, T in ((1, 3, 0.7), (2, 7, 1.3), (3, 5, 2.0), (4, 13, 10.0)):
        traj = Trajectory(T, rng.normal(size=(order, 3)), rng.normal(size=(k, 3)))
        for ppi, rate in ((50, 1000.0), (5, 100.0), (1, 1.0)):
            t, D = traj.dense_samples(ppi, rate)
            assert np.array_equal(t, traj.dense_times(ppi, rate))
            S = traj.sample(t).transpose(1, 2, 0)
            assert D.shape == S.shape
            assert np.abs(D - S).max() <= 1e-13 * (1 + np.abs(S).max())
            for top in range(order + 2):  # the leading rows alone: the same numbers
                t2, D2 = traj.dense_samples(ppi, rate, top=top)
                assert np.array_equal(t2, t) and np.array_equal(D2, D[: top + 1])


def test_numpy_flange_pose_and_twist_equal_the_robots():
    """verify.flange_pose_twist (the check's own FK) equals robot.fk / robot.twist."""
    rng = np.random.default_rng(4)
    for robot in (ci.load_robot(n) for n in ("irb120", "ur5", "panda")):
        for _ in range(5):
            q, qd = rng.uniform(-2, 2, robot.dof), rng.uniform(-2, 2, robot.dof)
            T, tw = verify.flange_pose_twist(robot, q, qd)
            assert np.abs(T - robot.fk(q)).max() <= 1e-12
            assert np.abs(tw - robot.twist(q, qd)).max() <= 1e-12


# ---- against Pinocchio and a plain per-sample loop (no code of this package in the oracle) ----


def _ur5_with_pinocchio():
    """The UR5 URDF chain and Pinocchio's τ(q, q̇, q̈) of the same chain (gravity in base axes)."""
    pin = pytest.importorskip("pinocchio")
    from .oracles import UR5, pin_q, pin_reduced, pin_v

    robot = ci.load_robot(str(UR5), base="base_link", tip="tool0")
    model = pin_reduced(UR5, robot)
    data = model.createData()
    fb = model.getFrameId("base_link")
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    model.gravity.linear = data.oMf[fb].rotation @ robot.gravity

    def tau(q, qd, qdd):
        return pin.rnea(model, data, pin_q(model, robot, q), pin_v(model, robot, qd),
                        pin_v(model, robot, qdd)).copy()  # fmt: skip

    return robot, tau


def _plain_samples(X0: np.ndarray, U: np.ndarray, T: float, t: np.ndarray) -> np.ndarray:
    """q, q̇, …, q^(n) at the times t (N, n+1, dof) from the definition (eqs. 14-15): the knots
    stepped one interval at a time, then each sample's Taylor sum, in plain loops."""
    from math import factorial

    n, k = X0.shape[0], U.shape[0]
    dt = T / k
    knots = [np.array(X0, float)]
    for i in range(k):
        x = knots[-1]
        knots.append(np.array([sum(dt ** (j - d) / factorial(j - d) * x[j] for j in range(d, n))
                               + dt ** (n - d) / factorial(n - d) * U[i] for d in range(n)]))
    out = np.empty((len(t), n + 1, X0.shape[1]))
    for s_i, ts in enumerate(t):
        i = min(int(ts // dt), k - 1)
        s, x = ts - i * dt, knots[i]
        for d in range(n + 1):
            out[s_i, d] = (sum(s ** (j - d) / factorial(j - d) * x[j] for j in range(d, n))
                           + s ** (n - d) / factorial(n - d) * U[i])  # fmt: skip
    return out


def _plain_check(robot, t, S, tau):
    """The dense check's limit decisions written out per quantity, joint and sample: {(joint,
    quantity): (time, value, limit)} of the worst excess beyond the slack, and max_ratio."""
    lim, n = robot.limits, S.shape[1] - 1
    rows = [(name, S[:, d], lo, hi) for d, (name, lo, hi) in enumerate(
        [("position", lim.q_min, lim.q_max), ("velocity", -lim.v_max, lim.v_max),
         ("acceleration", -lim.a_max, lim.a_max), ("jerk", -lim.j_max, lim.j_max)]) if d <= n]
    rows.append(("torque", tau, -lim.tau_max, lim.tau_max))
    rows = [r for r in rows if np.isfinite(r[2]).any() or np.isfinite(r[3]).any()]
    hits, ratios = {}, {}
    for name, vals, lo, hi in rows:
        worst_ratio = 0.0
        for j in range(robot.dof):
            lo_s = lo[j] - verify.LIMIT_RTOL * abs(lo[j]) - verify.LIMIT_ATOL
            hi_s = hi[j] + verify.LIMIT_RTOL * abs(hi[j]) + verify.LIMIT_ATOL
            best, at = 0.0, None
            for i in range(len(t)):
                v = vals[i, j]
                ratio = (abs(v - 0.5 * (lo[j] + hi[j])) / (0.5 * (hi[j] - lo[j]))
                         if name == "position" else abs(v) / hi[j])  # fmt: skip
                worst_ratio = max(worst_ratio, ratio)
                over = max(v - hi_s, lo_s - v)
                if over > best:
                    best, at = over, i
            if at is not None:
                v = vals[at, j]
                hits[(j, name)] = (t[at], v, hi[j] if v > hi[j] else lo[j])
        ratios[name] = worst_ratio
    return hits, ratios


@pytest.mark.parametrize("seed", [0, 1])
def test_dense_check_equals_pinocchio_and_a_plain_loop_on_the_ur5_urdf(seed):
    """Random order-4 motions of the UR5 URDF from a moving start (torque limits lowered so
    that several joints break them): every violation (joint, quantity, sample time, value,
    limit) and every max_ratio equal a plain per-sample loop on Pinocchio's RNEA and the
    trajectory's definition."""
    import dataclasses

    robot, pin_tau = _ur5_with_pinocchio()
    robot = dataclasses.replace(robot, limits=dataclasses.replace(
        robot.limits, tau_max=0.5 * robot.limits.tau_max))  # fmt: skip
    rng = np.random.default_rng(seed)
    X0 = np.vstack([rng.uniform(-1.5, 1.5, robot.dof), rng.normal(scale=0.5, size=(3, robot.dof))])
    U = rng.normal(scale=60.0, size=(6, robot.dof))
    traj = Trajectory(1.7, X0, U, robot=robot)
    chk = verify.check(traj, robot, ci.paper_target())
    t = traj.dense_times()
    assert len(t) == chk.n_samples >= 1700
    S = _plain_samples(X0, U, 1.7, t)
    tau = np.array([pin_tau(*s[:3]) for s in S])
    hits, ratios = _plain_check(robot, t, S, tau)
    got = {(v.joint_index, v.quantity): v for v in chk.violations}
    assert got.keys() == hits.keys() and len(hits) >= 3
    assert {q for _, q in hits} >= {"torque"}
    for key, (time, value, limit) in hits.items():
        v = got[key]
        assert (v.time, v.limit) == (time, limit), key
        assert abs(v.value - value) <= 1e-9 * (1 + abs(value)), key
    assert chk.max_ratio.keys() == ratios.keys()
    for key, r in ratios.items():
        assert abs(chk.max_ratio[key] - r) <= 1e-9 * (1 + r), key


def test_a_torque_limit_broken_only_between_knots_is_found_at_its_sample():
    """τ_max of one UR5 joint set between its largest |τ| at the knots and on the dense grid
    (Pinocchio): the check names that joint's torque at a time away from every knot, with
    Pinocchio's value there; the same check on the knots alone finds nothing."""
    import dataclasses

    robot, pin_tau = _ur5_with_pinocchio()
    rng = np.random.default_rng(7)
    X0 = np.vstack([rng.uniform(-1.0, 1.0, robot.dof), np.zeros((3, robot.dof))])
    U = rng.normal(scale=40.0, size=(5, robot.dof))
    traj = Trajectory(2.0, X0, U, robot=robot)
    t = traj.dense_times()
    S = _plain_samples(X0, U, 2.0, t)
    tau = np.abs(np.array([pin_tau(*s[:3]) for s in S]))
    on_knots = np.isin(t, traj.knot_times)
    dense, knots = tau.max(axis=0), tau[on_knots].max(axis=0)
    j = int(np.argmax(dense / knots))
    assert dense[j] > 1.01 * knots[j]
    limit = np.full(robot.dof, 1e6)
    limit[j] = 0.5 * (dense[j] + knots[j])
    robot = dataclasses.replace(robot, limits=dataclasses.replace(robot.limits, tau_max=limit))
    chk = verify.check(traj, robot, ci.paper_target())
    hits = [v for v in chk.violations if v.quantity == "torque"]
    assert [v.joint_index for v in hits] == [j]
    i = int(np.argmax(tau[:, j]))
    assert hits[0].time == t[i] and np.min(np.abs(traj.knot_times - hits[0].time)) > 1e-3
    assert abs(abs(hits[0].value) - tau[i, j]) <= 1e-9 * tau[i, j]
    coarse = verify.check(traj, robot, ci.paper_target(), points_per_interval=1, rate=1e-3)
    assert coarse.n_samples == traj.intervals + 1
    assert not [v for v in coarse.violations if v.quantity == "torque"]
