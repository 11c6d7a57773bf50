"""tolerances: one set of numbers for the Python checks and the generated C planner."""

from __future__ import annotations

import re

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp import tolerances
from casadi_interp.errors import InputError, TargetError
from casadi_interp.nlp import rules
from casadi_interp.nlp.spec import ProblemSpec
from casadi_interp.solvers.cplan import planner_sources

NAMES = ("TARGET_TOL", "LIMIT_RTOL", "LIMIT_ATOL", "START_TOL", "KNOT_TOL", "ROTATION_TOL")
#: stage 1's and the steered seed's numbers (nlp.rules), which the C planner shares too
RULES = ("STAGE1_STALLED", "STEER_REG")


def test_the_generated_c_planner_defines_every_tolerance_from_this_module(irb120):
    """Each tolerance is #defined once in the C source, to the Python value bit for bit, and
    the planner's code uses it."""
    src = planner_sources(irb120, ProblemSpec())["casadi_interp_plan.c"]
    for module, name in [(tolerances, n) for n in NAMES] + [(rules, n) for n in RULES]:
        found = re.findall(rf"#define {name} (\S+)", src)
        assert len(found) == 1, name
        assert float.fromhex(found[0]) == getattr(module, name), name
        assert re.search(rf"\b{name}\b", src.split(f"#define {name} ")[1]), name  # used
    assert f"#define NTRIALS {rules.STAGE1_TRIALS}" in src
    # the perturbed guesses: rules.perturbed_guess's, every trial
    body = src.split("PERTURB[NTRIALS][K * M] = {")[1].split("};")[0]
    numbers = [float.fromhex(v) for v in re.findall(r"-?0x[0-9a-fA-F.]+p[-+]?\d+", body)]
    k = ProblemSpec().intervals * irb120.dof
    want = np.concatenate([rules.perturbed_guess(t, k) for t in range(rules.STAGE1_TRIALS)])
    assert np.array_equal(np.array(numbers), want)


def test_a_start_within_start_tol_of_a_limit_is_accepted_beyond_it_refused(irb120):
    """planning.inputs reads START_TOL: the start slack the C planner's bad_start also uses."""
    planner = ci.Planner(irb120)
    q = np.zeros(irb120.dof)
    q[1] = irb120.q_max[1] + 0.5 * tolerances.START_TOL
    target = ci.Target.from_pose(irb120.fk(np.zeros(irb120.dof)))
    res = planner.plan(target, 2.0, q0=q, raise_on_failure=False)  # no InputError
    assert res.success
    q[1] = irb120.q_max[1] + 10 * tolerances.START_TOL
    with pytest.raises(InputError, match="outside its limits"):
        planner.plan(target, 2.0, q0=q)


def test_a_rotation_off_by_more_than_rotation_tol_is_refused():
    """_util.as_rotation (every Target's orientation) reads ROTATION_TOL."""
    R = np.eye(3)
    R[0, 1] = 0.1 * tolerances.ROTATION_TOL  # |R Rᵀ − I| ~ 1e-7: accepted, made orthonormal
    t = ci.Target(position=[0.3, 0.0, 0.5], orientation=R)
    assert np.abs(t.orientation @ t.orientation.T - np.eye(3)).max() < 1e-14
    R[0, 1] = 10 * tolerances.ROTATION_TOL
    with pytest.raises(TargetError, match="not a rotation matrix"):
        ci.Target(position=[0.3, 0.0, 0.5], orientation=R)
