"""The elementary homogeneous transforms, written out (independent of the library): the one
home of rx, rz, tr for the benchmarks' judge and, re-exported by ``tests/oracles.py``, for the
tests (as the witness rule in ``random_targets.py``)."""

from __future__ import annotations

import math

import numpy as np


def rx(a: float) -> np.ndarray:
    """Homogeneous rotation about x by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rz(a: float) -> np.ndarray:
    """Homogeneous rotation about z by ``a`` [rad]."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def tr(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    """Homogeneous translation [m]."""
    T = np.eye(4)
    T[:3, 3] = x, y, z
    return T
