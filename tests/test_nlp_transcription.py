"""nlp.transcription: the symbolic states, objective and end pose against the exact
piecewise polynomial (motion.trajectory), a dense-grid integral and the numeric FK."""

from __future__ import annotations

import casadi as ca
import numpy as np

import casadi_interp as ci
from casadi_interp.nlp import rules, transcription
from casadi_interp.nlp.spec import ProblemSpec


def _symbols(n: int, k: int, m: int):
    X0, W, T = ca.MX.sym("X0", n, m), ca.MX.sym("w", k * m), ca.MX.sym("T")
    U = [W[i * m: (i + 1) * m].T for i in range(k)]
    return X0, W, T, U


def _case(n=4, k=5, m=2, seed=0):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, m)), rng.normal(size=(k, m)), 1.3


def test_knots_constraint_points_and_any_time_match_the_exact_polynomial():
    """knot_states, point_blocks and state_at give Trajectory.sample's derivatives (eqs. 5,
    9, 14-15) at the knots, the constraint points and times inside intervals."""
    n, k, m = 4, 5, 2
    X0n, Un, Tn = _case(n, k, m)
    traj = ci.Trajectory(Tn, X0n, Un)
    X0, W, T, U = _symbols(n, k, m)
    dt = T / k
    X = transcription.knot_states(X0, U, n, dt)
    fr = np.array([0.0, 0.25, 0.5])
    pts = transcription.point_blocks(X, U, n, fr, dt)
    t = ca.MX.sym("t")
    f = ca.Function("f", [X0, W, T, t], [ca.vertcat(*X), ca.vertcat(*pts),
                                         transcription.state_at(t, X, U, n, dt)])  # fmt: skip
    times = [0.0, 0.1, 0.27, 0.53, 0.9, Tn]  # no inner knot: there the intervals differ
    for tt in times:
        knots, blocks, at = (np.asarray(v) for v in f(X0n, Un.ravel(), Tn, tt))
        np.testing.assert_allclose(at, traj.sample(tt)[0], atol=1e-10)
    knots = knots.reshape(k + 1, n, m)
    knot_t = np.arange(k + 1) * Tn / k
    for i, tk in enumerate(knot_t):
        np.testing.assert_allclose(knots[i], traj.sample(tk)[0][:n], atol=1e-10)
    blocks = blocks.reshape(-1, n + 1, m)
    pt_t = [(i + f_) * Tn / k for i in range(k) for f_ in [*fr, 1.0]]
    assert blocks.shape[0] == len(pt_t)
    for b, tp in zip(blocks, pt_t):
        np.testing.assert_allclose(b[:n], traj.sample(tp)[0][:n], atol=1e-10)


def test_the_jerk_objective_is_the_integral_of_jerk_squared():
    """smoothness ("jerk", order 4) equals ∫ |q⃛|² dt by Simpson's rule on a dense grid."""
    n, k, m = 4, 4, 2
    X0n, Un, Tn = _case(n, k, m, seed=2)
    X0, W, T, U = _symbols(n, k, m)
    dt = T / k
    X = transcription.knot_states(X0, U, n, dt)
    spec = ProblemSpec(order=n, intervals=k)
    robot = ci.load_robot("irb120")
    obj = ca.Function("obj", [X0, W, T], [transcription.smoothness(spec, robot, X, U, dt)])
    traj = ci.Trajectory(Tn, X0n, Un)
    total = 0.0
    for i in range(k):  # Simpson per interval: the jerk is a polynomial of degree 1 there
        a, b = i * Tn / k, (i + 1) * Tn / k
        t = np.linspace(a + 1e-13, b - 1e-13, 3)
        j2 = (traj.sample(t)[:, 3, :] ** 2).sum(axis=1)
        total += (b - a) / 6 * (j2[0] + 4 * j2[1] + j2[2])
    np.testing.assert_allclose(float(obj(X0n, Un.ravel(), Tn)), total, rtol=1e-9)


def test_limit_rows_divide_each_family_by_its_scale(irb120):
    """The velocity rows are q̇ / v_max at each point; the labels name family, joint, time."""
    spec = ProblemSpec(order=4, intervals=4, constraint_points=1)
    n, k, m = 4, 4, 6
    X0n, Un, Tn = _case(n, k, m, seed=3)
    X0, W, T, U = _symbols(n, k, m)
    X = transcription.knot_states(X0, U, n, T / k)
    pts = transcription.point_blocks(X, U, n, rules.point_fractions(spec)[:-1], T / k)
    pt = rules.point_times(spec)
    rows, labels = transcription.limit_rows(irb120, spec, pts, pt)
    vals = np.asarray(ca.Function("r", [X0, W, T], [ca.vertcat(*rows)])(X0n, Un.ravel(), Tn))
    traj = ci.Trajectory(Tn, X0n, Un)
    vel = [i for i, lab in enumerate(labels) if lab[0] == "velocity" and lab[1] == 2]
    assert len(vel) == pt.size
    want = [traj.sample(min(t * Tn, Tn))[0][1, 2] / irb120.v_max[2] for t in pt]
    np.testing.assert_allclose(vals[vel].ravel(), want, atol=1e-10)
    assert [labels[i][2] for i in vel] == list(pt)


def test_end_pose_is_the_fk_and_its_error_vanishes_at_the_own_rotation(irb120):
    q, qd = np.array([0.3, -0.2, 0.1, 0.5, -0.4, 0.2]), np.full(6, 0.1)
    end, last = ca.MX.sym("end", 3, 6), ca.MX.sym("u", 1, 6)
    rot = ca.MX.sym("R", 9)
    f = ca.Function("e", [end, rot, last], list(transcription.end_pose(irb120, end, rot, last)))
    pose = irb120.fk(q)
    block = np.vstack([q, qd, np.zeros(6)])
    Tk, tw, err = (np.asarray(v) for v in f(block, pose[:3, :3].ravel(), np.zeros((1, 6))))
    np.testing.assert_allclose(Tk, pose, atol=1e-12)
    np.testing.assert_allclose(tw.ravel(), irb120.twist(q, qd), atol=1e-12)
    np.testing.assert_allclose(err.ravel(), 0, atol=1e-12)
    Rz = np.array([[np.cos(0.1), -np.sin(0.1), 0], [np.sin(0.1), np.cos(0.1), 0], [0, 0, 1]])
    err = np.asarray(f(block, (pose[:3, :3] @ Rz).ravel(), np.zeros((1, 6)))[2]).ravel()
    np.testing.assert_allclose(err, [0, 0, -np.sin(0.1)], atol=1e-12)  # ½ vee(RzᵀT − TᵀRz)
