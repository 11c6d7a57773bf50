"""inputs: the start state and the duration, validated before any solve."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.errors import InputError
from casadi_interp.planning.inputs import check_joint_goal, duration_of, start_state


def test_start_state_from_q0_start_and_home(irb120):
    q0 = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -0.6])
    X0 = start_state(irb120, 3, q0, None)
    assert X0.shape == (3, 6)
    np.testing.assert_array_equal(X0[0], q0)
    assert not X0[1:].any()
    np.testing.assert_array_equal(start_state(irb120, 3, None, q0), X0)  # a q-only start
    full = np.vstack([q0, np.full(6, 0.1), np.zeros(6)])
    np.testing.assert_array_equal(start_state(irb120, 3, None, full), full)
    np.testing.assert_array_equal(start_state(irb120, 2, None, None)[0], irb120.home)


@pytest.mark.parametrize(
    "q0, start, match",
    [
        (np.zeros(6), np.zeros(6), "either q0 or start"),
        (None, np.zeros((2, 6)), r"expected shape \(order, dof\) = \(3, 6\)"),
        (None, np.r_[np.zeros(5), np.nan], r"start\[0\]\[5\] \(joint 'joint6'\) is nan"),
        (np.r_[10.0, np.zeros(5)], None, "start position of joint 1 .* outside its limits"),
        (None, np.vstack([np.zeros(6), np.r_[1e3, np.zeros(5)], np.zeros(6)]),
         "start velocity of joint 1 .* beyond v_max"),
    ],
)
def test_bad_start_states_name_what_is_wrong(irb120, q0, start, match):
    with pytest.raises(InputError, match=match):
        start_state(irb120, 3, q0, start)


def test_duration_of():
    assert duration_of("2.5") == 2.5
    for bad in (0, -1.0, float("inf"), float("nan")):
        with pytest.raises(InputError, match="must be a finite number > 0"):
            duration_of(bad)
    with pytest.raises(InputError, match="expected a number of seconds"):
        duration_of("soon")


def test_a_bool_is_not_a_duration():
    with pytest.raises(InputError, match="duration: expected a number of seconds, got True"):
        duration_of(True)


@pytest.mark.parametrize(
    "obstacles, match",
    [
        (ci.Sphere(center=(1, 1, 1), radius=0.1), r"got one Sphere: pass \[obstacle\]"),
        (5, "expected a sequence of Plane, Sphere, Box or Capsule, got int"),
        ([ci.Sphere(center=(1, 1, 1), radius=0.1), "box"], r"obstacles\[1\]: .* got str"),
    ],
)
def test_bad_obstacles_are_input_errors(irb120, obstacles, match):
    with pytest.raises(InputError, match=match):
        ci.plan(irb120, ci.paper_target(), 2.0, obstacles=obstacles)


def test_a_joint_goal_outside_the_limits_is_refused_at_once(irb120):
    q = np.zeros(6)
    q[1] = irb120.q_max[1] + 0.1
    with pytest.raises(ci.TargetError, match=r"target: JointTarget.q\[1\] \(joint 2, 'joint2'\)"
                       r" is 2.01986 rad, outside its limits \[-1.91986, 1.91986\]"):
        ci.plan(irb120, ci.JointTarget(q=q), 2.0, raise_on_failure=False)
    qd = np.zeros(6)
    qd[5] = -2 * irb120.v_max[5]
    with pytest.raises(ci.TargetError, match=r"JointTarget.qd\[5\] .* beyond v_max = 7.33038"):
        ci.plan(irb120, ci.JointTarget(q=np.zeros(6), qd=qd), 2.0)
    with pytest.raises(ci.TargetError, match=r"via\[0\]: JointTarget.q\[1\]"):
        ci.plan(irb120, ci.paper_target(), 2.0, via=[ci.Waypoint(1.0, q=q)])
    # at the limit is a goal like any other: accepted (the plan itself is another matter)
    check_joint_goal(irb120, ci.JointTarget(q=irb120.q_max.copy()), "target")


@pytest.mark.parametrize("via, match", [
    (ci.Waypoint(1.0, q=np.zeros(6)), r"got one Waypoint: pass \[waypoint\]"),
    (3.0, "expected a sequence of Waypoint, got float"),
])
def test_via_must_be_a_sequence_of_waypoints(irb120, via, match):
    with pytest.raises(InputError, match=match):
        ci.plan(irb120, ci.paper_target(), 2.0, via=via)
