"""Generated C against the in-memory CasADi functions and planner: the compiled planner, its cache,
the embeddable sampler, the robot's functions, and the codegen/ example."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp import codegen
from casadi_interp.compiled import cache as disk_cache

ROOT = Path(__file__).resolve().parents[1]
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-O2"]
pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


def reachable_target(robot: ci.Robot, seed: int) -> ci.Target:
    """FK of a random in-limit q, with the twist J(q) q̇ of a small random q̇."""
    rng = np.random.default_rng(seed)
    mid, half = (robot.q_max + robot.q_min) / 2, (robot.q_max - robot.q_min) / 2
    q = mid + 0.5 * half * rng.uniform(-1, 1, robot.dof)
    qd = rng.uniform(-0.2, 0.2, robot.dof)
    T, tw = robot.fk(q), robot.twist(q, qd)
    return ci.Target(position=T[:3, 3], orientation=T[:3, :3], linear_velocity=tw[:3],
                     angular_velocity=tw[3:])  # fmt: skip


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A private compile cache for this module (never ~/.cache)."""
    path = tmp_path_factory.mktemp("codegen-cache")
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(disk_cache.CACHE_ENV, str(path))
        yield path


@pytest.fixture(scope="module")
def planners(irb120, cache):
    """Ipopt in memory and on the compiled NLP (casadi.nlpsol reads the library)."""
    kw = {"solver": "ipopt", "history": True}
    return ci.Planner(irb120, **kw), ci.Planner(irb120, codegen=True, **kw)


@pytest.fixture(scope="module")
def sqp_planners(irb120, cache):
    """The default ("auto": the dense SQP first) in memory and with its functions compiled."""
    return ci.Planner(irb120), ci.Planner(irb120, codegen=True)


@pytest.fixture(scope="module")
def targets(irb120):
    return {"table4": ci.paper_target(), "random-3": reachable_target(irb120, 3),
            "random-11": reachable_target(irb120, 11)}  # fmt: skip


@pytest.fixture(scope="module")
def results(planners, targets):
    """(in-memory, compiled) results per target, T = 2 s."""
    memory, compiled = planners
    return {name: (memory.plan(t, 2.0, raise_on_failure=False),
                   compiled.plan(t, 2.0, raise_on_failure=False))
            for name, t in targets.items()}  # fmt: skip


@pytest.fixture(scope="module")
def generated(results, tmp_path_factory):
    """generate() of the compiled Table IV plan: (result, folder)."""
    res = results["table4"][1]
    out = tmp_path_factory.mktemp("gen")
    codegen.generate(res, out)
    return res, out


def run(cmd, **kw):
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, **kw)
    assert r.returncode == 0, f"{cmd} failed:\n{r.stdout}\n{r.stderr}"
    return r.stdout


# ---- the lifted NLP functions (no compiler) --------------------------------------------------
# ---- the compiled planner -------------------------------------------------------------------
@pytest.mark.parametrize("name", ["table4", "random-3", "random-11"])
def test_compiled_planner_matches_in_memory(results, name):
    """Same status, attempts and controls (1e-9) as the in-memory planner; loss history kept."""
    mem, comp = results[name]
    assert comp.status == mem.status
    assert [a.name for a in comp.attempts] == [a.name for a in mem.attempts]
    np.testing.assert_allclose(comp.controls, mem.controls, rtol=0, atol=1e-9)
    hist = np.asarray(comp.loss_history)  # the iteration callback runs on the compiled loss
    assert hist.size > 0 and np.all(np.isfinite(hist))
    np.testing.assert_allclose(hist[-1], mem.loss_history[-1], rtol=1e-6, atol=1e-12)
    if name == "table4":
        assert comp.success


@pytest.mark.parametrize("name", ["table4", "random-3", "random-11"])
def test_compiled_sqp_matches_in_memory(sqp_planners, targets, name):
    """The default planner with codegen=True: the C planner first (solver "c"); where it plans,
    it is the answer, else the same Python attempts (on the compiled SQP functions) follow;
    the same status and controls (C = Python SQP to 1e-8 of the controls' size)."""
    mem, comp = (p.plan(targets[name], 2.0, raise_on_failure=False) for p in sqp_planners)
    assert comp.status == mem.status and comp.success == mem.success
    first = comp.attempts[0]
    assert first.solver == "c"
    if first.success:
        assert [a.name for a in comp.attempts] == [first.name]
        assert mem.winner == "reach/paper-seeded"
    else:
        assert [a.name for a in comp.attempts[1:]] == [a.name for a in mem.attempts]
    np.testing.assert_allclose(comp.controls, mem.controls, rtol=0,
                               atol=1e-8 * (1 + np.abs(mem.controls).max()))  # fmt: skip
    assert sqp_planners[1].backend.library is not None  # it really ran on the library
    assert sqp_planners[1].backend.library.exists()


def test_compiled_library_equals_in_memory_functions(planners):
    """The cached .so's jac_g and hess_l equal the in-memory SX derivatives (1e-12)."""
    backend, problem = planners[1].backend, planners[1].problem
    ref = ca.nlpsol("ref", "ipopt", problem.nlp, {"expand": True})
    rng = np.random.default_rng(8)
    x, p = rng.normal(size=problem.n_x), problem.parameters(np.zeros((4, 6)), ci.paper_target(), 2)
    lam = (rng.normal(), rng.normal(size=problem.lbg.size))
    for name, a in (("nlp_jac_g", (x, p)), ("nlp_hess_l", (x, p, *lam))):
        got = ca.external(name, str(backend.library)).call(list(a))[-1]
        want = ref.get_function(name).call(list(a))[-1]
        w = np.asarray(ca.densify(want))
        np.testing.assert_allclose(np.asarray(ca.densify(got)), w, rtol=1e-12, atol=1e-12)


def test_second_process_reuses_the_cache(cache, results, tmp_path):
    """A new process plans Table IV from the cache: the compiler only answers --version.

    A first process fills the cache (this process's planners may come from the in-process
    build cache of an earlier test module, compiled into that module's cache folder), then a
    second one must find every library there."""
    log = tmp_path / "cc.log"
    wrapper = tmp_path / "cc"
    wrapper.write_text(f'#!/bin/sh\necho "$@" >> {log}\nexec {shutil.which("gcc")} "$@"\n')
    wrapper.chmod(0o755)
    script = textwrap.dedent("""
        import json, casadi_interp as ci
        from casadi_interp.compiled import cache as disk_cache
        planner = ci.Planner(ci.load_robot("irb120"), codegen=True, solver="ipopt")
        res = planner.plan(ci.paper_target(), 2.0)
        print(json.dumps({"controls": res.controls.tolist(), "stats": disk_cache.stats}))
    """)
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = {**os.environ, "CC": str(wrapper), disk_cache.CACHE_ENV: str(cache), "PYTHONPATH": path}
    run([sys.executable, "-c", script], env=env)
    log.write_text("")
    out = json.loads(run([sys.executable, "-c", script], env=env).strip().splitlines()[-1])
    assert out["stats"]["compiles"] == 0 and out["stats"]["hits"] >= 2
    assert all(line.strip() == "--version" for line in log.read_text().splitlines())
    np.testing.assert_allclose(out["controls"], results["table4"][0].controls, atol=1e-9)


def test_solver_without_compiled_form_is_rejected(irb120):
    with pytest.raises(ci.CodegenError, match="slsqp"):
        ci.Planner(irb120, solver="slsqp", codegen=True)
    with pytest.raises(ci.CodegenError, match="slsqp"):
        ci.plan(irb120, ci.paper_target(), 2.0, solver="slsqp", codegen=True)


# ---- the embeddable sampler -----------------------------------------------------------------
DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "casadi_interp_traj.h"
int main(void) {
    char line[128];
    double out[(CI_ORDER + 1) * CI_DOF];
    while (fgets(line, sizeof line, stdin)) {
        int i, rc = ci_traj_sample(ci_traj_controls, ci_traj_start, strtod(line, NULL), out);
        printf("%d", rc);
        for (i = 0; rc == 0 && i < (CI_ORDER + 1) * CI_DOF; ++i) printf(" %.17g", out[i]);
        printf("\n");
    }
    return 0;
}
"""


@pytest.fixture(scope="module")
def sampler(generated, tmp_path_factory):
    """The sampler and a driver (times on stdin, rc and values on stdout), strict flags."""
    _, gen = generated
    build = tmp_path_factory.mktemp("sampler")
    (build / "driver.c").write_text(DRIVER)
    exe = build / "driver"
    run(["gcc", *STRICT, f"-I{gen}", str(build / "driver.c"), str(gen / "casadi_interp_traj.c"),
         "-o", str(exe), "-lm"])  # fmt: skip

    def sample(times):
        out = run([str(exe)], input="".join(f"{float(t)!r}\n" for t in times))
        return [line.split() for line in out.strip().splitlines()]

    return sample


def test_sampler_equals_trajectory_sample(generated, sampler):
    """C == Trajectory.sample (1e-12) at 0, T, the knots, just beside them, random times and
    times outside [0, T] (clamped)."""
    res, _ = generated
    traj = res.trajectory
    T, knots = traj.duration, traj.knot_times
    rng = np.random.default_rng(0)
    special = [0.0, T, -1e-300, -1.0, T + 1e-9, 2 * T, *knots, *np.nextafter(knots, -np.inf),
               *np.nextafter(knots, np.inf)]  # fmt: skip
    times = np.r_[special, rng.uniform(-0.1 * T, 1.1 * T, 1000 - len(special))]
    rows = sampler(times)
    assert len(rows) == 1000 and all(r[0] == "0" for r in rows)
    got = np.array([[float(v) for v in r[1:]] for r in rows]).reshape(1000, traj.order + 1, -1)
    want = traj.sample(np.clip(times, 0.0, T))
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)


def test_sampler_rejects_non_finite_time(sampler):
    assert [r[0] for r in sampler([float("nan"), float("inf"), float("-inf"), 1.0])] == [
        "1", "1", "1", "0"]  # fmt: skip


def test_generated_files_and_plan_json(generated):
    res, gen = generated
    names = {p.name for p in gen.iterdir()}
    assert {"casadi_interp_traj.h", "casadi_interp_traj.c", "casadi_interp_robot.h",
            "casadi_interp_robot.c", "casadi_interp_nlp.h", "casadi_interp_nlp.c", "Makefile",
            "plan.json"} <= names  # fmt: skip
    assert not [n for n in names if n.startswith(".")]  # no temporary files left
    header = (gen / "casadi_interp_traj.h").read_text()
    for macro in ("CI_DOF 6", "CI_ORDER 4", "CI_INTERVALS 6", "CI_DURATION 2.0"):
        assert f"#define {macro}" in header
    source = (gen / "casadi_interp_traj.c").read_text()
    assert "#include <math.h>" in source and source.count("#include <") == 1
    np.testing.assert_array_equal(ci.load_result(gen / "plan.json").controls, res.controls)


def test_generated_robot_library_equals_in_memory(generated, irb120):
    """FK, Jacobian and RNEA built by the generated Makefile equal robot.symbolic (1e-12)."""
    _, gen = generated
    run(["make", "-C", str(gen), "libcasadi_interp_robot.so", "casadi_interp_traj.o"])
    lib = str(gen / "libcasadi_interp_robot.so")
    rng = np.random.default_rng(5)
    for name in ("fk", "jacobian", "inverse_dynamics"):
        ext, ref = ca.external(name, lib), irb120.symbolic[name]
        for _ in range(5):
            args = [rng.uniform(-2, 2, ref.size1_in(i)) for i in range(ref.n_in())]
            for g, w in zip(ext.call(args), ref.call(args)):
                np.testing.assert_allclose(np.asarray(g), np.asarray(w), rtol=1e-12, atol=1e-12)


def test_unwritable_out_dir_is_a_codegen_error(generated, tmp_path):
    res, _ = generated
    (tmp_path / "file").write_text("")
    bad = tmp_path / "file" / "gen"
    with pytest.raises(ci.CodegenError, match=f"output directory '{bad}'"):
        codegen.generate(res, bad)


def test_readme_commands(tmp_path):
    """codegen/README.md: problem file -> casadi-interp codegen -> make -C codegen -> CSV."""
    from casadi_interp.cli import main

    gen, build = tmp_path / "gen", tmp_path / "build"
    assert main(["codegen", str(ROOT / "examples" / "irb120_table4.toml"), "--out", str(gen)]) == 0
    out = run(["make", "-s", "-C", str(ROOT / "codegen"), f"GEN={gen}", f"BUILD={build}", "N=4"])
    lines = out.strip().splitlines()
    assert lines[0].startswith("t,q1,") and len(lines) == 6
    csv = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    traj = ci.load_result(gen / "plan.json").trajectory
    want = traj.sample(csv[:, 0])[:, :3, :].reshape(5, -1)
    np.testing.assert_allclose(csv[:, 1:], want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(csv[[0, -1], 0], [0.0, traj.duration])
    csv2 = run([str(build / "example"), "2"]).strip().splitlines()
    assert len(csv2) == 4
