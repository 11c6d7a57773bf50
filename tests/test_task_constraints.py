"""Planning with task-space path constraints, checked against Pinocchio's FK on a dense grid of
the returned trajectory: straight lines with held orientation on the IRB-120, the UR5 and the
Panda, corners through a via-point, a binding TCP speed limit, a box, what cannot be met."""

from __future__ import annotations

from importlib import resources
from types import SimpleNamespace

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp._util import read_toml
from casadi_interp.check.paths import PathViolation
from casadi_interp.cli import main
from casadi_interp.errors import ModelError
from casadi_interp.nlp.problem import Problem
from casadi_interp.planning.attempt import Case
from casadi_interp.planning.diagnose import explain
from casadi_interp.planning.inputs import make_case
from casadi_interp.problem_file.load import load_problem
from casadi_interp.solvers import native

from .oracles import UR5, PinIRB120, pin_dh, tr

pin = pytest.importorskip("pinocchio", reason="Pinocchio is the test oracle")


class Oracle:
    """TCP pose and linear velocity by Pinocchio (world-aligned)."""

    def __init__(self, name: str):
        if name == "irb120":
            o = PinIRB120()
            self.model, self.frame = o.model, o.flange
        elif name == "ur5":
            self.model = pin.buildModelFromUrdf(str(UR5))
            self.frame = self.model.getFrameId("tool0")
        else:
            path = resources.files("casadi_interp.robot") / "data" / "panda.toml"
            with resources.as_file(path) as p:
                data, _ = read_toml(p, "panda", ModelError)
            self.model, self.frame = pin_dh(data["joints"], "modified", np.eye(4),
                                            tr(z=0.107), [0, 0, -9.81])  # fmt: skip
        self.data = self.model.createData()

    def tcp(self, Q, QD):
        P, R, V = [], [], []
        for q, qd in zip(Q, QD):
            pin.forwardKinematics(self.model, self.data, q, qd)
            pin.updateFramePlacements(self.model, self.data)
            T = self.data.oMf[self.frame]
            P.append(T.translation.copy())
            R.append(T.rotation.copy())
            V.append(pin.getFrameVelocity(self.model, self.data, self.frame,
                                          pin.LOCAL_WORLD_ALIGNED).linear.copy())  # fmt: skip
        return np.array(P), np.array(R), np.array(V)


def _dense(res, oracle, n=1500):
    t = np.linspace(0, res.duration, n)
    return t, *oracle.tcp(res.trajectory.position(t), res.trajectory.velocity(t))


def _segment_distance(P, a, b):
    d = b - a
    s = np.clip((P - a) @ d / (d @ d), 0, 1)
    return np.linalg.norm(P - a - s[:, None] * d, axis=1)


def _angle(R, R0):
    return np.arccos(np.clip((np.einsum("nij,ij->n", R, R0) - 1) / 2, -1, 1))


LINES = [("irb120", (0.0, 0.15, -0.05), "auto"), ("irb120", (0.0, 0.15, -0.05), "ipopt"),
         ("ur5", (0.1, 0.1, -0.1), "auto"), ("panda", (0.05, 0.1, 0.0), "auto")]


@pytest.mark.parametrize("name, move, solver", LINES)
def test_straight_line_with_held_orientation(name, move, solver):
    robot = ci.load_robot(name)
    F0 = robot.fk(robot.home)
    tgt = ci.Target(F0[:3, 3] + move, orientation=F0[:3, :3])
    tol, otol = 2e-3, 0.02
    res = ci.plan(robot, tgt, 1.5, solver=solver,
                  constraints=[ci.LinePath(tol, orientation="hold", orientation_tolerance=otol)])
    assert res.success
    t, P, R, _ = _dense(res, Oracle(name))
    dist = _segment_distance(P, F0[:3, 3], tgt.position)
    assert dist.max() <= tol * (1 + 1e-6)
    assert _angle(R, F0[:3, :3]).max() <= otol * (1 + 1e-6)
    np.testing.assert_allclose(P[-1], tgt.position, atol=1e-7)
    rep = res.constraint_report["line_path[0]"]
    assert rep["distance to the line [m]"]["value"] == pytest.approx(dist.max(), abs=2e-5)
    assert rep["distance to the line [m]"]["limit"] == tol


def test_slsqp_plans_a_line_too():
    """The same rows on SciPy's SLSQP (knots only: SLSQP's dense QP is the slow part)."""
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    tgt = ci.Target(F0[:3, 3] + (0.0, 0.15, -0.05), orientation=F0[:3, :3])
    res = ci.plan(robot, tgt, 1.5, solver="slsqp", constraint_points=0,
                  constraints=[ci.LinePath(3e-3)])  # fmt: skip
    assert res.success and res.attempts[-1].solver == "slsqp"
    _, P, _, _ = _dense(res, Oracle("irb120"))
    assert _segment_distance(P, F0[:3, 3], tgt.position).max() <= 3e-3 * (1 + 1e-6)


def test_the_unconstrained_plan_leaves_the_line():
    """The constraint is what keeps the line: without it the same move bows out."""
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    tgt = ci.Target(F0[:3, 3] + (0.0, 0.15, -0.05), orientation=F0[:3, :3])
    res = ci.plan(robot, tgt, 1.5)
    _, P, _, _ = _dense(res, Oracle("irb120"), 300)
    assert _segment_distance(P, F0[:3, 3], tgt.position).max() > 5e-3


def test_corner_through_a_position_via_point():
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    p0 = F0[:3, 3]
    corner, end = p0 + [0.0, 0.12, 0.0], p0 + [0.0, 0.12, -0.12]
    via = [ci.Waypoint(1.0, ci.Target(corner))]
    tol = 3e-3
    res = ci.plan(robot, ci.Target(end, orientation=F0[:3, :3]), 2.0, via=via,
                  constraints=[ci.LinePath(tol)])  # fmt: skip
    assert res.success
    t, P, _, _ = _dense(res, Oracle("irb120"), 2000)
    first = t <= 1.0
    assert _segment_distance(P[first], p0, corner).max() <= tol * (1 + 1e-6)
    assert _segment_distance(P[~first], corner, end).max() <= tol * (1 + 1e-6)
    assert np.linalg.norm(P[np.argmin(abs(t - 1.0))] - corner) < 1e-3


def test_tcp_speed_limit_binds():
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    tgt = ci.Target(F0[:3, 3] + [0.0, 0.3, -0.1], orientation=F0[:3, :3])
    oracle = Oracle("irb120")
    free = ci.plan(robot, tgt, 1.5)
    v_free = np.linalg.norm(_dense(free, oracle)[3], axis=1).max()
    vmax = 0.32
    assert v_free > vmax * 1.1  # the limit binds
    res = ci.plan(robot, tgt, 1.5, constraints=[ci.MaxTcpSpeed(vmax)])
    assert res.success
    v = np.linalg.norm(_dense(res, oracle)[3], axis=1).max()
    assert v <= vmax * (1 + 1e-6)
    assert res.constraints[0].v == vmax


def test_tcp_box():
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    p0 = F0[:3, 3]
    tgt = ci.Target(p0 + [-0.05, 0.2, -0.1], orientation=F0[:3, :3])
    lo, hi = p0 + [-0.08, -0.01, -0.12], p0 + [0.01, 0.22, 0.01]
    res = ci.plan(robot, tgt, 1.5, constraints=[ci.TcpBox(lo, hi)])
    assert res.success
    _, P, _, _ = _dense(res, Oracle("irb120"))
    assert np.all(P >= lo - 1e-6) and np.all(P <= hi + 1e-6)


def test_speed_that_cannot_be_met_is_a_planning_outcome():
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    tgt = ci.Target(F0[:3, 3] + [0.0, 0.3, -0.1], orientation=F0[:3, :3])
    res = ci.plan(robot, tgt, 1.0, constraints=[ci.MaxTcpSpeed(1e-3)], raise_on_failure=False)
    assert not res.success and res.status == "path_infeasible"
    assert res.message.startswith("max_tcp_speed[0]: the TCP must cover 0.3162 m")
    with pytest.raises(ci.InfeasibleError, match=r"max_tcp_speed\[0\].*316.2 s is needed"):
        ci.plan(robot, tgt, 1.0, constraints=[ci.MaxTcpSpeed(1e-3)])


def test_bad_constraints_are_refused_before_solving():
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    tgt = ci.Target(F0[:3, 3] + [0.0, 0.1, 0.0])
    with pytest.raises(ci.InputError, match=r"constraints\[0\].during: \(0, 3\) s ends after"):
        ci.plan(robot, tgt, 2.0, constraints=[ci.MaxTcpSpeed(1.0, during=(0, 3))])
    with pytest.raises(ci.InputError, match="'slerp' needs every pinned orientation, and the"
                                            " target leaves it free"):
        ci.plan(robot, tgt, 2.0, constraints=[
            ci.LinePath(1e-3, orientation="slerp", orientation_tolerance=0.1)])
    with pytest.raises(ci.InputError, match=r"the start's TCP .* is outside the TcpBox"):
        ci.plan(robot, tgt, 2.0, constraints=[ci.TcpBox(F0[:3, 3] + 0.1, F0[:3, 3] + 0.2)])
    with pytest.raises(ci.InputError, match=r"the start's tool axis is 1.571 rad from the"
                                            r" KeepAxis axis \[1.0, 0.0, 0.0\], beyond angle"):
        ci.plan(robot, tgt, 2.0, constraints=[ci.KeepAxis([1, 0, 0], angle=0.1)])  # z is up
    with pytest.raises(ci.InputError, match=r"constraints\[0\]: expected a casadi_interp path"):
        ci.plan(robot, tgt, 2.0, constraints=[{"kind": "line_path"}])


def test_one_built_problem_serves_every_tolerance_and_kinds_key_the_cache():
    robot = ci.load_robot("irb120")
    X0 = np.zeros((4, 6))
    X0[0] = robot.home
    tgt = ci.Target(robot.fk(robot.home)[:3, 3] + [0, 0.1, 0], orientation=np.eye(3))
    planner = ci.Planner(robot)
    a = planner_case(planner, tgt, [ci.LinePath(1e-3)])
    b = planner_case(planner, tgt, [ci.LinePath(5e-3)])
    c = planner_case(planner, tgt, [ci.MaxTcpSpeed(0.5)])
    d = planner_case(planner, tgt, [ci.LinePath(1e-3, orientation="hold",
                                                orientation_tolerance=0.1)])  # fmt: skip
    assert a.spec == b.spec and hash(a.spec) == hash(b.spec)
    assert a.spec != c.spec and a.spec != d.spec
    prob = Problem(robot, a.spec)
    pa, pb = params_of(a, prob), params_of(b, prob)
    assert pa.size == pb.size == prob.n_p and not np.allclose(pa, pb)
    g = prob.nlp["g"]
    names = [lab for lab in prob.constraint_names if lab[0].startswith("line_path[0]")]
    assert prob.lbg.size == g.numel() == len(prob.constraint_names)
    assert len(names) == prob.point_times.size  # one tube row per constraint point
    assert native.supported(a.spec) and native.supported(d.spec)  # the C planner takes them


def planner_case(planner, tgt, cons) -> Case:
    return make_case(planner.robot, planner.spec, False, tgt, 1.5, None, None, (), "free", (),
                     False, False, 0.01, None, (), 10.0, cons)  # fmt: skip


def params_of(case: Case, prob: Problem) -> np.ndarray:
    return prob.parameters(case.X0, case.target, case.T, case.via, None, case.paths)


def test_result_json_records_the_constraints(tmp_path):
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    tgt = ci.Target(F0[:3, 3] + [0.0, 0.1, 0.0], orientation=F0[:3, :3])
    cons = [ci.LinePath(3e-3), ci.MaxTcpSpeed(0.3, during=(0.0, 1.0))]
    res = ci.plan(robot, tgt, 1.5, constraints=cons)
    res.save(tmp_path / "r.json")
    back = ci.load_result(tmp_path / "r.json")
    assert [c.to_dict() for c in back.constraints] == [c.to_dict() for c in cons]
    assert back.constraint_report == res.constraint_report
    assert set(back.constraint_report) == {"line_path[0]", "max_tcp_speed[1]"}
    assert back.extras["path_points"][0] == pytest.approx(list(F0[:3, 3]))


PROBLEM = """robot = "irb120"
duration = 1.5
angle_unit = "deg"
[target]
position = [0.34, 0.1, 0.739]
quat = [1, 0, 0, 0]
[[constraints]]
kind = "line_path"
tolerance = 0.003
orientation = "hold"
orientation_tolerance = 2.0
[[constraints]]
kind = "tcp_box"
lo = [0.2, -0.1, 0.5]
hi = [0.5, 0.3, 0.8]
"""


def test_problem_file_constraints_and_cli_flags(tmp_path, capsys):
    f = tmp_path / "p.toml"
    f.write_text(PROBLEM)
    prob = load_problem(f, {"constraints": [{"kind": "max_tcp_speed", "v": 0.3}]})
    cons = prob.plan_kwargs["constraints"]
    assert [c.kind for c in cons] == ["line_path", "tcp_box", "max_tcp_speed"]
    assert cons[0].orientation_tolerance == pytest.approx(np.radians(2.0))  # angle_unit
    bad = tmp_path / "bad.toml"
    bad.write_text(PROBLEM.replace('kind = "tcp_box"', 'kind = "tube"'))
    with pytest.raises(ci.InputError, match=r"bad.toml': constraints\[1\]: constraint kind:"
                                            r" 'tube' is not known"):
        load_problem(bad)
    bad.write_text(PROBLEM.replace("tolerance = 0.003", "tolerance = -1"))
    with pytest.raises(ci.InputError, match=r"constraints\[0\]: LinePath.tolerance: -1"):
        load_problem(bad)
    out = tmp_path / "out"
    code = main(["plan", str(f), "--line-path", "0.004", "--max-tcp-speed", "0.3",
                 "--out", str(out), "--html-only"])  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    assert "line_path[2] distance to the line [m]: worst" in text
    kinds = [c.kind for c in ci.load_result(out / "result.json").constraints]
    assert kinds == ["line_path", "tcp_box", "line_path", "max_tcp_speed"]


def test_minimum_time_under_a_tcp_speed_limit():
    """duration="min" with MaxTcpSpeed: the plan found keeps the speed (Pinocchio), and its T
    is at least the move's length over the limit."""
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    move = np.array([0.0, 0.15, -0.05])
    tgt = ci.Target(F0[:3, 3] + move, orientation=F0[:3, :3])
    vmax = 0.2
    res = ci.plan(robot, tgt, "min", max_duration=3.0, intervals=6,
                  constraints=[ci.MaxTcpSpeed(vmax)])  # fmt: skip
    assert res.success
    assert np.linalg.norm(move) / vmax < res.duration < 3.0
    v = np.linalg.norm(_dense(res, Oracle("irb120"))[3], axis=1).max()
    assert v <= vmax * (1 + 1e-6)


def test_a_tube_missed_between_the_points_is_refined():
    """With the knots alone a 0.2 mm tube holds there but not between them: the dense check
    fails the first attempt and the refined one (more constraint points) holds it."""
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    tgt = ci.Target(F0[:3, 3] + (0.0, 0.15, -0.05), orientation=F0[:3, :3])
    res = ci.plan(robot, tgt, 1.5, constraint_points=0, constraints=[ci.LinePath(2e-4)])
    first = next(a for a in res.attempts if a.name == "reach/paper-seeded")
    assert not first.success and res.winner == "reach/dense"
    _, P, _, _ = _dense(res, Oracle("irb120"), 3000)
    assert _segment_distance(P, F0[:3, 3], tgt.position).max() <= 2e-4 * (1 + 1e-6)


def _peak_acceleration(res, oracle, n=600):
    t = np.linspace(0, res.duration, n)
    Q, QD, QDD = (res.trajectory.position(t), res.trajectory.velocity(t),
                  res.trajectory.acceleration(t))  # fmt: skip
    out = []
    for q, qd, qdd in zip(Q, QD, QDD):
        pin.forwardKinematics(oracle.model, oracle.data, q, qd, qdd)
        pin.updateFramePlacements(oracle.model, oracle.data)
        a = pin.getFrameClassicalAcceleration(oracle.model, oracle.data, oracle.frame,
                                              pin.LOCAL_WORLD_ALIGNED)  # fmt: skip
        out.append(np.linalg.norm(a.linear))
    return max(out)


def test_tcp_acceleration_limit_binds_and_the_tool_axis_stays_up():
    robot = ci.load_robot("irb120")
    F0 = robot.fk(robot.home)
    tilt = np.array([[1, 0, 0], [0, np.cos(0.05), -np.sin(0.05)], [0, np.sin(0.05), np.cos(0.05)]])
    tgt = ci.Target(F0[:3, 3] + [0.0, 0.2, -0.1], orientation=tilt @ F0[:3, :3])
    oracle = Oracle("irb120")
    a_free = _peak_acceleration(ci.plan(robot, tgt, 1.5), oracle)
    amax, angle = 0.8 * a_free, 0.08
    res = ci.plan(robot, tgt, 1.5, constraints=[ci.MaxTcpAcceleration(amax),
                                                ci.KeepAxis((0, 0, 1), angle=angle)])
    assert res.success
    assert _peak_acceleration(res, oracle) <= amax * (1 + 1e-4)
    _, _, R, _ = _dense(res, oracle)
    assert np.arccos(np.clip(R[:, 2, 2], -1, 1)).max() <= angle * (1 + 1e-6)


def test_the_failure_message_names_the_binding_constraint_time_and_excess():
    """What a plan failing the dense check on a path constraint reports (its explanation,
    from the violations the check found; no solve)."""
    traj = ci.Trajectory(1.5, np.zeros((4, 6)), np.zeros((6, 6)))
    hits = (PathViolation("line_path[0]", "distance to the line [m]", 0.669, 0.003432, 1e-4),
            PathViolation("max_tcp_speed[1]", "TCP speed [m/s]", 0.9, 0.26, 0.25))
    res = SimpleNamespace(duration=traj.duration, violations=hits, extras={},
                          status="path_violated", errors={})  # fmt: skip
    cls, msg = explain(res, None)
    assert cls is ci.PlanningError
    assert msg.startswith("no trajectory meeting the path constraints found in T = 1.5 s"
                          " (path_violated): binding: line_path[0] distance to the line [m]"
                          " 0.003432 beyond 0.0001 (by 0.00333) at t = 0.6690 s;"
                          " max_tcp_speed[1] TCP speed [m/s] 0.26 beyond 0.25")
