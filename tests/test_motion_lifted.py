"""Tests for casadi_interp.motion.lifted (paper eqs. 5-11, several joints)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from casadi_interp.errors import InputError
from casadi_interp.motion.lifted import block_diagonal, knot_states, lifted_maps


def _rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def _by_expm(order: int, h: float) -> tuple[np.ndarray, np.ndarray]:
    """One joint's (A, B) over h: exp of the chain's augmented matrix [[S, e_n], [0, 0]] · h
    (S the shift: q^(r)' = q^(r+1))."""
    M = np.zeros((order + 1, order + 1))
    M[np.arange(order), np.arange(1, order + 1)] = 1.0
    E = expm(M * h)
    return E[:order, :order], E[:order, order]


@pytest.mark.parametrize("order", [1, 2, 4])
@pytest.mark.parametrize("dof", [1, 3])
def test_block_diagonal_paper_ordering(order: int, dof: int) -> None:
    dt = 0.2
    aa, bb = block_diagonal(order, dof, dt)
    a_ref, b_ref = _by_expm(order, dt)
    assert aa.shape == (dof * order, dof * order)
    assert bb.shape == (dof * order, dof)
    aa_ref = np.zeros_like(aa)
    bb_ref = np.zeros_like(bb)
    for j in range(dof):
        block = slice(j * order, (j + 1) * order)
        aa_ref[block, block] = a_ref
        bb_ref[block, j] = b_ref
    np.testing.assert_allclose(aa, aa_ref, rtol=1e-15, atol=0)
    np.testing.assert_allclose(bb, bb_ref, rtol=1e-15, atol=0)


@pytest.mark.parametrize(
    ("order", "dof", "intervals"), [(1, 1, 1), (2, 3, 4), (3, 2, 5), (4, 6, 3)]
)
def test_lifted_maps_match_stepping_eq5(order: int, dof: int, intervals: int) -> None:
    rng = _rng(10 * order + dof)
    dt = 0.31
    aa, bb = block_diagonal(order, dof, dt)
    m_cal, n_cal = lifted_maps(order, dof, intervals, dt)
    assert m_cal.shape == (intervals * dof * order, dof * order)
    assert n_cal.shape == (intervals * dof * order, intervals * dof)
    x0 = rng.normal(size=dof * order)
    us = rng.normal(size=(intervals, dof))
    stepped = []
    x = x0
    for i in range(intervals):
        x = aa @ x + bb @ us[i]
        stepped.append(x)
    np.testing.assert_allclose(m_cal @ x0 + n_cal @ us.ravel(), np.concatenate(stepped), rtol=1e-12)
    # Strictly upper block triangle of Ncal is zero (causality, eq. 11).
    size = dof * order
    for i in range(intervals):
        for j in range(i + 1, intervals):
            block = n_cal[i * size : (i + 1) * size, j * dof : (j + 1) * dof]
            np.testing.assert_array_equal(block, 0.0)


@pytest.mark.parametrize(
    ("order", "dof", "intervals"), [(1, 2, 3), (2, 1, 4), (3, 6, 6), (5, 2, 7)]
)
def test_knot_states_equal_lifted_map(order: int, dof: int, intervals: int) -> None:
    rng = _rng(order + 100 * intervals)
    dt = 0.17
    start = rng.normal(size=(order, dof))
    controls = rng.normal(size=(intervals, dof))
    knots = knot_states(start, controls, dt)
    assert knots.shape == (intervals + 1, order, dof)
    np.testing.assert_array_equal(knots[0], start)
    m_cal, n_cal = lifted_maps(order, dof, intervals, dt)
    x0 = start.T.reshape(-1)  # paper ordering: joint-major [q, q', ...] per joint
    lifted = (m_cal @ x0 + n_cal @ controls.reshape(-1)).reshape(intervals, dof, order)
    np.testing.assert_allclose(knots[1:], lifted.transpose(0, 2, 1), rtol=1e-12, atol=1e-13)


def test_knot_states_do_not_alias_inputs() -> None:
    start = np.zeros((2, 2))
    controls = np.ones((3, 2))
    knots = knot_states(start, controls, 0.5)
    knots[0, 0, 0] = 5.0
    assert start[0, 0] == 0.0


@pytest.mark.parametrize("dt", [0.0, -0.1, float("nan"), float("inf"), "0.1", None])
def test_bad_dt_raises(dt: object) -> None:
    with pytest.raises(InputError, match="dt"):
        block_diagonal(2, 2, dt)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="dt"):
        knot_states(np.zeros((2, 2)), np.zeros((3, 2)), dt)  # type: ignore[arg-type]


def test_bad_dof_and_intervals_raise() -> None:
    with pytest.raises(InputError, match="dof"):
        block_diagonal(2, 0, 0.1)
    with pytest.raises(InputError, match="intervals"):
        lifted_maps(2, 2, 0, 0.1)


def test_knot_states_bad_inputs() -> None:
    with pytest.raises(InputError, match="start"):
        knot_states(np.zeros(3), np.zeros((2, 3)), 0.1)
    with pytest.raises(InputError, match="controls"):
        knot_states(np.zeros((2, 3)), np.zeros((2, 2)), 0.1)
    with pytest.raises(InputError, match="controls"):
        knot_states(np.zeros((2, 3)), np.zeros((0, 3)), 0.1)
    with pytest.raises(InputError, match="start"):
        knot_states([[0.0, float("nan")]], np.zeros((2, 2)), 0.1)
    with pytest.raises(InputError, match="controls"):
        knot_states(np.zeros((1, 2)), [[0.0, float("inf")]], 0.1)
    with pytest.raises(InputError, match="start"):
        knot_states(np.zeros((1, 2), dtype=complex), np.zeros((2, 2)), 0.1)
