"""verify: the dense check with the numpy RNEA against the CasADi torques, violations and ratios."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp import verify
from casadi_interp.trajectory import Trajectory


@pytest.mark.parametrize("case", range(4))
def test_dense_check_gives_the_same_result_as_with_the_casadi_torques(irb120, case):
    """verify.check with the numpy RNEA against the previous path (traj.torques, CasADi map)."""
    rng = np.random.default_rng(case)
    X0 = np.zeros((4, irb120.dof))
    U = rng.normal(scale=[2.0, 20.0, 400.0, 200.0][case], size=(6, irb120.dof))
    traj = Trajectory([2.0, 2.0, 1.0, 0.7][case], X0, U, robot=irb120)
    new = verify.check(traj, irb120, ci.paper_target())
    old = _check_with_casadi_torques(traj, irb120)
    assert len(new.violations) == len(old.violations)
    for a, b in zip(new.violations, old.violations):
        assert (a.joint_index, a.quantity, a.time) == (b.joint_index, b.quantity, b.time)
        assert abs(a.value - b.value) <= 1e-9 * (1 + abs(b.value))
    assert new.max_ratio.keys() == old.max_ratio.keys()
    for k in new.max_ratio:
        assert abs(new.max_ratio[k] - old.max_ratio[k]) <= 1e-12 * (1 + old.max_ratio[k])
    assert case == 0 or any(v.quantity == "torque" for v in new.violations), new.violations


def _check_with_casadi_torques(traj, robot):
    """verify.check as it was: the trajectory's CasADi torques (a robot-like without links)."""

    class NoLinks:
        def __init__(self, r):
            self.symbolic, self.links, self.joints = r.symbolic, (), ()

    import dataclasses

    shadow = dataclasses.replace(traj, robot=NoLinks(robot))
    return verify.check(shadow, robot, ci.paper_target())
