"""The generated C planner's iterate trace (ci_plan_p_trace) against the Python SQP's
(sqp_core.TraceRow), iteration by iteration, on Table IV, the random targets that once
disagreed (seeds 80, 102, 115 of test_solvers_cplan), partial goals (position only, axis,
the flat valley of structure A: position goal, via position, smooth end) and line paths whose
Newton steps need the path rows' curvature (seeds 127, 144: 1.2e-7 and 3.8e-7 apart without)
and goal tolerances whose rows differ in scale by ~1e5 (seeds 10, 117: unit rows in the
convexification, 3e-7 and 2e-7 apart without):
the same number of iterations in each stage, the same screened and active rows, step lengths
and stops, and the iterates equal to rounding. Stage 2 is run in Python from the C planner's
own stage-2 start, so the comparison is of one SQP on one problem; stage 1 from the same
perturbed guesses."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.codegen.cplan import task_case
from casadi_interp.nlp import rules
from casadi_interp.nlp.spec import stage1_spec
from casadi_interp.solvers import native

from .test_solvers_cplan import random_target
from .test_solvers_cplan_tasks import fast_cache  # noqa: F401  (the fixture)

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
if str(BENCH) not in sys.path:
    sys.path.insert(0, str(BENCH))

from random_tasks import combined  # noqa: E402

T, X0 = 2.0, np.zeros((4, 6))
#: stage 2's iterates (relative to 1 + max |x|) and objectives
X_TOL, F_TOL = 1e-10, 1e-10
#: after an elastic step: DAQP's soft rows and the C planner's piecewise Newton solve the
#: same elastic QP, whose penalty 1e6 costs ~6 digits (measured: 4.4e-9, random target 115)
X_EL_TOL = 1e-8
#: stage 1's iterates: eq. (12) has fewer residuals than controls, so its minimisers form a
#: manifold and Gauss–Newton's H = 2JᵀJ + 1e-8·I has a condition number ~1e10: its steps
#: (up to |d| ~ 500) agree only to ~1e-8 between two QP solvers (measured: <= 5e-8 relative,
#: random target 80). The end state it hands on is unique (the goal fixes q(T), q̇(T)), and
#: stage 2, with its unique minimiser, contracts the rest (its start is the C planner's)
X1_TOL = 1e-7
#: a stage-1 trial may part where its objective has settled (|Δf| <= this · |f| per
#: iteration): with iterates 1e-8 apart, the Armijo test on so small a decrease is a tie
#: (random target 80, trial 1: stalled at a local minimum, loss 6.3e-3, |Δf| / f = 5e-12,
#: α 0.5 in Python, 1 in C; such a trial is dropped in both)
TIE = 1e-10
#: step lengths: a power of 2 from the backtracking, equal in both, except where stage 1's step
#: bound starts the search at 1 / (the bound's ratio), which carries the step's own rounding
#: (its ∞-norm agrees to ~1e-9 between the QP solvers, above): then to this, relative
ALPHA_RTOL = 1e-8
#: a stage-1 trial whose objective is at most this in both has solved eq. (12) (the paper's
#: loss is 6e-12): there the ℓ1 merit's μ·Σ viol of rows broken at rounding level (4e-16) outweighs
#: f, and whether a step passes the Armijo test is rounding (random target 115, trial 0,
#: iteration 12: f 1.4e-17 in both, α 0.5 in Python, 1 in C): its iterate is compared, what
#: follows is not
SETTLED = 1e-15


def first_parting(py_rows, c_rows, xtol: float, ftol: float, tie: float = 0.0,
                  settled: float = 0.0):  # fmt: skip
    """The first iteration (1-based) where the two traces part, and why; None if they agree
    (with ``tie``: or if they part only once f changes by <= tie·|f| per iteration; with
    ``settled``: or only after an iterate, equal in both, where both objectives are <= it);
    after an elastic step the iterates are compared to :data:`X_EL_TOL` if that is looser."""
    elastic = False
    for i, (a, b) in enumerate(zip(py_rows, c_rows), 1):
        tol = max(xtol, X_EL_TOL) if elastic else xtol
        elastic = elastic or a.elastic
        if tie and i > 1 and abs(a.objective - py_rows[i - 2].objective) <= tie * abs(
                a.objective):  # fmt: skip
            return None
        dx = np.abs(a.x - b["x"]).max() / (1 + np.abs(a.x).max())
        df = abs(a.objective - b["objective"]) / (1 + abs(a.objective))
        # the stop's own QP (α = 0 in both, the last row) is at the solution, where the
        # multipliers of weakly active rows are rounding noise: its active count is a tie
        stop = i == len(py_rows) == len(c_rows) and a.alpha == b["alpha"] == 0.0
        why = [f"x {dx:.1e}" if dx > tol else "", f"f {df:.1e}" if df > ftol else "",
               "kept" if a.kept != b["kept"] else "",
               "active" if a.active != b["active"] and not stop else "",
               "alpha" if abs(a.alpha - b["alpha"]) > ALPHA_RTOL * abs(a.alpha) else "",
               "elastic" if a.elastic != bool(b["elastic"]) else ""]  # fmt: skip
        if settled and max(a.objective, b["objective"]) <= settled:
            return (i, ", ".join(w for w in why[:2] if w)) if any(why[:2]) else None
        if any(why):
            return i, ", ".join(w for w in why if w)
    if len(py_rows) != len(c_rows):
        return min(len(py_rows), len(c_rows)) + 1, f"{len(py_rows)} vs {len(c_rows)} iterations"
    return None


def _cases(py, robot):
    yield "table IV", task_case(py, ci.paper_target(), T, X0)
    for s in (80, 102, 115):
        yield f"random target {s}", task_case(py, random_target(robot, s), T, X0)
    for fam, s in (("position", 0), ("position", 3), ("axis", 0), ("axis", 1), ("A", 6),
                   ("A", 9), ("line path", 127), ("line path", 144), ("tolerances", 10),
                   ("tolerances", 117)):  # fmt: skip
        goal, kw = combined(robot, fam, s)
        yield f"{fam} {s}", task_case(py, goal, T, X0, **kw)


def test_c_trace_equals_the_python_sqp_trace(irb120, fast_cache):  # noqa: F811
    """Every stage-1 trial and stage 2: the same iterations, rows, step lengths; iterates to
    1e-10 (stage 1: 1e-8, its conditioning); and the plans' controls to 1e-10."""
    py = ci.Planner(irb120, solver="sqp")
    for name, case in _cases(py, irb120):
        cp = native.compiled_planner(irb120, case.spec)
        built = py._build(case.spec, "sqp")
        code, U, _, rows = cp.plan_p_trace(case.params(built))
        b1 = py._build(stage1_spec(case.spec), "sqp")
        p1 = b1.problem.parameters(case.X0, case.target, case.T, case.via)
        trials = sorted({r["trial"] for r in rows if r["stage"] == 1})
        assert trials == list(range(len(trials))) and trials, name
        for t in trials:
            c1 = [r for r in rows if r["stage"] == 1 and r["trial"] == t]
            tr: list = []
            b1.backend.solve(rules.perturbed_guess(t, b1.problem.n_x), p1, trace=tr)
            assert c1[0]["x"] == pytest.approx(tr[0].x, abs=0), name  # the same guesses
            part = first_parting(tr, c1, X1_TOL, X1_TOL, TIE, SETTLED)
            assert part is None, (name, "stage 1 trial", t, part)
        c2 = [r for r in rows if r["stage"] == 2]
        if not c2:  # stage 1 stalled in both (the same trials and iterates, above)
            continue
        tr = []
        rep = built.backend.solve(c2[0]["x"], case.params(built), trace=tr)
        part = first_parting(tr, c2, X_TOL, F_TOL)
        assert part is None, (name, "stage 2", part)
        assert np.abs(U.ravel() - rep.x).max() / (1 + np.abs(rep.x).max()) <= X_TOL, name
        assert code != 0 or rep.solved, name


def test_the_near_enough_stall_stops_a_trial_at_the_same_iteration_in_c_and_python(
        irb120, fast_cache):  # noqa: F811
    """Stage 1's near-enough stall (``Options.f_stall_near``, the C's S1_F_STALL_NEAR): a trial
    crawling at a loss <= STAGE1_STALLED stops where it fell by less than half over 3 steps —
    after the same number of iterations in both, well before the 40 it ran to without the
    rule, at the same loss to 1e-6 (axis 116, via pose 49 of the tasks' generator)."""
    py = ci.Planner(irb120, solver="sqp")
    for fam, s in (("axis", 116), ("via pose", 49)):
        goal, kw = combined(irb120, fam, s)
        case = task_case(py, goal, T, X0, **kw)
        cp = native.compiled_planner(irb120, case.spec)
        rows = cp.plan_p_trace(case.params(py._build(case.spec, "sqp")))[3]
        c1 = [r for r in rows if r["stage"] == 1 and r["trial"] == 0]
        b1 = py._build(stage1_spec(case.spec), "sqp")
        p1 = b1.problem.parameters(case.X0, case.target, case.T, case.via)
        tr: list = []
        rep = b1.backend.solve(rules.perturbed_guess(0, b1.problem.n_x), p1, trace=tr)
        assert "stalled" in rep.message and len(tr) == len(c1) < 20, (fam, len(tr), len(c1))
        f_py, f_c = tr[-1].objective, c1[-1]["objective"]
        assert f_py <= rules.STAGE1_STALLED and f_c == pytest.approx(f_py, rel=1e-6), fam


def test_first_parting_names_the_iteration():
    """The helper finds the first differing iteration (an iterate, the row counts, the
    iteration count) rather than passing blindly."""
    from casadi_interp.solvers.sqp_core import TraceRow

    def row(i, x, kept=3):
        return TraceRow(i, np.array(x, float), 1.0, 0.0, 1.0, 1.0, kept, 1, False)

    def crow(r):
        return {"x": r.x, "objective": r.objective, "kept": r.kept, "active": r.active,
                "alpha": r.alpha, "elastic": int(r.elastic)}  # fmt: skip

    a = [row(1, [0.0, 1.0]), row(2, [1.0, 1.0])]
    assert first_parting(a, [crow(r) for r in a], 1e-10, 1e-12) is None
    b = [crow(a[0]), crow(row(2, [1.0, 1.0 + 1e-6]))]
    assert first_parting(a, b, 1e-10, 1e-12)[0] == 2
    assert first_parting(a, [crow(a[0]), crow(row(2, [1.0, 1.0], kept=4))], 1e-10, 1e-12) == (
        2, "kept")  # fmt: skip
    assert first_parting(a, [crow(a[0])], 1e-10, 1e-12) == (2, "2 vs 1 iterations")
    # a settled objective: a different step length is no parting there, a different iterate is
    low = [TraceRow(1, np.zeros(2), 1e-17, 0.0, 1e-7, 0.5, 3, 1, False)]
    half = [crow(low[0]) | {"alpha": 1.0}]
    assert first_parting(low, half, 1e-10, 1e-12) == (1, "alpha")
    assert first_parting(low, half, 1e-10, 1e-12, settled=1e-15) is None
    assert first_parting(low, [half[0] | {"x": np.ones(2)}], 1e-10, 1e-12,
                         settled=1e-15)[0] == 1  # fmt: skip


def test_the_second_order_correction_is_the_same_in_c_and_python(fast_cache):  # noqa: F811
    """The reach's second-order correction (``sqp_core.Options.soc``, the C's S2_SOC): on a
    Panda target whose reach crawled at α ≈ 1/64 to the iteration limit without it (home start,
    seed 4 of test_solvers_native's generator), C and Python take the same arcs: the same
    iterations, rows and step lengths, iterates to 1e-10; without it Python runs to max_iter."""
    import dataclasses

    panda = ci.load_robot("panda")
    q = np.random.default_rng(4).uniform(0.7 * panda.q_min, 0.7 * panda.q_max)
    X0p = np.zeros((4, 7))
    X0p[0] = panda.home
    py = ci.Planner(panda, solver="sqp")
    case = task_case(py, ci.Target.from_pose(panda.fk(q)), T, X0p)
    built = py._build(case.spec, "sqp")
    assert built.backend.opts.soc
    code, U, _, rows = native.compiled_planner(panda, case.spec).plan_p_trace(
        case.params(built))  # fmt: skip
    c2 = [r for r in rows if r["stage"] == 2]
    tr: list = []
    rep = built.backend.solve(c2[0]["x"], case.params(built), trace=tr)
    assert code == 0 and rep.solved
    assert first_parting(tr, c2, X_TOL, F_TOL) is None
    assert np.abs(U.ravel() - rep.x).max() / (1 + np.abs(rep.x).max()) <= X_TOL
    opts = built.backend.opts
    built.backend.opts = dataclasses.replace(opts, soc=False)
    try:
        without = built.backend.solve(c2[0]["x"], case.params(built))
    finally:
        built.backend.opts = opts
    assert without.iterations >= 3 * rep.iterations, (without.iterations, rep.iterations)
