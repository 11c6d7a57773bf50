"""Tests for casadi_interp.motion.integrator (paper eqs. 1-4, one joint)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from numpy.polynomial import Polynomial
from scipy.linalg import expm

from casadi_interp.errors import InputError
from casadi_interp.motion.integrator import taylor_matrices, transition_matrices


def _rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def _hand_written(order: int, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (1) integrated over one interval, written out by hand for n = 1..5."""
    if order == 1:
        return np.array([[1.0]]), np.array([h])
    if order == 2:
        return np.array([[1.0, h], [0.0, 1.0]]), np.array([h**2 / 2, h])
    if order == 3:
        a = [[1.0, h, h**2 / 2], [0.0, 1.0, h], [0.0, 0.0, 1.0]]
        return np.array(a), np.array([h**3 / 6, h**2 / 2, h])
    if order == 4:
        a = [
            [1.0, h, h**2 / 2, h**3 / 6],
            [0.0, 1.0, h, h**2 / 2],
            [0.0, 0.0, 1.0, h],
            [0.0, 0.0, 0.0, 1.0],
        ]
        return np.array(a), np.array([h**4 / 24, h**3 / 6, h**2 / 2, h])
    if order == 5:
        a = [
            [1.0, h, h**2 / 2, h**3 / 6, h**4 / 24],
            [0.0, 1.0, h, h**2 / 2, h**3 / 6],
            [0.0, 0.0, 1.0, h, h**2 / 2],
            [0.0, 0.0, 0.0, 1.0, h],
            [0.0, 0.0, 0.0, 0.0, 1.0],
        ]
        return np.array(a), np.array([h**5 / 120, h**4 / 24, h**3 / 6, h**2 / 2, h])
    raise AssertionError(order)


@pytest.mark.parametrize("order", [1, 2, 3, 4, 5])
@pytest.mark.parametrize("dt", [0.01, 0.37, 1.0, 2.5])
def test_transition_matrices_match_hand_written_eq1(order: int, dt: float) -> None:
    a_ref, b_ref = _hand_written(order, dt)
    a, b = transition_matrices(order, dt)
    assert a.shape == (order, order)
    assert b.shape == (order,)
    np.testing.assert_allclose(a, a_ref, rtol=1e-15, atol=0)
    np.testing.assert_allclose(b, b_ref, rtol=1e-15, atol=0)


@pytest.mark.parametrize("order", range(1, 8))
def test_transition_matrices_match_matrix_exponential(order: int) -> None:
    # x' = J x + e_n u with J the nilpotent shift: [A B; 0 1] = expm([[J, e_n], [0, 0]] dt).
    dt = 0.43
    aug = np.zeros((order + 1, order + 1))
    aug[np.arange(order), np.arange(1, order + 1)] = 1.0
    phi = expm(aug * dt)
    a, b = transition_matrices(order, dt)
    np.testing.assert_allclose(a, phi[:order, :order], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(b, phi[:order, order], rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("order", range(1, 7))
@pytest.mark.parametrize("s", [0.0, 0.2, 1.3, -0.4])
def test_taylor_matrices_are_derivatives_of_the_polynomial(order: int, s: float) -> None:
    rng = _rng(order)
    x = rng.normal(size=order)
    u = rng.normal()
    # Independent reference: q(s) = sum_j x_j s^j / j! + u s^n / n!, differentiated by numpy.
    coeffs = [x[j] / math.factorial(j) for j in range(order)] + [u / math.factorial(order)]
    poly = Polynomial(coeffs)
    ref = np.array([poly.deriv(d)(s) if d else poly(s) for d in range(order + 1)])
    e, f = taylor_matrices(order, s)
    assert e.shape == (order + 1, order)
    assert f.shape == (order + 1,)
    np.testing.assert_array_equal(e[order], np.zeros(order))
    assert f[order] == 1.0
    np.testing.assert_allclose(e @ x + f * u, ref, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("cls", [ca.SX, ca.MX])
@pytest.mark.parametrize("order", [1, 2, 3, 4, 6])
def test_taylor_matrices_symbolic_equals_numeric(cls: type, order: int) -> None:
    s = cls.sym("s")
    e_sym, f_sym = taylor_matrices(order, s)
    assert isinstance(e_sym, cls) and isinstance(f_sym, cls)
    assert e_sym.shape == (order + 1, order)
    assert f_sym.shape == (order + 1, 1)
    fun = ca.Function("taylor", [s], [e_sym, f_sym])
    for value in (0.0, 0.01, 0.5, 1.7):
        e_num, f_num = taylor_matrices(order, value)
        e_eval, f_eval = fun(value)
        np.testing.assert_allclose(np.asarray(e_eval), e_num, rtol=1e-14, atol=0)
        np.testing.assert_allclose(np.asarray(f_eval).ravel(), f_num, rtol=1e-14, atol=0)


def test_taylor_matrices_symbolic_has_structural_zeros() -> None:
    e_sym, _ = taylor_matrices(3, ca.SX.sym("s"))
    # Upper triangle of a 3x3 block only: 6 nonzeros, row 3 empty.
    assert e_sym.nnz() == 6


@pytest.mark.parametrize("cls", [ca.SX, ca.MX])
def test_transition_matrices_symbolic_equals_numeric(cls: type) -> None:
    dt = cls.sym("dt")
    a_sym, b_sym = transition_matrices(4, dt)
    assert a_sym.shape == (4, 4) and b_sym.shape == (4, 1)
    a_eval, b_eval = ca.Function("ab", [dt], [a_sym, b_sym])(0.3)
    a_ref, b_ref = _hand_written(4, 0.3)
    np.testing.assert_allclose(np.asarray(a_eval), a_ref, rtol=1e-14, atol=0)
    np.testing.assert_allclose(np.asarray(b_eval).ravel(), b_ref, rtol=1e-14, atol=0)


def test_taylor_matrices_symbolic_in_an_expression_graph() -> None:
    # The NLP builder evaluates an in-interval state symbolically with symbolic x, u and s.
    order = 3
    x = ca.SX.sym("x", order)
    u = ca.SX.sym("u")
    s = ca.SX.sym("s")
    e_sym, f_sym = taylor_matrices(order, s)
    fun = ca.Function("state_at", [x, u, s], [e_sym @ x + f_sym * u])
    x_val, u_val, s_val = np.array([0.3, -1.2, 2.0]), 0.7, 0.25
    e, f = taylor_matrices(order, s_val)
    np.testing.assert_allclose(
        np.asarray(fun(x_val, u_val, s_val)).ravel(), e @ x_val + f * u_val, rtol=1e-14
    )


# ----------------------------------------------------------------------------- validation


@pytest.mark.parametrize("order", [0, -1, 2.0, 1.5, True, "3", None])
def test_bad_order_raises(order: object) -> None:
    with pytest.raises(InputError, match="order"):
        taylor_matrices(order, 0.1)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="order"):
        transition_matrices(order, 0.1)  # type: ignore[arg-type]


@pytest.mark.parametrize("dt", [0.0, -0.1, float("nan"), float("inf"), "0.1", None])
def test_bad_dt_raises(dt: object) -> None:
    with pytest.raises(InputError, match="dt"):
        transition_matrices(2, dt)


def test_error_message_names_value_and_valid_range() -> None:
    with pytest.raises(InputError, match=r"dt must be a finite real number > 0, got -0\.5"):
        transition_matrices(3, -0.5)
    with pytest.raises(InputError, match=r"order must be an integer >= 1, got 0"):
        transition_matrices(0, 0.5)


@pytest.mark.parametrize("s", [float("nan"), float("inf"), np.ones(2), "x"])
def test_bad_s_raises(s: object) -> None:
    with pytest.raises(InputError, match="s"):
        taylor_matrices(2, s)


def test_non_scalar_symbol_raises() -> None:
    with pytest.raises(InputError, match="scalar"):
        taylor_matrices(2, ca.SX.sym("s", 2))
