"""target: the reach sphere against sampled FK, the out-of-reach reason."""

from __future__ import annotations

import numpy as np

import casadi_interp as ci
from casadi_interp.task.target import reach_radius, unreachable_reason


def test_reach_sphere_contains_every_sampled_flange_position(irb120):
    centre, r = reach_radius(irb120)
    rng = np.random.default_rng(2)
    Q = rng.uniform(irb120.q_min, irb120.q_max, (300, irb120.dof))
    dist = np.array([np.linalg.norm(irb120.fk(q)[:3, 3] - centre) for q in Q])
    assert dist.max() <= r
    assert dist.max() > 0.8 * r  # and it is not a uselessly loose bound


def test_unreachable_reason_says_how_far(irb120):
    centre, r = reach_radius(irb120)
    far = ci.Target(position=centre + [r + 0.25, 0.0, 0.0])
    msg = unreachable_reason(irb120, far)
    assert "out of reach" in msg and f"{r:.4f} m" in msg and "(0.2500 m too far)" in msg
    assert unreachable_reason(irb120, ci.paper_target()) == ""
    assert unreachable_reason(irb120, ci.JointTarget(q=np.zeros(6))) == ""


def test_waypoint_frees_the_velocities_not_given():
    """A via Target's velocities default to free (passed through); given ones are kept; a final
    Target keeps its zero defaults; the choice survives to_dict/from_dict."""
    p = [0.3, 0.1, 0.4]
    final = ci.Target(position=p)
    assert np.array_equal(final.linear_velocity, np.zeros(3)) and final.angular_velocity is None
    via = ci.Waypoint(0.8, final).target
    assert via.linear_velocity is None and via.angular_velocity is None
    assert np.array_equal(final.linear_velocity, np.zeros(3))  # the original is untouched
    stop = ci.Waypoint(0.8, ci.Target(position=p, linear_velocity=(0, 0, 0))).target
    assert np.array_equal(stop.linear_velocity, np.zeros(3))
    full = ci.Waypoint(0.8, ci.Target(p, rpy=(3.0, 0, 0), angular_velocity=(0, 0, 0.1))).target
    assert full.linear_velocity is None and np.array_equal(full.angular_velocity, [0, 0, 0.1])
    axis = ci.Waypoint(0.8, ci.Target(p, axis=(0, 0, -1))).target
    assert axis.linear_velocity is None and axis.angular_velocity is None
    back = ci.Waypoint.from_dict(ci.Waypoint(0.8, final).to_dict()).target
    assert back.linear_velocity is None
    kept = ci.Waypoint.from_dict(ci.Waypoint(0.8, ci.Target(p, linear_velocity=(0.1, 0, 0)))
                                 .to_dict()).target  # fmt: skip
    assert np.array_equal(kept.linear_velocity, [0.1, 0, 0])


def test_position_via_point_is_passed_through():
    """IRB-120, home → Table IV with a position via-point at t = 1 s: the via position is met
    (numpy DH oracle FK) and the flange moves through it (|v| well above 0); asking for
    linear_velocity = 0 there stops the flange point instead."""
    from .oracles import numpy_fk

    robot = ci.load_robot("irb120")
    target = ci.paper_target()
    pv = 0.5 * (robot.fk(robot.home)[:3, 3] + target.position) + [0.0, 0.0, 0.05]
    speeds = []
    for via in (ci.Target(position=pv), ci.Target(position=pv, linear_velocity=(0, 0, 0))):
        res = ci.plan(robot, target, 2.0, via=[ci.Waypoint(1.0, via)])
        q = res.trajectory.position(np.array([1.0]))[0]
        qd = res.trajectory.velocity(np.array([1.0]))[0]
        assert np.abs(numpy_fk(q)[:3, 3] - pv).max() < 1e-8
        h = 1e-6  # the flange's linear velocity by a central difference of the oracle FK
        speeds.append(np.linalg.norm(numpy_fk(q + h * qd)[:3, 3] - numpy_fk(q - h * qd)[:3, 3])
                      / (2 * h))  # fmt: skip
    assert speeds[0] > 0.1  # passed through [m/s]
    assert speeds[1] < 1e-6  # stopped where asked
