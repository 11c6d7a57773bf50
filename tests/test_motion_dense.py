"""motion.dense: the dense grid's spacing and knots, and its one-product derivatives against
a direct sum of each interval's polynomial (eqs. 14-15)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from casadi_interp.errors import InputError
from casadi_interp.motion import dense

from .test_motion_trajectory import random_plan


@pytest.mark.parametrize(
    ("duration", "intervals", "ppi", "rate"),
    [(3.0, 6, 50, 1000.0), (0.1, 4, 7, 1000.0), (2.0, 3, 1, 10.0), (1.0, 10, 20, 33.3)],
)
def test_dense_times(duration: float, intervals: int, ppi: int, rate: float) -> None:
    tr = random_plan(order=2, dof=1, intervals=intervals, duration=duration)
    times = tr.dense_times(points_per_interval=ppi, rate=rate)
    assert times[0] == 0.0 and times[-1] == duration
    assert np.all(np.diff(times) > 0)
    assert np.all(np.isin(tr.knot_times, times))
    assert np.diff(times).max() <= 1.0 / rate * (1 + 1e-12)
    for i in range(intervals):
        inside = (times >= tr.knot_times[i]) & (times < tr.knot_times[i + 1])
        assert inside.sum() >= ppi
    # the same grid again (from the cache): equal, and a copy of its own
    want = times.copy()
    times[:] = -1.0
    again = tr.dense_times(points_per_interval=ppi, rate=rate)
    assert np.array_equal(again, want) and again.flags.writeable


def test_dense_times_bad_arguments() -> None:
    tr = random_plan()
    for bad in (0, -3, 2.5, True):
        with pytest.raises(InputError, match="points_per_interval"):
            tr.dense_times(points_per_interval=bad)  # type: ignore[arg-type]
    for bad_rate in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(InputError, match="rate"):
            tr.dense_times(rate=bad_rate)
    with pytest.raises(InputError, match="points"):
        tr.dense_times(rate=1e12)



@pytest.mark.parametrize("order", [1, 2, 4])
def test_derivatives_on_the_grid_equal_a_direct_polynomial_sum(order: int) -> None:
    """dense.derivatives at every grid time equals Σ_j x_i[j] s^(j-d)/(j-d)! + u_i s^(n-d)/(n-d)!
    on the interval the time lies in (the right knot of the last interval at T)."""
    tr = random_plan(order=order, dof=3, intervals=5, duration=1.7, seed=order)
    steps, t = dense.grid(tr.knot_times, 4, 10.0)
    D = dense.derivatives(tr.knots, tr.controls, tr.dt, steps)
    assert D.shape == (order + 1, 3, t.size) and t.size == 5 * steps + 1
    n = order
    for j, tj in enumerate(t):
        i = min(int(j // steps), 4)
        s = tj - tr.knot_times[i]
        x, u = tr.knots[i], tr.controls[i]
        for d in range(n + 1):
            want = sum(x[q] * s ** (q - d) / math.factorial(q - d) for q in range(d, n))
            want = want + u * s ** (n - d) / math.factorial(n - d)
            np.testing.assert_allclose(D[d, :, j], want, rtol=1e-12, atol=1e-12)
