"""nlp.problem: the NLP's structure and parameter layout, built without a solver."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec


def test_problem_structure_without_solver(irb120):
    """Building is separate from solving: sizes and bounds are as documented."""
    pr = Problem(irb120, ProblemSpec(constraint_points=2))
    # p: X0 (4·6), the goal's numbers (29 + 2·6, goal.goal_params), no obstacles or vias, T
    assert pr.nlp["x"].numel() == 36 and pr.n_p == 4 * 6 + 29 + 2 * 6 + 1
    assert pr.lbg.shape == pr.ubg.shape and np.all(pr.lbg <= pr.ubg)
    npts = 6 * 2 + 6
    assert len(pr.point_times) == npts and pr.point_times[-1] == 1.0
    labels = {n[0] for n in pr.constraint_names}
    assert {"position", "velocity", "torque", "target position", "target twist"} <= labels


# ---- the symbolic lowering and the dense SQP's rows are one NLP -----------------------------
from casadi_interp.planning.inputs import make_case  # noqa: E402
from casadi_interp.solvers.sqp import SqpBackend  # noqa: E402


def _tasks(robot):
    tgt = ci.paper_target()
    p_mid = robot.fk(np.array([0.5, 0.3, -0.1, 0.2, 0.4, 0.1]))[:3, 3]
    q1 = np.array([0.3, 0.2, -0.2, 0.1, 0.3, 0.2])
    return {
        "paper goal": (tgt, {}),
        "position": (ci.Target(position=tgt.position), {}),
        "axis, tolerances": (ci.Target(position=tgt.position, axis=(0, 0, -1),
                                       position_tolerance=1e-3, orientation_tolerance=0.05),
                             {}),
        "joint": (ci.JointTarget(q=q1, qd=np.zeros(6)), {}),
        "vias": (tgt, {"via": [ci.Waypoint(time=0.7, target=ci.Target(position=p_mid)),
                               ci.Waypoint(time=1.3, q=q1)]}),
        "smooth end": (tgt, {"end": "smooth"}),
        "workspace": (tgt, {"floor": True, "self_collision": True,
                            "obstacles": [ci.Sphere(center=(0.3, -0.3, 0.5), radius=0.05)]}),
    }  # fmt: skip


def _case(robot, target, kw, start):
    args = dict(via=(), end="free", obstacles=(), floor=False, self_collision=False,
                clearance=0.01, radii=None, allowed_pairs=())
    args.update(kw)
    return make_case(robot, ProblemSpec(constraint_points=1), False, target, 2.0, None, start,
                     args["via"], args["end"], args["obstacles"], args["floor"],
                     args["self_collision"], args["clearance"], args["radii"],
                     args["allowed_pairs"], 10.0)  # fmt: skip


@pytest.mark.parametrize("family", list(_tasks(ci.load_robot("irb120"))))
def test_the_symbolic_nlp_and_the_dense_sqp_state_the_same_rows(irb120, family):
    """Every row (by its label) has the same value and bounds in both lowerings, at random
    controls, from a start beyond a position limit (the first-interval rule) and moving."""
    target, kw = _tasks(irb120)[family]
    start = np.zeros((4, 6))
    start[0, 0] = irb120.q_max[0]  # at the limit: inside the margin
    start[1] = 0.2
    case = _case(irb120, target, kw, start)
    problem = Problem(irb120, case.spec)
    p = case.params(type("B", (), {"problem": problem})())
    sqp = SqpBackend(problem)
    rng = np.random.default_rng(7)
    x = rng.normal(size=problem.n_x) * 0.5
    blocks, _ = sqp.blocks(x, sqp._ctx(p), jac=False)
    sq = {lab: (v, lo, hi) for b in blocks
          for lab, v, lo, hi in zip(b.labels, b.value, b.lo, b.hi)}  # fmt: skip
    g = np.asarray(ca.Function("g", [problem.nlp["x"], problem.nlp["p"]],
                               [problem.nlp["g"]])(x, p)).ravel()  # fmt: skip
    lbg, ubg = problem.bounds(p)
    sym = {lab: (v, lo, hi) for lab, v, lo, hi in zip(problem.constraint_names, g, lbg, ubg)}
    assert len(sym) == g.size == lbg.size  # labels are unique
    # the SQP keeps torque rows of every joint (all finite on the IRB-120): the same set
    assert set(sym) == set(sq), set(sym) ^ set(sq)
    for lab, (v, lo, hi) in sym.items():
        v2, lo2, hi2 = sq[lab]
        assert v == pytest.approx(v2, rel=1e-9, abs=1e-9), lab
        assert (lo, hi) == (pytest.approx(lo2), pytest.approx(hi2)), lab
    pos1 = [lab for lab in sym if lab[0] == "position" and lab[1] == 0]
    first = [lab for lab in pos1 if lab[2] <= 1 / case.spec.intervals + 1e-12]
    assert first and all(sym[lab][2] == irb120.q_max[0] for lab in first)
    assert all(sym[lab][2] < irb120.q_max[0] for lab in pos1 if lab not in first)

