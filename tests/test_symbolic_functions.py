"""symbolic.functions: every named function is a CasADi Function, read by name or attribute,
built once, agreeing with the robot's numpy methods."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from casadi_interp.symbolic.functions import RobotFunctions


def test_every_name_resolves_by_item_and_attribute(make_random_robot):
    robot = make_random_robot(21, n=3)
    fns = RobotFunctions(robot)
    for name in RobotFunctions.NAMES:
        f = fns[name]
        assert isinstance(f, ca.Function) and f is getattr(fns, name)  # built once, cached
    with pytest.raises(KeyError, match="unknown function 'fkk'; valid:"):
        fns["fkk"]


def test_functions_agree_with_the_robot_methods(make_random_robot, make_states):
    robot = make_random_robot(22, n=3)
    fns = RobotFunctions(robot)
    for q, qd, qdd in make_states(robot, count=3, seed=1):
        np.testing.assert_allclose(np.asarray(fns.fk(q)), robot.fk(q), atol=1e-12)
        np.testing.assert_allclose(np.asarray(fns.jacobian(q)), robot.jacobian(q), atol=1e-12)
        tau = np.asarray(fns.inverse_dynamics(q, qd, qdd)).ravel()
        np.testing.assert_allclose(tau, robot.inverse_dynamics(q, qd, qdd), atol=1e-10)
        lag = np.asarray(fns.lagrange_dynamics(q, qd, qdd)).ravel()
        np.testing.assert_allclose(lag, tau, atol=1e-9)  # two derivations, one answer
        T, tw = fns.fk_twist(q, qd)
        np.testing.assert_allclose(np.asarray(tw).ravel(), robot.jacobian(q) @ qd, atol=1e-12)
