"""attempt: one build per problem structure, seeded generators, the loss with Euler angles
compared modulo 2π, report replacement."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp import attempt
from casadi_interp.problem import ProblemSpec
from casadi_interp.solvers.base import SolveReport


@pytest.fixture(scope="module")
def built():
    return attempt.build(ci.load_robot("irb120"), ProblemSpec(2, 2, "paper", 0), "ipopt")


def test_build_is_cached_per_structure(built):
    again = attempt.build(ci.load_robot("irb120"), ProblemSpec(2, 2, "paper", 0), "ipopt")
    assert again.problem is built.problem and again.backend is built.backend
    assert again.build_time == 0.0
    other = attempt.build(ci.load_robot("irb120"), ProblemSpec(2, 2, "paper", 0), "slsqp")
    assert other.problem is not built.problem and other.backend.name == "slsqp"


def test_wrapped_loss_compares_the_euler_rows_modulo_2pi(built):
    problem = built.problem
    rng = np.random.default_rng(3)
    p = problem.parameters(np.zeros((2, 6)), ci.paper_target(), 2.0)
    for _ in range(5):
        x = rng.normal(size=problem.n_x) * 3
        r = np.asarray(problem.residual_fn(x, p)).ravel()
        r[3:6] = np.angle(np.exp(1j * r[3:6]))  # the nearest equivalent angle, independently
        assert attempt.wrapped_loss(problem, x, p) == pytest.approx(float(r @ r), rel=1e-12)
        assert attempt.loss_of(built, x, p) == attempt.wrapped_loss(problem, x, p)


def test_rng_streams_are_seeded_per_index():
    assert attempt.rng(3).normal() == attempt.rng(3).normal() != attempt.rng(4).normal()


def test_with_report_replaces_fields_and_leaves_the_original():
    rep = SolveReport([1.0, 2.0], "converged", True, 4, 0.5)
    new = attempt.with_report(rep, status="max_iter", solved=False)
    assert (new.status, new.solved, new.iterations) == ("max_iter", False, 4)
    assert (rep.status, rep.solved) == ("converged", True)
    with pytest.raises(dataclasses.FrozenInstanceError):
        new.status = "x"
