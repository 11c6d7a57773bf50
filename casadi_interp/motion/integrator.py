"""Exact discretisation of one joint's n-th order integrator chain (paper eqs. 1-4) and the maps
of eq. (9) at any time and at the constraint points (several joints: :mod:`.lifted`)."""

from __future__ import annotations

import functools
import math
import numbers
from typing import Any

import casadi as ca
import numpy as np

from ..errors import InputError
from ..tolerances import KNOT_TOL

__all__ = [
    "point_maps",
    "taylor_matrices",
    "time_maps",
    "transition_matrices",
]

Symbolic = ca.SX | ca.MX


# --------------------------------------------------------------------------- validation helpers


def check_positive_int(value: Any, name: str) -> int:
    """Return ``value`` as an ``int`` if it is an integer >= 1, else raise InputError."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or int(value) < 1:
        raise InputError(f"{name} must be an integer >= 1, got {value!r}")
    return int(value)


def check_dt(value: Any, name: str = "dt") -> float:
    """Return ``value`` as a float if it is a finite real number > 0, else raise InputError."""
    if isinstance(value, ca.DM) and value.is_scalar():
        value = float(value)
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be a finite real number > 0, got {value!r}")
    out = float(value)
    if not math.isfinite(out) or out <= 0.0:
        raise InputError(f"{name} must be a finite real number > 0, got {value!r}")
    return out


def _as_scalar(value: Any, name: str) -> float | Symbolic:
    """Return a casadi SX/MX scalar unchanged, or a finite Python float; else raise InputError."""
    if isinstance(value, (ca.SX, ca.MX)):
        if not value.is_scalar():
            raise InputError(f"{name} must be a scalar, got a casadi matrix of shape {value.shape}")
        return value
    if isinstance(value, ca.DM):
        if not value.is_scalar():
            raise InputError(f"{name} must be a scalar, got a casadi DM of shape {value.shape}")
        value = float(value)
    if isinstance(value, np.ndarray):
        if value.shape not in ((), (1,)):
            raise InputError(f"{name} must be a scalar, got an array of shape {value.shape}")
        value = value.reshape(()).item()
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InputError(f"{name} must be a finite real number or casadi scalar, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise InputError(f"{name} must be a finite real number, got {value!r}")
    return out


def as_finite_matrix(value: Any, name: str) -> np.ndarray:
    """Return ``value`` as a finite 2-D float array (a copy), else raise InputError."""
    try:
        raw = np.asarray(value)
    except Exception as exc:  # pragma: no cover - exotic array-likes
        raise InputError(f"{name} must be a 2-D array of finite numbers, got {value!r}") from exc
    if raw.dtype.kind not in "biuf":  # object, complex, strings, …
        raise InputError(f"{name} must be a 2-D array of real numbers, got dtype {raw.dtype}")
    if raw.ndim != 2:
        raise InputError(f"{name} must be a 2-D array, got shape {raw.shape}")
    out = np.array(raw, dtype=float, copy=True)
    if not np.isfinite(out).all():
        bad = tuple(int(i) for i in np.argwhere(~np.isfinite(out))[0])
        raise InputError(f"{name} must contain only finite values, got {out[bad]!r} at {bad}")
    return out


# --------------------------------------------------------------------------- single joint


def taylor_matrices(order: int, s: Any) -> tuple[Any, Any]:
    """Map a knot state and control to all derivatives ``s`` seconds into an interval.

    For an ``order``-n chain with state ``x_i = [q, q', ..., q^(n-1)](t_i)`` and constant control
    ``u_i = q^(n)`` on the interval, repeated integration of eq. (1) gives exactly

        [q, q', ..., q^(n)](t_i + s) = E(s) @ x_i + F(s) * u_i,

    with ``E[r, c] = s^(c-r)/(c-r)!`` for ``c >= r`` (zero below the diagonal and in row n) and
    ``F[r] = s^(n-r)/(n-r)!`` (so ``F[n] = 1``). Rows 0..n-1 are eqs. (3)-(4) evaluated at ``s``.

    Args:
        order: chain order n >= 1.
        s: time offset into the interval [s]. A finite real number returns numpy arrays
            ``E`` of shape (n+1, n) and ``F`` of shape (n+1,). A casadi ``SX`` or ``MX`` scalar
            returns casadi matrices of the same type: ``E`` (n+1)x(n) and ``F`` (n+1)x1, with
            structural zeros below the diagonal.

    Returns:
        ``(E, F)`` as described above.

    Raises:
        InputError: ``order`` is not an integer >= 1 or ``s`` is not a finite scalar.
    """
    n = check_positive_int(order, "order")
    s = _as_scalar(s, "s")
    if isinstance(s, (ca.SX, ca.MX)):
        inv_fact = [1.0 / math.factorial(p) for p in range(n + 1)]
        cls = type(s)
        powers: list[Any] = [cls(1.0), s]
        for _ in range(2, n + 1):
            powers.append(powers[-1] * s)
        # SX or MX, as s: blockcat's stubs want one of them statically
        coef: list[Any] = [cls(1.0)] + [powers[p] * inv_fact[p] for p in range(1, n + 1)]
        zero: Any = cls(1, 1)  # structurally zero 1x1 entry
        e_rows = [[coef[c - r] if c >= r else zero for c in range(n)] for r in range(n + 1)]
        e_mat = ca.blockcat(e_rows)
        f_vec = ca.vertcat(*[coef[n - r] for r in range(n + 1)])
        return e_mat, f_vec

    return _taylor_numeric(n, float(s))


@functools.lru_cache(maxsize=4096)
def _taylor_numeric(n: int, s: float) -> tuple[np.ndarray, np.ndarray]:
    """The numeric (E, F) of :func:`taylor_matrices`, read-only and cached: the planner asks
    for the same few offsets (knots, constraint points, quadrature nodes) on every call."""
    inv_fact = [1.0 / math.factorial(p) for p in range(n + 1)]
    coef_num = np.array([s**p * inv_fact[p] for p in range(n + 1)])
    rows, cols = np.indices((n + 1, n))
    diff = cols - rows
    e_num = np.where(diff >= 0, coef_num[np.clip(diff, 0, n)], 0.0)
    f_num = coef_num[n - np.arange(n + 1)]
    e_num.setflags(write=False)
    f_num.setflags(write=False)
    return e_num, f_num


def transition_matrices(order: int, dt: Any) -> tuple[Any, Any]:
    """Exact one-interval transition ``x_{i+1} = A x_i + B u_i`` of one joint, eqs. (3)-(4).

    ``A[r, c] = dt^(c-r)/(c-r)!`` for ``c >= r`` (eq. 3) and ``B[r] = dt^(n-r)/(n-r)!`` (eq. 4),
    i.e. rows 0..n-1 of :func:`taylor_matrices` at ``s = dt``.

    Args:
        order: chain order n >= 1.
        dt: interval length [s]; a finite number > 0 (numpy result: ``A`` (n, n), ``B`` (n,)) or a
            casadi SX/MX scalar (casadi result of that type: ``A`` n x n, ``B`` n x 1).

    Returns:
        ``(A, B)``.

    Raises:
        InputError: ``order`` is not an integer >= 1, or a numeric ``dt`` is not finite and > 0.
    """
    n = check_positive_int(order, "order")
    if not isinstance(dt, (ca.SX, ca.MX)):
        dt = check_dt(dt)
    e_mat, f_vec = taylor_matrices(n, dt)
    return e_mat[:n, :], f_vec[:n]


def checked_transition(order: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`transition_matrices` (numpy) of an ``order`` ≥ 1 and a float ``dt`` > 0 the
    caller has checked: the same read-only cached arrays, without checking them again."""
    e_mat, f_vec = _taylor_numeric(order, dt)
    return e_mat[:order], f_vec[:order]


# ---- the maps of eq. (9) at arbitrary times and at constraint points (the dense SQP's) ----
ND = 4  # at least q, q̇, q̈, q⃛ carried at every point (zero above the chain order)


def _knot_maps(n: int, k: int, dt: float) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Sx[i] (n, n), Su[i] (n, k): the state at knot i is Sx[i] x_0 + Su[i] u, i = 0..k."""
    A, B = taylor_matrices(n, dt)
    Sx, Su = [np.eye(n)], [np.zeros((n, k))]
    for i in range(k):
        Sx.append(A[:n] @ Sx[i])
        su = A[:n] @ Su[i]
        su[:, i] += B[:n]
        Su.append(su)
    return Sx, Su


def time_maps(n: int, k: int, dt: float, times) -> tuple[np.ndarray, np.ndarray]:
    """Cx (ND, N, n), Cu (ND, N, k) at arbitrary times [s] in [0, k·dt] (eq. 9): a time on a
    knot belongs to the interval before it (so T is the end of the last interval). Read-only
    and cached (the SQP and the loss ask for the same maps at every call)."""
    times = np.atleast_1d(np.asarray(times, float))
    return _time_maps(int(n), int(k), float(dt), tuple(times.tolist()))


@functools.lru_cache(maxsize=64)
def _time_maps(n: int, k: int, dt: float, times: tuple) -> tuple[np.ndarray, np.ndarray]:
    Sx, Su = _knot_maps(n, k, dt)
    nd = max(ND, n + 1)
    Cx, Cu = np.zeros((nd, len(times), n)), np.zeros((nd, len(times), k))
    for j, t in enumerate(times):
        i = min(max(int(np.ceil(t / dt - KNOT_TOL)) - 1, 0), k - 1)
        E, F = taylor_matrices(n, (t / dt - i) * dt)
        u = E @ Su[i]
        u[:, i] += F
        Cx[: n + 1, j] = E @ Sx[i]
        Cu[: n + 1, j] = u
    return _frozen(Cx), _frozen(Cu)


def _frozen(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def point_maps(n: int, k: int, dt: float, fracs) -> tuple[np.ndarray, np.ndarray]:
    """Cx (ND, P, n), Cu (ND, P, k): derivative r of one joint at each point (interval i,
    fraction f of it, in time order) is Cx[r] x_0 + Cu[r] u for that joint. Read-only and
    cached, as :func:`time_maps`."""
    fracs = np.atleast_1d(np.asarray(fracs, float))
    return _point_maps(int(n), int(k), float(dt), tuple(fracs.tolist()))


@functools.lru_cache(maxsize=64)
def _point_maps(n: int, k: int, dt: float, fracs: tuple) -> tuple[np.ndarray, np.ndarray]:
    Sx, Su = _knot_maps(n, k, dt)
    cx, cu = [], []
    maps = [taylor_matrices(n, f * dt) for f in fracs]
    for i in range(k):
        for E, F in maps:
            u = E @ Su[i]
            u[:, i] += F
            cx.append(E @ Sx[i])
            cu.append(u)
    P, nd = len(cx), max(ND, n + 1)
    Cx, Cu = np.zeros((nd, P, n)), np.zeros((nd, P, k))
    Cx[: n + 1] = np.transpose(np.array(cx), (1, 0, 2))
    Cu[: n + 1] = np.transpose(np.array(cu), (1, 0, 2))
    return _frozen(Cx), _frozen(Cu)
