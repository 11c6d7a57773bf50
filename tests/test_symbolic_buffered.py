"""symbolic.buffered: a Function evaluated through its buffer equals its ordinary call."""

from __future__ import annotations

import casadi as ca
import numpy as np

from casadi_interp.symbolic.buffered import Buffered


def test_buffered_equals_the_call_and_returns_copies():
    """Matrix inputs (numpy: the transposed shape of the column-major matrix), several outputs:
    equal to ``fn(...)`` on random inputs; a returned array is not the buffer (a second call
    leaves it as it was)."""
    a, b = ca.SX.sym("a", 3, 2), ca.SX.sym("b", 4)
    fn = ca.Function("f", [a, b], [ca.sin(a) * b[0], ca.mtimes(a.T, a), ca.sumsqr(b)])
    ev = Buffered(fn)
    rng = np.random.default_rng(0)
    A, B = rng.normal(size=(3, 2)), rng.normal(size=4)
    got = ev(A.T, B)
    want = [np.asarray(o) for o in fn(A, B)]
    for g, w in zip(got, want):
        assert np.array_equal(g, w.T.reshape(g.shape))
    kept = got[0].copy()
    ev(2 * A.T, B)
    assert np.array_equal(got[0], kept)


def test_buffered_robot_dynamics_equal_the_call(irb120):
    """The IRB-120's inverse dynamics through the buffer: the ordinary call's torques."""
    fn = irb120.symbolic["inverse_dynamics"]
    ev = Buffered(fn)
    q, qd, qdd = np.random.default_rng(1).normal(size=(3, 6))
    assert np.array_equal(ev(q, qd, qdd)[0].ravel(), np.asarray(fn(q, qd, qdd)).ravel())
