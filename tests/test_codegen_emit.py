"""codegen.emit: generate() writes the sampler and robot functions of any plan (a task plan's
sampler equals Trajectory.sample), refuses a spliced plan or a planner for a task before
touching the output folder."""

from __future__ import annotations

import subprocess
import types
from pathlib import Path

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.codegen.emit import generate
from casadi_interp.problem_file.load import load_problem

from .test_codegen import DRIVER  # the same C driver of the sampler


def test_generate_refuses_a_spliced_plan_and_writes_nothing(tmp_path):
    rng = np.random.default_rng(7)
    a = ci.Trajectory(2.0, rng.normal(size=(2, 3)), rng.normal(size=(3, 3)))
    s = a.splice(1.0, ci.Trajectory(1.0, a.state(1.0), rng.normal(size=(2, 3))))
    out = tmp_path / "gen"
    with pytest.raises(ci.CodegenError, match="spliced"):
        generate(types.SimpleNamespace(trajectory=s), out)
    assert not out.exists()


ROOT = Path(__file__).resolve().parent.parent
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]


def _task_plan(kind: str):
    robot = ci.load_robot("irb120")
    if kind == "position":
        return ci.plan(robot, ci.Target(position=ci.paper_target().position), 2.0,
                       q0=np.zeros(6))  # fmt: skip
    if kind == "smooth":
        q = np.array([0.5, 0.3, -0.2, 0.4, 0.6, 0.2])  # Table IV's twist is not smooth-stoppable
        return ci.plan(robot, ci.Target.from_pose(robot.fk(q)), 2.0, q0=np.zeros(6),
                       end="smooth")  # fmt: skip
    prob = load_problem(ROOT / "examples" / "irb120_via.toml")
    return ci.plan(prob.robot, prob.target, prob.duration, **dict(prob.plan_kwargs))


@pytest.mark.parametrize("kind", ["position", "via", "smooth"])
def test_any_plan_generates_a_sampler_equal_to_python(kind, tmp_path):
    """A position-only, a via-point (examples/irb120_via.toml) and an end="smooth" plan: generate
    writes the sampler, the robot functions and the task's own NLP functions (the one NLP),
    `make` builds them all, and the C samples equal Trajectory.sample to 1e-9."""
    res = _task_plan(kind)
    assert res.success
    gen = tmp_path / "gen"
    names = {p.name for p in generate(res, gen)}
    assert {"casadi_interp_traj.c", "casadi_interp_robot.c", "Makefile", "plan.json"} <= names
    assert "casadi_interp_nlp.c" in names
    subprocess.run(["make", "-s", "-C", str(gen)], check=True, capture_output=True)
    (tmp_path / "driver.c").write_text(DRIVER)
    subprocess.run(["gcc", *STRICT, f"-I{gen}", "driver.c", str(gen / "casadi_interp_traj.c"),
                    "-o", "driver", "-lm"], cwd=tmp_path, check=True)  # fmt: skip
    traj = res.trajectory
    times = np.r_[0.0, traj.knot_times, traj.duration,
                  np.random.default_rng(1).uniform(0, traj.duration, 300)]  # fmt: skip
    feed = "".join(f"{float(t)!r}\n" for t in times)
    out = subprocess.run([str(tmp_path / "driver")], input=feed, capture_output=True, text=True,
                         check=True).stdout  # fmt: skip
    rows = [line.split() for line in out.strip().splitlines()]
    assert all(r[0] == "0" for r in rows)
    got = np.array([[float(v) for v in r[1:]] for r in rows]).reshape(len(times), traj.order + 1,
                                                                      -1)  # fmt: skip
    np.testing.assert_allclose(got, traj.sample(times), rtol=1e-9, atol=1e-9)


def test_planner_of_a_task_plan_is_written(tmp_path):
    """planner=True on a plan with two via-points (examples/irb120_via.toml): its C planner,
    ci_plan_p on the NLP's parameter vector (its layout in the header), no ci_target entry."""
    res = _task_plan("via")
    names = {p.name for p in generate(res, tmp_path / "gen", planner=True)}
    assert {"casadi_interp_plan.c", "casadi_interp_plan_fns.c"} <= names
    header = (tmp_path / "gen" / "casadi_interp_plan.h").read_text()
    assert "#define CI_PLAN_CLASSIC 0 " in header and "#define CI_PLAN_GOALS 3 " in header
    assert "int ci_plan_p(const double *p" in header


def test_planner_refusals_write_nothing(tmp_path):
    """planner=True: a task plan loaded from a file (its task kept as text) and a plan of
    another objective are refused (CodegenError saying why) before the folder is made."""
    res = _task_plan("position")
    res.save(tmp_path / "plan.json")
    loaded = ci.load_result(tmp_path / "plan.json")
    out = tmp_path / "gen"
    with pytest.raises(ci.CodegenError, match="loaded from a file"):
        generate(loaded, out, planner=True)
    torque = ci.plan(ci.load_robot("irb120"), ci.paper_target(), 2.0, q0=np.zeros(6),
                     smoothness="torque", intervals=6)  # fmt: skip
    with pytest.raises(ci.CodegenError, match="smoothness 'torque'"):
        generate(torque, out, planner=True)
    assert not out.exists()


def test_cli_codegen_of_a_via_problem(tmp_path, capsys):
    """`casadi-interp codegen examples/irb120_via.toml --out DIR --planner` writes the plan's C,
    its task's C planner included."""
    from casadi_interp.cli import main

    out = tmp_path / "via"
    assert main(["codegen", str(ROOT / "examples" / "irb120_via.toml"), "--out", str(out),
                 "--planner"]) == 0  # fmt: skip
    assert (out / "casadi_interp_traj.c").exists() and (out / "plan.json").exists()
    assert "int ci_plan_p(" in (out / "casadi_interp_plan.h").read_text()
    assert "wrote C sources" in capsys.readouterr().out
