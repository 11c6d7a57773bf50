"""The planner against independent checks: a hand-built Pinocchio model and numpy DH FK."""

from __future__ import annotations

import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.check import verify as _verify
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec, stage1_spec
from casadi_interp.planning import seed
from casadi_interp.planning.planner import ENGINE_BUDGET, FALLBACK_BUDGET
from casadi_interp.solvers import CPU_BUDGET_STATUS
from casadi_interp.solvers.nlpsol import NlpsolBackend

from .oracles import UR5, PinIRB120, numpy_fk, witnessed_targets


@pytest.fixture(scope="module")
def irb():
    return ci.load_robot("irb120")


@pytest.fixture(scope="module")
def pin_irb():
    return PinIRB120()


@pytest.fixture(scope="module")
def table4(irb):
    return ci.plan(irb, ci.paper_target(), duration=2.0)


def assert_within_limits_pinocchio(res, pin_model, robot):
    """q, q̇ within limits and Pinocchio's τ within limits at 1 kHz over [0, T]."""
    T = res.trajectory.duration
    t = np.linspace(0.0, T, int(round(1000 * T)) + 1)
    S = res.trajectory.sample(t)
    q, qd, qdd = S[:, 0], S[:, 1], S[:, 2]
    tol = 1e-6
    assert np.all(q >= robot.q_min - tol) and np.all(q <= robot.q_max + tol)
    assert np.all(np.abs(qd) <= robot.v_max * (1 + tol))
    tau = np.array([pin_model.rnea(*x) for x in zip(q, qd, qdd)])
    assert np.all(np.abs(tau) <= robot.tau_max * (1 + tol)), np.abs(tau).max(axis=0)


def test_table4_default_reaches_target_exactly(table4, pin_irb):
    """Table IV: final pose by independent numpy DH FK and twist by Pinocchio within 1e-9."""
    res = table4
    assert res.success and res.status == "solved" and not res.violations
    end = res.trajectory.sample(res.trajectory.duration)[0]
    tgt = ci.paper_target()
    T = numpy_fk(end[0])
    assert np.linalg.norm(T[:3, 3] - tgt.position) < 1e-9
    assert np.linalg.norm(T[:3, :3] - tgt.orientation) < 1e-9
    _, twist = pin_irb.pose_twist(end[0], end[1])
    assert np.linalg.norm(twist - tgt.twist) < 1e-9


def test_table4_default_respects_limits_at_1khz(table4, pin_irb, irb):
    assert_within_limits_pinocchio(table4, pin_irb, irb)


def test_table4_starts_at_rest_and_is_continuous(table4):
    tr = table4.trajectory
    assert np.array_equal(tr.sample(0.0)[0, : tr.order], np.zeros((4, 6)))
    for i, tk in enumerate(tr.knot_times[1:-1], start=1):
        left = tr.sample(tk - 1e-9)[0, : tr.order]
        right = tr.sample(tk + 1e-9)[0, : tr.order]
        assert np.allclose(left, right, atol=1e-5), i


def test_paper_formulation_reproduces_loss_and_is_flagged(irb, pin_irb):
    """Knots-only eq. (12): loss below the paper's 6.27e-12, but limits break between knots."""
    res = ci.plan(irb, ci.paper_target(), 2.0, formulation="paper", constraint_points=0,
                  raise_on_failure=False)  # fmt: skip
    assert res.loss <= 6.27e-12
    assert not res.success and res.violations
    # each reported violation is real according to Pinocchio / the exact polynomial
    for v in res.violations:
        S = res.trajectory.sample(v.time)[0]
        if v.quantity == "torque":
            val = pin_irb.rnea(S[0], S[1], S[2])[v.joint_index]
            assert abs(val) > irb.tau_max[v.joint_index]
        elif v.quantity == "velocity":
            assert abs(S[1, v.joint_index]) > irb.v_max[v.joint_index]
        else:
            q = S[0, v.joint_index]
            assert q > irb.q_max[v.joint_index] or q < irb.q_min[v.joint_index]
    with pytest.raises(ci.PlanningError) as e:
        ci.plan(irb, ci.paper_target(), 2.0, formulation="paper", constraint_points=0)
    assert e.value.result is not None and e.value.result.violations


def test_opti_and_nlpsol_give_the_same_solution(irb):
    """One problem definition: solving the Opti object equals solving via nlpsol."""
    pr = Problem(irb, ProblemSpec(formulation="reach", constraint_points=2))
    tgt = ci.paper_target()
    p = pr.parameters(np.zeros((4, 6)), tgt, 2.0)
    q_star = seed.ik(irb, tgt)
    end = np.zeros((4, 6))
    end[0], end[1] = q_star, seed.end_velocity(irb, q_star, tgt.twist)
    x0 = seed.steer_controls(4, 6, np.zeros((4, 6)), end, 2.0).ravel()
    rep = NlpsolBackend(pr, "ipopt").solve(x0, p)
    x_nlp = rep.x
    opti = pr.opti.copy()
    opti.set_value(opti.p, p)
    opti.set_initial(opti.x, x0)
    ipopt = {"print_level": 0, "sb": "yes", "tol": 1e-10, "constr_viol_tol": 1e-10,
             "mu_strategy": "adaptive"}  # fmt: skip
    opti.solver("ipopt", {"print_time": False, "expand": True}, ipopt)
    sol = opti.solve()
    x_opti = np.asarray(sol.value(opti.x)).ravel()
    assert rep.solved
    assert np.allclose(x_opti, x_nlp, atol=1e-6, rtol=1e-6)
    assert float(pr.loss_fn(x_opti, p)) < 1e-12


def test_save_and_load_round_trip(table4, tmp_path):
    path = tmp_path / "plan.json"
    table4.save(path)
    back = ci.load_result(path)
    t = np.linspace(0, 2, 333)
    assert np.array_equal(back.trajectory.sample(t), table4.trajectory.sample(t))
    assert np.array_equal(back.controls, table4.controls)
    assert back.success == table4.success and back.robot == table4.robot
    assert np.allclose(
        back.trajectory.with_robot(back.robot).torques(t), table4.trajectory.torques(t)
    )


def test_seeded_random_targets_succeed(irb, pin_irb):
    """A seeded subset of the 100-target benchmark: every witnessed target is reached."""
    planner = ci.Planner(irb)
    for target, _, _ in witnessed_targets(irb, 4, seed=7):
        res = planner.plan(target, 2.0, raise_on_failure=False)
        assert res.success, res.status
        assert_within_limits_pinocchio(res, pin_irb, irb)


@pytest.mark.parametrize("seed", [11, 42, 2024, 6906])  # 6906: the wrist near q5 = 0
def test_seeded_witnessed_targets_are_reached(seed):
    """Witness-feasible targets (fixed seeds, so the test is deterministic): reached, start
    state exact, and an independent 5 kHz check confirms the success."""
    robot = ci.load_robot("irb120")
    ((target, _, _),) = witnessed_targets(robot, 1, seed=seed)
    res = ci.plan(robot, target, 2.0, raise_on_failure=False)
    tr = res.trajectory
    assert np.array_equal(tr.sample(0.0)[0, :4], np.zeros((4, 6)))
    assert res.success
    chk = _verify.check(tr, robot, target, points_per_interval=200, rate=5000)
    assert chk.ok


def test_ur5_urdf_plans_a_witnessed_target():
    """The planner is not IRB-120 specific: the UR5 URDF reaches witnessed targets."""
    ur5 = ci.load_robot(UR5, base="base_link", tip="tool0")
    for target, _, _ in witnessed_targets(ur5, 2, seed=3, duration=2.0):
        res = ci.plan(ur5, target, 2.0, raise_on_failure=False)
        assert res.success, (res.status, res.attempts)
        T = ur5.fk(res.trajectory.position(2.0)[0])
        assert np.linalg.norm(T[:3, 3] - target.position) < 1e-9


def test_redundant_seven_joint_arm_from_a_non_zero_start():
    """A 7-joint modified-DH arm (redundant), starting away from zero (its joint 4 excludes 0)."""
    robot = ci.load_robot(Path(__file__).parent / "data" / "arm7_modified_dh.toml")
    q0 = np.radians([0, -30, 0, -120, 0, 90, 45])
    for target, _, _ in witnessed_targets(robot, 2, seed=5, frac=0.5, q_start=q0):
        res = ci.plan(robot, target, 2.0, q0=q0, raise_on_failure=False)
        assert res.success, (res.status, res.attempts)
        assert np.allclose(res.trajectory.position(0.0)[0], q0, atol=0, rtol=0)
        T = robot.fk(res.trajectory.position(2.0)[0])
        assert np.linalg.norm(T[:3, 3] - target.position) < 1e-9


def test_other_orders_and_intervals(irb):
    """Order 3 (jerk control) and 8 intervals also plan Table IV."""
    res = ci.plan(irb, ci.paper_target(), 2.0, order=3, intervals=8, raise_on_failure=False)
    assert res.success, res.status
    assert res.controls.shape == (8, 6) and res.trajectory.order == 3


# ---------------------------------------------------------------------------------- bad input
def test_target_out_of_reach_says_how_far(irb):
    with pytest.raises(ci.TargetError, match="out of reach.*m too far"):
        ci.plan(irb, ci.Target(position=[2.0, 0, 0.5]), 2.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"position": [0.3, 0, 0.5], "orientation": np.diag([1.0, 1.0, 2.0])}, "not a rotation"),
        ({"position": [0.3, 0, 0.5], "quat": [0, 0, 0, 0]}, "zero norm"),
        ({"position": [np.nan, 0, 0.5]}, "finite"),
        ({"position": [0.3, 0, 0.5], "linear_velocity": [np.inf, 0, 0]}, "finite"),
        ({"position": [0.3, 0]}, r"shape \(3,\)"),
        ({"position": [0.3, 0, 0.5], "rpy": [0, 0, 0], "quat": [1, 0, 0, 0]}, "once"),
    ],
)
def test_bad_targets(kwargs, match):
    with pytest.raises(ci.TargetError, match=match):
        ci.Target(**kwargs)


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"duration": 0.0}, ci.InputError, "duration"),
        ({"duration": float("nan")}, ci.InputError, "duration"),
        ({"order": 0}, ci.InputError, "order"),
        ({"intervals": 3}, ci.InputError, "intervals: 3 must be >= order"),
        ({"q0": [0, 0, 2.5, 0, 0, 0]}, ci.InputError, r"joint 3 .*outside its limits"),
        ({"q0": [0, 0, 0]}, ci.InputError, r"shape \(6,\)"),
        ({"start": np.zeros((3, 6))}, ci.InputError, r"\(4, 6\)"),
        ({"solver": "magic"}, ci.SolverError, "valid: .*ipopt"),
        ({"formulation": "fast"}, ci.InputError, "formulation.*reach"),
    ],
)
def test_bad_plan_arguments(irb, kwargs, exc, match):
    args = {"duration": 2.0, **kwargs}
    with pytest.raises(exc, match=match):
        ci.plan(irb, ci.paper_target(), **args)


def test_too_short_duration_names_binding_limits(irb):
    """Feasible in principle, not in 0.1 s: a bounded-time failure that names the limits."""
    with pytest.raises(ci.PlanningError) as e:
        ci.plan(irb, ci.paper_target(), 0.1)
    msg = str(e.value)
    assert "longer duration" in msg
    assert e.value.result is not None and not e.value.result.success
    assert re.search(r"binding limits: joint \d+ \(joint\d\) (torque|velocity)", msg), msg
    # a duration is named exactly when one was planned and checked: then it is suggested
    res = e.value.result
    named = re.findall(r"(\d+(?:\.\d+)?) s works", msg)
    if res.suggested_duration is None:
        assert not named and "s or more" not in msg, msg
    else:
        assert named and float(named[0]) == pytest.approx(res.suggested_duration, rel=1e-2)


def test_unknown_solver_lists_valid():
    assert {"ipopt", "ipopt-lbfgs", "sqp-gn", "slsqp"} <= set(ci.list_solvers())


def test_gauss_newton_sqp_solves_the_paper_problem(irb, capfd):
    """sqp-gn reaches the paper's loss on Table IV (knots only) and prints nothing."""
    res = ci.plan(irb, ci.paper_target(), 2.0, solver="sqp-gn", formulation="paper",
                  constraint_points=0, raise_on_failure=False)  # fmt: skip
    assert res.loss <= 6.27e-12 and res.iterations <= 60
    assert capfd.readouterr().out == ""


def test_gauss_newton_sqp_plans_table4(irb, pin_irb):
    res = ci.plan(irb, ci.paper_target(), 2.0, solver="sqp-gn")
    assert res.success
    assert_within_limits_pinocchio(res, pin_irb, irb)


def test_symbolic_graphs_are_casadi_functions(irb):
    assert isinstance(irb.symbolic["fk"], ca.Function)


def test_optional_acceleration_limit_is_enforced_densely(irb, table4):
    """An acceleration limit below the unconstrained plan's peak is met on the dense grid."""
    import dataclasses

    t = table4.trajectory.dense_times()
    peak = np.abs(table4.trajectory.acceleration(t)).max()
    a_max = 0.98 * peak
    robot = dataclasses.replace(
        irb, limits=dataclasses.replace(irb.limits, a_max=np.full(6, a_max))
    )
    res = ci.plan(robot, ci.paper_target(), 2.0)
    assert res.success
    assert np.abs(res.trajectory.acceleration(t)).max() <= a_max * (1 + 1e-6)


# ---- the fast core: auto solver, nearest turn, no-raise contract, fast failure ----------------
def test_nearest_turn_on_a_ur5_wrist_with_an_equivalent_angle():
    """The UR5 wrist joints span ±2π: a target reachable with a small motion is planned to the
    nearer turn, not 360° away, even when the target's IK branch is given a full turn off."""
    ur5 = ci.load_robot(UR5, base="base_link", tip="tool0")
    q0 = np.array([0.3, -1.2, 1.4, -1.0, -1.5, 2.9])
    q_goal = q0 + np.array([0.1, 0.05, -0.05, 0.1, 0.05, 0.2])
    q_goal[5] -= 2 * np.pi  # the same pose, one turn off: within [-2π, 2π]
    target = ci.Target.from_pose(ur5.fk(q_goal))
    res = ci.plan(ur5, target, 2.0, q0=q0)
    assert res.success
    travel = res.trajectory.state(2.0)[0] - q0
    assert np.all(np.abs(travel) < 0.5), travel  # no joint went the long way round
    np.testing.assert_allclose(ur5.fk(res.trajectory.state(2.0)[0]), ur5.fk(q_goal), atol=1e-8)


def test_no_raise_covers_a_target_out_of_reach_and_one_without_initial_guess(irb):
    far = ci.Target(position=[2.0, 0.0, 0.5])
    res = ci.plan(irb, far, 2.0, raise_on_failure=False)
    assert not res.success and res.status == "unreachable" and "too far" in res.message
    with pytest.raises(ci.PlanningError, match="out of reach"):
        ci.plan(irb, far, 2.0)
    # inside the reach sphere, but not within these joint limits: no attempt can start or
    # reach it; the answer is still a result, never an exception
    tight = ci.Robot(irb.name, irb.joints, irb.links,
                     ci.Limits(q_min=irb.q_min * 0 - 0.01, q_max=irb.q_max * 0 + 0.01,
                               v_max=irb.v_max, tau_max=irb.tau_max, names=irb.joint_names),
                     irb.gravity, irb.base, irb.tool)  # fmt: skip
    res = ci.plan(tight, ci.paper_target(), 2.0, raise_on_failure=False)
    assert not res.success and res.status and res.message
    with pytest.raises(ci.PlanningError):
        ci.plan(tight, ci.paper_target(), 2.0)


def test_too_short_a_duration_answers_with_a_duration_that_works(irb):
    """Table IV in 0.9 s (below its minimum time, ~0.96 s) breaks the torque limits; the
    failure names a duration the planner itself planned and checked, tight on the default
    grid: 15 % shorter plans only on the finer one."""
    res = ci.plan(irb, ci.paper_target(), 0.9, raise_on_failure=False)
    # not "infeasible": the SQP's stall proves nothing
    assert not res.success and res.status in ("target_not_reached", "limits_violated")
    T_ok = res.suggested_duration
    assert T_ok is not None and 0.96 < T_ok < 2.0
    assert f"{T_ok:.3g} s works" in res.message
    ok = ci.plan(irb, ci.paper_target(), T_ok)
    assert ok.success and ok.controls.shape == (6, 6)
    short = ci.plan(irb, ci.paper_target(), T_ok / 1.15, raise_on_failure=False)
    assert not short.success or short.controls.shape == (24, 6)


def test_a_tight_duration_plans_on_the_finer_grid_from_rest(irb):
    """Table IV in 1 s (its minimum time ~0.96 s is on 24 intervals): every attempt on the
    default 6 fails, the finer grid plans; the plan holds every limit on a 5 kHz grid of its
    own (positions, velocities, torques by the robot's inverse dynamics) and meets the goal."""
    res = ci.plan(irb, ci.paper_target(), 1.0)
    assert res.success and res.controls.shape == (24, 6) and "24 intervals" in res.winner
    traj = res.trajectory
    t = np.linspace(0.0, 1.0, 5001)
    q, qd = traj.position(t), traj.velocity(t)
    tau = traj.torques(t)
    assert np.all(q >= irb.q_min - 1e-9) and np.all(q <= irb.q_max + 1e-9)
    assert np.all(np.abs(qd) <= irb.v_max * (1 + 1e-6))
    assert np.all(np.abs(tau) <= irb.tau_max * (1 + 1e-6))
    assert np.abs(tau / irb.tau_max).max() > 0.9  # tight indeed: a torque limit binds
    tg = ci.paper_target()
    F = irb.fk(q[-1])
    np.testing.assert_allclose(F[:3, 3], tg.position, atol=1e-6)
    np.testing.assert_allclose(F[:3, :3], tg.orientation, atol=1e-6)
    np.testing.assert_allclose(irb.twist(q[-1], qd[-1]),
                               np.r_[tg.linear_velocity, tg.angular_velocity], atol=1e-6)


def test_auto_is_deterministic_across_processes_and_call_history(irb):
    """The same call gives the same controls (1e-9) in a fresh process that planned other
    targets first."""
    import subprocess
    import sys
    import textwrap

    code = textwrap.dedent("""
        import json, numpy as np, casadi_interp as ci
        irb = ci.load_robot("irb120")
        ci.plan(irb, ci.Target.from_pose(irb.fk(np.full(6, 0.3))), 1.5)  # something else first
        print(json.dumps(ci.plan(irb, ci.paper_target(), 2.0).controls.tolist()))
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=300).stdout  # fmt: skip
    other = np.array(__import__("json").loads(out.strip().splitlines()[-1]))
    here = ci.plan(irb, ci.paper_target(), 2.0).controls
    np.testing.assert_allclose(here, other, rtol=0, atol=1e-9)


def test_effort_best_keeps_the_lowest_objective_that_passes(irb):
    fast = ci.plan(irb, ci.paper_target(), 2.0)
    best = ci.plan(irb, ci.paper_target(), 2.0, effort="best")
    assert best.success and fast.success
    assert len(best.attempts) >= len(fast.attempts)
    jerk = ci.Problem(irb, ci.ProblemSpec()).objective_fn
    p = ci.Problem(irb, ci.ProblemSpec()).parameters(np.zeros((4, 6)), ci.paper_target(), 2.0)
    assert float(jerk(best.controls.ravel(), p)) <= float(jerk(fast.controls.ravel(), p)) + 1e-9
    with pytest.raises(ci.InputError, match="effort"):
        ci.plan(irb, ci.paper_target(), 2.0, effort="hard")


def test_a_start_at_a_joint_limit_plans():
    """A prismatic lift resting at its lower limit (q = 0 = q_min): the margin that tightens the
    limits at the constraint points never forbids the start's own value, so the early points
    (24 intervals: the first at 12 ms) are feasible; checked on the dense grid by the plan."""
    robot = ci.load_robot(str(Path(__file__).parent / "data" / "gantry3.urdf"))
    assert robot.q_min[0] == 0.0 and robot.home[0] == 0.0
    target = ci.JointTarget(q=[0.3, 0.8, -1.0])
    fixed = ci.plan(robot, target, 1.2, intervals=24, raise_on_failure=False)
    assert fixed.success, fixed.message
    assert fixed.trajectory.position(np.linspace(0, 1.2, 1201))[:, 0].min() >= -1e-12
    fast = ci.plan(robot, target, "min", max_duration=3.0)
    # the lift's 0.3 m at 0.5 m/s takes 0.6 s at least; the elbow's 1 rad at 2 rad/s 0.5 s
    assert 0.6 < fast.problem["duration"] < 0.8


def test_autos_ipopt_fallbacks_and_named_engines_have_a_budget_with_effort_fast(irb120):
    """With effort "fast" auto's Ipopt fallbacks carry FALLBACK_BUDGET (the CPU cap per solve,
    no further guess after it) and a named engine's attempts its ENGINE_BUDGET (the cap per
    solve; every guess): a failing solve no longer spends 20 s a guess. effort="best" keeps
    the engine's own cap; the dense SQP has none."""
    fast = ci.Planner(irb120).attempts()
    assert {a.budget for a in fast if a.solver == "ipopt"} == {FALLBACK_BUDGET}
    assert {a.budget for a in fast if a.solver != "ipopt"} == {None}
    assert {a.budget for a in ci.Planner(irb120, effort="best").attempts()} == {None}
    assert {a.spend_once for a in fast if a.solver == "ipopt"} == {True}
    for name, b in ENGINE_BUDGET.items():
        named = ci.Planner(irb120, solver=name).attempts()
        assert {a.budget for a in named} == {b} and {a.spend_once for a in named} == {False}
        assert {a.budget for a in ci.Planner(irb120, solver=name, effort="best").attempts()
                } == {None}  # fmt: skip
    assert {a.budget for a in ci.Planner(irb120, solver="sqp").attempts()} == {None}


def test_a_failure_the_budget_cut_says_so_and_how_to_lift_it(irb120, monkeypatch):
    """A named engine's budget spent (here 0 s: sqpmethod stops before its first QP): the
    plan fails, its attempts say the budget stopped them, the message says how to lift it,
    and, since the dense SQP plans this very duration, that the duration is feasible (no
    longer one suggested, not an InfeasibleError)."""
    monkeypatch.setitem(ENGINE_BUDGET, "sqp-gn", 0.0)
    res = ci.Planner(irb120, solver="sqp-gn").plan(ci.paper_target(), 2.0,
                                                    raise_on_failure=False)  # fmt: skip
    assert not res.success
    assert any(r.status == CPU_BUDGET_STATUS for r in res.attempts)
    assert 'CPU budget of effort="fast" cut reach/paper-seeded' in res.message
    assert 'effort="best"' in res.message
    assert "This duration is feasible: the dense SQP plans it" in res.message
    assert res.suggested_duration is None
    with pytest.raises(ci.PlanningError, match="CPU budget") as err:
        ci.Planner(irb120, solver="sqp-gn").plan(ci.paper_target(), 2.0)
    assert not isinstance(err.value, ci.InfeasibleError)


def test_prepare_builds_what_the_sqp_attempts_build_on_first_use(irb120):
    """Planner.prepare (a batch worker's warm-up): stage 1's and the denser re-solve's
    back-ends exist afterwards (a later build is a cache hit: 0 s). A structure no other test
    uses (7 intervals), so that the first prepare really builds."""
    pl = ci.Planner(irb120, intervals=7)
    pl.prepare()
    dense = next(a for a in pl.attempts() if a.name == "reach/dense")
    assert pl._build(dense.spec, "sqp").build_time == 0.0
    assert pl._build(stage1_spec(pl.spec), "sqp").build_time == 0.0
    assert pl.prepare() < 0.05  # nothing left to build


def test_an_unknown_plan_option_is_an_input_error_naming_the_valid_ones(irb, monkeypatch):
    def no_build(*a, **k):  # refused before any problem is built
        raise AssertionError("built a planner for a call with a misspelt option")

    monkeypatch.setattr(ci.Planner, "__init__", no_build)
    with pytest.raises(ci.InputError, match=r"plan: unknown option\(s\) \['obstacle'\];"
                       r" valid: \[.*'obstacles'.*'via'\]"):
        ci.plan(irb, ci.paper_target(), 2.0, obstacle=[])


def test_replan_mid_motion_on_a_finer_grid():
    """A UR5 re-plan from a plan's state at 0.9 s (q̈, q⃛ ≠ 0) to the next target: on the
    default 6 intervals no plan meets a_max below ~1.43 s (the first intervals cannot unwind the
    start's acceleration), duration="min" finds 1.17 s on 24. At 1.2-1.4 s the planner plans on
    the finer grid, and the plan holds on 5000 points and reaches the goal; where the default
    grid plans (1.5 s), the plan is the one on it."""
    r = ci.load_robot("ur5")
    tg = [t for t, _, _ in witnessed_targets(r, 2, seed=11, start=r.home)]
    mid = ci.plan(r, tg[0], 2.0).trajectory.state(0.9)
    target = tg[1]
    for T in (1.2, 1.4):
        res = ci.plan(r, target, T, start=mid, raise_on_failure=False)
        assert res.success, (T, res.status, res.message)
        assert res.controls.shape == (24, r.dof) and res.problem["intervals"] == 24
        assert res.winner.endswith("(24 intervals)")
        tr = res.trajectory
        t = np.linspace(0.0, T, 5000)
        S = tr.sample(t)
        assert np.all(S[:, 0] <= r.q_max) and np.all(S[:, 0] >= r.q_min)
        for k, cap in ((1, r.v_max), (2, r.limits.a_max), (3, r.limits.j_max)):
            assert np.all(np.abs(S[:, k]) <= cap * (1 + 1e-6))
        assert np.all(np.abs(tr.torques(t)) <= r.tau_max * (1 + 1e-6))
        np.testing.assert_allclose(tr.state(0.0), mid, atol=1e-12)
        end = tr.state(T)
        F = r.fk(end[0])
        assert np.linalg.norm(F[:3, 3] - target.position) < 1e-5
        R = F[:3, :3].T @ target.orientation
        assert np.arccos(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)) < 1e-5
        tw = np.r_[target.linear_velocity, target.angular_velocity]
        assert np.linalg.norm(r.twist(end[0], end[1]) - tw) < 1e-5
    res = ci.plan(r, target, 1.5, start=mid)
    assert res.controls.shape == (6, r.dof) and "intervals)" not in res.winner
