"""The numeric tolerances every layer shares: the independent check's, the input checks' and
the integrator's knot rule. The generated C planner reads them from here (``solvers/cplan.py``
writes them into its ``#define`` lines), so that it decides as the Python planner does."""

from __future__ import annotations

#: a goal is reached when its position [m], rotation (Frobenius |R − R*|) and twist
#: [m/s, rad/s] errors are at most this
TARGET_TOL = 1e-8
#: the relative slack on every limit of the dense check
LIMIT_RTOL = 1e-6
#: the absolute slack on every limit of the dense check [rad, rad/s, N m]
LIMIT_ATOL = 1e-9
#: a start may exceed its position limits by this [rad or m] and v_max by this fraction: the
#: rounding of a start taken from another plan's end
START_TOL = 1e-9
#: a time within this fraction of an interval after a knot belongs to the interval before it
KNOT_TOL = 1e-12
#: a rotation matrix is accepted when |R Rᵀ − I| <= this (then made exactly orthonormal)
ROTATION_TOL = 1e-6
