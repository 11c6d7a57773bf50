"""attempt: one build per problem structure, seeded generators, the loss with Euler angles
compared modulo 2π, report replacement."""

from __future__ import annotations

import dataclasses
import threading
import types
from collections import OrderedDict

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.nlp.spec import ProblemSpec
from casadi_interp.planning import attempt
from casadi_interp.solvers.base import SolveReport


@pytest.fixture(scope="module")
def built():
    """A build with a counting stand-in for the back-end (no solver is loaded here, so this
    file leaves no solver state behind for later tests), into a cache of this module's own."""
    mp = pytest.MonkeyPatch()
    mp.setattr(attempt, "_BUILT", OrderedDict())
    made = []

    def make_backend(problem, solver, **options):
        made.append(solver)
        return types.SimpleNamespace(name=solver, problem=problem, options=options)

    mp.setattr(attempt, "make_backend", make_backend)
    yield attempt.build(ci.load_robot("irb120"), ProblemSpec(2, 2, "paper", 0), "ipopt"), made
    mp.undo()


def test_build_is_cached_per_structure(built):
    first, made = built
    again = attempt.build(ci.load_robot("irb120"), ProblemSpec(2, 2, "paper", 0), "ipopt")
    assert again.problem is first.problem and again.backend is first.backend
    assert again.build_time == 0.0 and first.build_time > 0.0 and made == ["ipopt"]
    other = attempt.build(ci.load_robot("irb120"), ProblemSpec(2, 2, "paper", 0), "slsqp")
    assert other.problem is not first.problem and other.backend.name == "slsqp"
    assert made == ["ipopt", "slsqp"]


def test_build_cache_is_per_thread_and_evicts_the_least_recently_used(built):
    first, made = built
    robot = ci.load_robot("irb120")
    spec = ProblemSpec(2, 2, "paper", 0)
    box: list = []
    t = threading.Thread(target=lambda: box.append(attempt.build(robot, spec, "ipopt")))
    t.start()
    t.join()
    assert box[0].backend is not first.backend and box[0].build_time > 0  # its own buffers
    n = len(made)
    # fill the cache with other structures, touching the first one on the way: it survives,
    # the least recently used one is evicted and built again
    for i in range(attempt._BUILT_MAX):
        attempt.build(robot, ProblemSpec(2, 2, "paper", i + 1), "ipopt")
        assert attempt.build(robot, spec, "ipopt").backend is first.backend
    assert len(attempt._BUILT) == attempt._BUILT_MAX
    again = attempt.build(robot, ProblemSpec(2, 2, "paper", 1), "ipopt")
    assert again.build_time > 0 and len(made) == n + attempt._BUILT_MAX + 1


def test_loss_of_is_the_residuals_sum_of_squares_euler_rows_modulo_2pi(built):
    problem = built[0].problem
    rng = np.random.default_rng(3)
    p = problem.parameters(np.zeros((2, 6)), ci.paper_target(), 2.0)
    for _ in range(5):
        x = rng.normal(size=problem.n_x) * 3
        r = np.asarray(problem.residual_fn(x, p)).ravel()
        assert np.all(np.abs(r[3:6]) <= np.pi)  # the Euler differences, wrapped
        assert problem.loss(x, p) == pytest.approx(float(r @ r), rel=1e-10)
        assert attempt.loss_of(built[0], x, p) == problem.loss(x, p)


def test_rng_streams_are_seeded_per_index():
    assert attempt.rng(3).normal() == attempt.rng(3).normal() != attempt.rng(4).normal()


def test_with_report_replaces_fields_and_leaves_the_original():
    rep = SolveReport([1.0, 2.0], "converged", True, 4, 0.5)
    new = attempt.with_report(rep, status="max_iter", solved=False)
    assert (new.status, new.solved, new.iterations) == ("max_iter", False, 4)
    assert (rep.status, rep.solved) == ("converged", True)
    with pytest.raises(dataclasses.FrozenInstanceError):
        new.status = "x"


def test_a_case_knows_which_solves_it_ran_to_rounding():
    """Case.seen: the same spec and solver from the same guess to 1e-9 relative (a re-plan that
    would repeat a lost solve is skipped); another guess, solver or spec is not the same."""
    spec, other = ProblemSpec(4, 6), ProblemSpec(4, 7)
    case = attempt.Case(np.zeros((4, 6)), ci.paper_target(), 2.0, spec)
    x0 = np.linspace(-3.0, 3.0, 36)
    assert not case.seen(spec, "sqp", x0)
    case.solved.append((spec, "sqp", x0))
    assert case.seen(spec, "sqp", x0 + 3e-9)  # 1e-9 · (1 + 3)
    assert not case.seen(spec, "sqp", x0 + 5e-9)
    assert not case.seen(spec, "ipopt", x0)
    assert not case.seen(other, "sqp", x0)
    assert not case.seen(spec, "sqp", x0[:30])
