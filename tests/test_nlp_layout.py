"""nlp.layout: the parameter vector's parts round-trip, numerically and symbolically."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from casadi_interp.nlp.layout import ParameterLayout


def _parts(layout: ParameterLayout, rng: np.random.Generator):
    return (rng.normal(size=(layout.order, layout.dof)), rng.normal(size=layout.n_goal_only),
            rng.normal(size=layout.n_obstacle), rng.normal(size=layout.n_path),
            rng.uniform(size=layout.n_via), 1.7)  # fmt: skip


def test_pack_then_unpack_gives_the_parts_back():
    lay = ParameterLayout(order=3, dof=2, n_goal_only=5, n_obstacle=4, n_path=6, n_via=2)
    X0, goals, obs, paths, times, T = _parts(lay, np.random.default_rng(0))
    p = lay.pack(X0, goals, obs, paths, times, T)
    assert p.size == lay.n_p == 3 * 2 + 5 + 4 + 6 + 2 + 1
    X0b, numbers, times_b, Tb = lay.unpack(p)
    np.testing.assert_array_equal(X0b, X0)
    np.testing.assert_array_equal(numbers, np.r_[goals, obs, paths])  # n_goal: all three
    np.testing.assert_array_equal(times_b, times)
    assert Tb == T and lay.n_goal == 15


def test_the_symbolic_split_takes_the_same_slices_as_unpack():
    lay = ParameterLayout(order=2, dof=3, n_goal_only=4, n_obstacle=2, n_path=3, n_via=1)
    X0, goals, obs, paths, times, T = _parts(lay, np.random.default_rng(1))
    p = lay.pack(X0, goals, obs, paths, times, T)
    sym = ca.MX.sym("p", lay.n_p)
    parts = ca.Function("split", [sym], list(lay.split(sym)))(p)
    want = [X0, goals, obs, paths, times, [T]]
    for got, w in zip(parts, want):
        np.testing.assert_array_equal(np.asarray(got).reshape(np.shape(w)), w)


def test_pack_names_the_part_of_the_wrong_size():
    lay = ParameterLayout(order=1, dof=2, n_goal_only=3, n_obstacle=0, n_path=0, n_via=0)
    with pytest.raises(ValueError, match="goal numbers: 2 values for a layout of 3"):
        lay.pack(np.zeros(2), np.zeros(2), [], [], [], 1.0)
