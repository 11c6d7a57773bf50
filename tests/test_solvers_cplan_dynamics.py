"""solvers.cplan_dynamics: the C dense check's own Newton–Euler, emitted as straight-line C with
the robot's numbers folded in, compiled alone: Pinocchio's torques on random states; no dead
statements (it builds under -Wall -Wextra -Werror -pedantic)."""

from __future__ import annotations

import ctypes
import subprocess

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.solvers.cplan_dynamics import Writer, torques_source

from .oracles import UR5, PinIRB120, pin_dh, pin_q, pin_reduced, pin_v

STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fPIC", "-shared"]


def _compiled(robot, tmp_path):
    src = tmp_path / "torques.c"
    src.write_text("#include <math.h>\n" + torques_source(robot))
    subprocess.run(["gcc", *STRICT, str(src), "-o", str(tmp_path / "t.so"), "-lm"],
                   check=True, capture_output=True, text=True)  # fmt: skip
    lib = ctypes.CDLL(str(tmp_path / "t.so"))
    lib.ci_plan_torques.argtypes = [ctypes.c_void_p] * 4

    def tau(q, qd, qdd):
        q, qd, qdd = (np.ascontiguousarray(x, float) for x in (q, qd, qdd))
        out = np.zeros(robot.dof)
        lib.ci_plan_torques(q.ctypes.data, qd.ctypes.data, qdd.ctypes.data, out.ctypes.data)
        return out

    return tau


def test_the_writer_folds_constants_and_drops_zero_terms():
    """0·x and x + 0 vanish, 1·x is x, constants multiply out; one statement per real op."""
    W = Writer()
    assert W.mul(0.0, "x") == 0.0 and W.mul(1.0, "x") == "x" and W.mul(2.0, 3.0) == 6.0
    assert W.add(0.0, "x") == "x" and W.sum([0.0, 0.0]) == 0.0
    assert W.dot([1.0, 0.0, 0.0], ["a", "b", "c"]) == "a" and not W.lines
    W.mul(2.0, "x")
    assert W.lines == [f"    const double t1 = ({(2.0).hex()}) * x;"]


@pytest.mark.parametrize("name", ["irb120", "ur5 (URDF)", "prismatic DH chain"])
def test_the_emitted_newton_euler_is_pinocchios(name, tmp_path, make_dh_rows, make_transform,
                                                make_states):  # fmt: skip
    """Compiled alone under strict warnings, on 40 random states: Pinocchio's rnea to 1e-9
    (the IRB-120; the UR5 from its URDF with gravity in its base axes; a random 5-joint DH
    chain with two prismatic joints and a random base, tool and gravity)."""
    pin = pytest.importorskip("pinocchio")
    if name == "irb120":
        robot = ci.load_robot("irb120")
        ref = PinIRB120()
        want = ref.rnea
    elif name == "ur5 (URDF)":
        robot = ci.load_robot(str(UR5), base="base_link", tip="tool0")
        model = pin_reduced(UR5, robot)
        data = model.createData()
        pin.framesForwardKinematics(model, data, pin.neutral(model))
        model.gravity.linear = data.oMf[model.getFrameId("base_link")].rotation @ robot.gravity

        def want(q, qd, qdd):
            return pin.rnea(model, data, pin_q(model, robot, q), pin_v(model, robot, qd),
                            pin_v(model, robot, qdd))  # fmt: skip
    else:
        rows = make_dh_rows(53, n=5, prismatic=(0, 2))
        base, tool = make_transform(53), make_transform(54)
        gravity = np.random.default_rng(53).normal(size=3) * 5
        robot = ci.robot_from_dh("r", rows, "standard", gravity=gravity, base=base, tool=tool)
        model, _ = pin_dh(rows, "standard", base, tool, gravity)
        data = model.createData()

        def want(q, qd, qdd):
            return pin.rnea(model, data, q, qd, qdd)

    tau = _compiled(robot, tmp_path)
    for q, qd, qdd in make_states(robot, 40, 7):
        assert np.abs(tau(q, qd, qdd) - want(q, qd, qdd)).max() <= 1e-9
