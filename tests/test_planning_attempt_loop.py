"""The attempt loop (casadi_interp/planning/attempt_loop.py) on scripted attempts: effort "fast"
stops at the first plan that passes, effort "best" runs every attempt, a seeder's refusal is a
record and an empty seed is silent, and where the dense SQP proved locally infeasible Ipopt is
skipped (after the IK-seeded SQP too: the fallbacks are skipped with a record)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from casadi_interp.nlp.spec import ProblemSpec
from casadi_interp.planning import attempt_loop
from casadi_interp.planning.attempt import AUTO, SQP, Attempt, Candidate, Seed
from casadi_interp.planning.attempt_loop import AttemptLoop
from casadi_interp.solvers.base import SolveReport

SPEC = ProblemSpec()
ATTEMPTS = (Attempt("reach/paper-seeded", SPEC, Seed.PAPER, SQP),
            Attempt("reach/dense", SPEC, Seed.PREVIOUS, SQP),
            Attempt("reach/ik-seeded", SPEC, Seed.IK, SQP),
            Attempt("reach/paper-seeded/ipopt", SPEC, Seed.PAPER, "ipopt"),
            Attempt("reach/ik-seeded/ipopt", SPEC, Seed.IK, "ipopt"))  # fmt: skip
PASS = (True, True, 0)  # (dense check ok, solver converged, elastic steps)
FAIL = (False, True, 0)
STUCK = (False, False, 3)  # elastic mode without a feasible point: locally infeasible
CASE = SimpleNamespace(spec=SPEC)


class Scripted(AttemptLoop):
    """The loop over :data:`ATTEMPTS` with scripted outcomes and seeds, no solver."""

    robot = None
    spec = SPEC

    def __init__(self, outcomes, seeds=None, solver=AUTO, effort="fast"):
        self.solver, self.effort, self.codegen = solver, effort, False
        self.outcomes, self.seeds, self.ran = outcomes, seeds or {}, []

    def attempts(self, spec=None):
        return ATTEMPTS

    def _build(self, spec, solver, history=None, budget=None):
        return SimpleNamespace(build_time=0.0)

    def _seed(self, case, best):
        return [np.zeros(1)], 0.0, None, ""

    _paper_seed = _previous_seed = _ik_seed = _seed

    def _run(self, attempt, case, guesses):
        self.ran.append(attempt.name)
        ok, solved, elastic = self.outcomes.get(attempt.name, FAIL)
        rep = SolveReport(x=np.zeros(1), status="done", solved=solved, iterations=1,
                          solve_time=0.0, extras={"elastic_steps": elastic})  # fmt: skip
        check = SimpleNamespace(ok=ok, target_reached=ok, violations=())
        return Candidate(attempt, rep, None, check, 0.0, float(len(self.ran)))  # type: ignore[arg-type]


def _names(records):
    return [r.name for r in records]


def test_fast_stops_at_the_first_plan_that_passes():
    loop = Scripted({"reach/dense": PASS})
    best, records, _ = loop._attempt_all(CASE)
    assert loop.ran == ["reach/paper-seeded", "reach/dense"]
    assert best.attempt.name == "reach/dense" and _names(records) == loop.ran


def test_best_runs_every_attempt_even_after_local_infeasibility():
    loop = Scripted({"reach/paper-seeded": STUCK, "reach/dense": PASS}, effort="best")
    best, _, _ = loop._attempt_all(CASE)
    assert loop.ran == [a.name for a in ATTEMPTS]
    assert best.attempt.name == "reach/dense"


@pytest.mark.parametrize("ik, ran", [
    (FAIL, ["reach/paper-seeded", "reach/dense", "reach/ik-seeded"]),
    (STUCK, ["reach/paper-seeded", "reach/dense", "reach/ik-seeded"]),
])  # fmt: skip
def test_local_infeasibility_skips_ipopt(ik, ran):
    loop = Scripted({"reach/paper-seeded": STUCK, "reach/ik-seeded": ik})
    best, records, _ = loop._attempt_all(CASE)
    assert loop.ran == ran
    assert ("fallbacks skipped" in _names(records)) == (ik == STUCK)
    assert best is not None and not best.check.ok


def test_a_refusing_seeder_is_recorded_and_an_empty_one_is_silent():
    loop = Scripted({})
    loop._previous_seed = lambda case, best: ([], 0.0, None, None)  # nothing to refine
    loop._ik_seed = lambda case, best: ([], 0.0, None, "no IK branch")
    _, records, _ = loop._attempt_all(CASE, ATTEMPTS[:3])
    assert loop.ran == ["reach/paper-seeded"]
    assert _names(records) == ["reach/paper-seeded", "reach/ik-seeded"]
    assert records[-1].status == "no IK branch" and not records[-1].success


def test_locally_infeasible_only_for_auto_fast_sqp_from_paper_or_ik():
    loop = Scripted({"reach/paper-seeded": STUCK, "reach/dense": STUCK})
    cands = {a.name: loop._run(a, CASE, []) for a in ATTEMPTS[:2]}
    assert loop._locally_infeasible(cands["reach/paper-seeded"])
    assert not loop._locally_infeasible(cands["reach/dense"])  # a refinement proves nothing
    assert not Scripted({}, effort="best")._locally_infeasible(cands["reach/paper-seeded"])
    assert not Scripted({}, solver=SQP)._locally_infeasible(cands["reach/paper-seeded"])


class Timed(AttemptLoop):
    """The real :meth:`AttemptLoop._run` over a fake back-end whose every solve takes 2 s and
    fails the dense check."""

    robot = None
    effort = "fast"

    def __init__(self):
        self.solves, self.budgets = 0, []

    def _build(self, spec, solver, history=None, budget=None):
        self.budgets.append(budget)
        loop = self

        class Backend:
            def solve(self, x0, p):
                loop.solves += 1
                return SolveReport(x=np.zeros(1), status="Maximum_CpuTime_Exceeded",
                                   solved=False, iterations=5, solve_time=2.0)  # fmt: skip

        return SimpleNamespace(backend=Backend(), build_time=0.0)


def _fake_candidate(robot, built, attempt, case, p, rep):
    check = SimpleNamespace(ok=False, target_reached=False, violations=())
    return Candidate(attempt, rep, None, check, 1.0, 1.0)  # type: ignore[arg-type]


@pytest.mark.parametrize("budget, spend_once, solves",
                         [(3.0, True, 2), (None, True, 4), (3.0, False, 4)])  # fmt: skip
def test_a_budgeted_attempt_stops_trying_guesses_once_it_is_spent(monkeypatch, budget,
                                                                  spend_once, solves):  # fmt: skip
    """auto's Ipopt fallbacks (Attempt.budget, spend_once): the budget reaches the build (the
    engine's CPU cap) and no guess starts after the attempt has spent it; without one every
    guess runs; a named engine's attempt (spend_once False) caps each solve and tries every
    guess, and its message says what the budget cut (here: nothing of the guesses)."""
    monkeypatch.setattr(attempt_loop, "candidate", _fake_candidate)
    case = SimpleNamespace(spec=SPEC, params=lambda built: np.zeros(1), solved=[])
    loop = Timed()
    att = Attempt("reach/ik-seeded/ipopt", SPEC, Seed.IK, "ipopt", budget, spend_once)
    cand = loop._run(att, case, [np.zeros(1)] * 4)
    assert loop.solves == solves and loop.budgets == [budget]
    assert cand.report.solve_time == 2.0 * solves and cand.report.iterations == 5 * solves
    if budget is not None:
        assert "CPU budget of 3 s" in cand.report.message
        assert ("2 of 4 guesses not tried" in cand.report.message) == spend_once
