"""robot.rnea: the vectorised numpy RNEA against the CasADi RNEA and Pinocchio."""

from __future__ import annotations

import numpy as np


def test_numpy_rnea_matches_the_casadi_rnea_and_pinocchio(irb120):
    from casadi_interp.robot import rnea as rnea_np

    from .oracles import PinIRB120

    rng = np.random.default_rng(8)
    q, qd, qdd = (rng.uniform(-2, 2, (50, irb120.dof)) for _ in range(3))
    tau = rnea_np.inverse_dynamics(irb120, q, qd, qdd)
    ref = np.asarray(irb120.symbolic["inverse_dynamics"].map(50)(q.T, qd.T, qdd.T)).T
    assert np.abs(tau - ref).max() <= 1e-10
    pin = PinIRB120()
    for i in range(5):
        assert np.allclose(tau[i], pin.rnea(q[i], qd[i], qdd[i]), atol=1e-8)
