"""solvers.native: the generated C planner in this process (Planner(codegen=True)): compiled once
per structure into a verified cache entry, loaded by ctypes; its controls equal the Python SQP's
under the same rule; without a C compiler it warns once and plans in Python; a tampered library
is rebuilt, not loaded."""

from __future__ import annotations

import json
import subprocess
import time
import warnings
from collections import OrderedDict
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp import codegen
from casadi_interp.codegen.cplan import reference_plan
from casadi_interp.compiled import cache as disk_cache
from casadi_interp.nlp.problem import Problem
from casadi_interp.nlp.spec import ProblemSpec
from casadi_interp.solvers import native
from casadi_interp.solvers.cplan_ctypes import CPlanner

from .test_solvers_cplan import PLAN_C, STRICT, random_target

T = 2.0
SMALL = ProblemSpec(3, 3, "reach", 1)  # compiles in a few seconds


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A fresh cache folder for this module's builds."""
    root = tmp_path_factory.mktemp("cache") / "ci"
    mp = pytest.MonkeyPatch()
    mp.setenv(disk_cache.CACHE_ENV, str(root))
    native.forget()
    yield root
    mp.undo()
    native.forget()


@pytest.fixture(scope="module")
def cplanner(irb120, cache):
    planner = native.compiled_planner(irb120, ProblemSpec())
    assert planner is not None
    return planner


def test_cache_entry_is_private_and_verified(cplanner, cache):
    """The cache folder is created owner-only (0o700); the entry's manifest names the library
    with its SHA-256 and the structure; the library loaded is that file."""
    assert cache.stat().st_mode & 0o777 == 0o700
    man = json.loads((cplanner.path.parent / "manifest.json").read_text())
    assert man["library"] == cplanner.path.name and man["solver"] == "c"
    assert man["files"][cplanner.path.name]["sha256"] == disk_cache.file_sha256(cplanner.path)
    assert man["spec"]["intervals"] == 6 and man["fingerprint"]
    assert native.compiled_planner(ci.load_robot("irb120"), ProblemSpec()) is cplanner


@pytest.mark.parametrize("seed", [80, 102, 115, 0, 1, 2, 3, 4, 5, 6])
def test_controls_equal_the_python_sqp(cplanner, irb120, seed):
    """On seeded random full-pose targets (the generator of tests/test_solvers_cplan; 80, 102 and
    115 once disagreed) the in-process C planner and the Python SQP under the same rule (stage 1,
    the steered reach SQP, the dense check) succeed or fail alike, with the same controls to
    1e-8."""
    py = ci.Planner(irb120, solver="sqp")
    target, X0 = random_target(irb120, seed), np.zeros((4, 6))
    code, U, info = cplanner.plan(target, X0, T)
    ok, Up = reference_plan(py, target, T, X0)
    assert (code == 0) == ok, (code, info)
    if ok:
        assert np.abs(U - Up).max() <= 1e-8 * (1 + np.abs(Up).max())


def test_table4_with_codegen_is_the_c_planner(cplanner, irb120, tmp_path):
    """Table IV with codegen=True: the first attempt is the C planner (solver "c"), it passes the
    independent dense check and is the result; its controls are a standalone build's (same
    sources, -O2) and the in-memory planner's to 1e-8."""
    target = ci.paper_target()
    res = ci.plan(irb120, target, T, q0=np.zeros(6), codegen=True)
    assert res.success and res.attempts[0].solver == "c" and res.attempts[0].success
    assert len(res.attempts) == 1 and res.dense_samples >= 2000
    assert max(res.errors.values()) <= 1e-8 and res.max_ratio["torque"] <= 1 + 1e-6
    for name in PLAN_C:  # the standalone planner from the cached sources
        (tmp_path / name).write_text((cplanner.path.parent / name).read_text())
    for name in ("casadi_interp_plan.h", "casadi_interp_plan_fns.h"):
        (tmp_path / name).write_text((cplanner.path.parent / name).read_text())
    subprocess.run(["gcc", *STRICT, "-fPIC", "-shared", *PLAN_C, "-o", "libplan.so", "-lm"],
                   cwd=tmp_path, check=True, capture_output=True)  # fmt: skip
    code, U, _ = CPlanner(tmp_path / "libplan.so", 6, 4, 6).plan(target, np.zeros((4, 6)), T)
    assert code == 0
    np.testing.assert_array_equal(res.controls, U)
    mem = ci.plan(irb120, target, T, q0=np.zeros(6))
    assert mem.attempts[0].solver == "sqp"
    assert np.abs(mem.controls - res.controls).max() <= 1e-8 * (1 + np.abs(U).max())


def test_what_the_c_planner_does_not_take_keeps_the_python_sqp(cplanner, irb120):
    """codegen=True with smoothness "torque" (not a quadratic objective: no C planner) or
    formulation "paper": no C attempt; every reach/jerk task is supported."""
    assert not native.supported(ProblemSpec(smoothness="torque"))
    assert not native.supported(ProblemSpec(formulation="paper"))
    assert not native.supported(ProblemSpec(3, 6, smoothness="acceleration"))
    res = ci.plan(irb120, ci.paper_target(), T, q0=np.zeros(6), codegen=True,
                  smoothness="torque", raise_on_failure=False)  # fmt: skip
    assert all(a.solver != "c" for a in res.attempts) and res.attempts


def test_tampered_library_is_rebuilt_not_loaded(irb120, cache):
    """A cached library whose bytes no longer match the manifest's SHA-256 is deleted and
    rebuilt (a new file), never loaded; the rebuilt one plans."""
    first = native.library(irb120, SMALL)
    data = bytearray(first.read_bytes())
    data[len(data) // 2] ^= 0xFF
    first.write_bytes(bytes(data))
    before = disk_cache.stats["compiles"]
    native.forget()
    planner = native.compiled_planner(irb120, SMALL)
    assert planner is not None and disk_cache.stats["compiles"] == before + 1
    assert planner.path != first and not first.exists()
    man = json.loads((planner.path.parent / "manifest.json").read_text())
    assert man["files"][planner.path.name]["sha256"] == disk_cache.file_sha256(planner.path)
    target = ci.Target.from_pose(irb120.fk(np.array([0.3, 0.2, -0.1, 0.2, 0.5, 0.1])))
    code, _, _ = planner.plan(target, np.zeros((3, 6)), T)
    assert code in (0, *range(2, 8))


def test_without_a_compiler_it_warns_once_and_plans_in_python(irb120, cache, monkeypatch):
    """No gcc/cc on PATH (and no $CC): one warning for the process, then plans in Python."""
    monkeypatch.setenv("PATH", "")
    monkeypatch.delenv("CC", raising=False)
    native.forget()
    target = ci.paper_target()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = ci.plan(irb120, target, T, q0=np.zeros(6), codegen=True, intervals=7)
        res2 = ci.plan(irb120, target, T, q0=np.zeros(6), codegen=True, intervals=7)
    said = [w for w in caught if "compiled C is not available" in str(w.message)]
    assert len(said) == 1, [str(w.message) for w in caught]
    assert "gcc" in str(said[0].message)
    for r in (res, res2):
        assert r.success and r.attempts[0].solver == "sqp"
    native.forget()


def test_generate_still_writes_the_planner(cplanner, irb120, tmp_path):
    """codegen.generate(planner=True) writes the same planner sources the cache compiled."""
    res = ci.plan(irb120, ci.paper_target(), T, q0=np.zeros(6), solver="sqp")
    codegen.generate(res, tmp_path, planner=True)
    for name in PLAN_C:
        assert (tmp_path / name).read_text() == (cplanner.path.parent / name).read_text()


def test_threads_plan_with_their_own_work_buffers(cplanner, irb120):
    """Four threads share one loaded planner (ctypes releases the GIL): each has its own work
    buffer, and every answer equals the serial one bit for bit."""
    from concurrent.futures import ThreadPoolExecutor

    targets = [random_target(irb120, s) for s in range(8)]
    X0 = np.zeros((4, 6))
    serial = [cplanner.plan(t, X0, T) for t in targets]
    with ThreadPoolExecutor(4) as ex:
        parallel = list(ex.map(lambda t: cplanner.plan(t, X0, T), targets))
    for (c1, U1, _), (c2, U2, _) in zip(serial, parallel):
        assert c1 == c2
        np.testing.assert_array_equal(U1, U2)


def test_a_cache_others_can_write_is_not_loaded_from(irb120, tmp_path, monkeypatch):
    """A cache folder writable by group or others: nothing is loaded from it (its libraries
    could be anyone's); codegen=True says so once and plans in Python."""
    root = tmp_path / "shared"
    root.mkdir()
    root.chmod(0o777)
    monkeypatch.setenv(disk_cache.CACHE_ENV, str(root))
    native.forget()
    with pytest.warns(RuntimeWarning, match="writable by others"):
        assert native.compiled_planner(irb120, SMALL) is None
    assert not list(root.iterdir())
    native.forget()


class _FakeRobot:
    fingerprint = "fake-robot"


def _fake_loader(monkeypatch, bound: int) -> list:
    """native's cache on fakes (no compile): a fresh, empty cache of ``bound`` planners; the
    list records each structure's intervals as it is loaded."""
    loaded: list = []

    class Fake:
        def __init__(self, path, robot, spec):
            time.sleep(0.01)  # long enough for racing threads to meet in the lock
            loaded.append(spec.intervals)

    monkeypatch.setattr(native, "_LOADED", OrderedDict())
    monkeypatch.setattr(native, "MAX_LOADED", bound)
    monkeypatch.setattr(native, "library", lambda robot, spec: f"lib-{spec.intervals}")
    monkeypatch.setattr(native, "CompiledPlanner", Fake)
    return loaded


def test_loaded_planners_evict_the_least_recently_used(monkeypatch):
    """With room for two: a, b loaded; a used again; c evicts b (not a); b is loaded again."""
    loaded = _fake_loader(monkeypatch, 2)
    robot = _FakeRobot()
    a, b, c = (ProblemSpec(3, k, "reach", 1) for k in (4, 5, 6))
    pa = native.compiled_planner(robot, a)
    native.compiled_planner(robot, b)
    assert native.compiled_planner(robot, a) is pa  # a hit: now the most recent
    native.compiled_planner(robot, c)
    assert loaded == [4, 5, 6] and len(native._LOADED) == 2
    assert native.compiled_planner(robot, a) is pa  # kept
    native.compiled_planner(robot, b)  # evicted: loaded again (and c, the oldest, goes)
    assert loaded == [4, 5, 6, 5]
    assert [k[1].intervals for k in native._LOADED] == [4, 5]


def test_threads_asking_for_one_structure_load_it_once(monkeypatch):
    loaded = _fake_loader(monkeypatch, 32)
    spec = ProblemSpec(3, 4, "reach", 1)
    with ThreadPoolExecutor(8) as pool:
        got = list(pool.map(lambda _: native.compiled_planner(_FakeRobot(), spec), range(16)))
    assert loaded == [4] and all(g is got[0] for g in got)


# ---- the C dense check: its own Newton–Euler, judged against Pinocchio and verify.check ----------
def test_the_planners_own_newton_euler_is_pinocchios(cplanner, irb120, make_states):
    """The compiled planner's ci_plan_torques (its dense check's dynamics,
    solvers/cplan_dynamics.py; other robots: tests/test_solvers_cplan_dynamics.py) equals
    Pinocchio's rnea to 1e-9 on 30 random IRB-120 states."""
    pytest.importorskip("pinocchio")
    from .oracles import PinIRB120

    ref = PinIRB120()
    for q, qd, qdd in make_states(irb120, 30, 1):
        assert np.abs(cplanner.torques(q, qd, qdd) - ref.rnea(q, qd, qdd)).max() <= 1e-9


QUANTITY = {0: "position", 1: "velocity", 2: "torque", 3: "acceleration", 4: "jerk"}


@pytest.mark.parametrize("scale, duration", [(1.0, T), (0.0, T), (2.0, T), (6.0, T), (-3.0, T),
                                             (1.0, 1.37), (0.5, 3.3)])  # fmt: skip
def test_the_c_dense_check_judges_as_verify_check(cplanner, irb120, scale, duration):
    """ci_plan_check_p on Table IV's controls scaled by ``scale`` (1: the plan; others break
    the target and, from 2 on, limits between the samples), over T = 2 s and two durations
    whose intervals are not whole milliseconds, against verify.check on the same trajectory:
    the same samples, every ratio to 1e-12, a violation iff verify.check finds one (the C's
    worst is one of verify.check's, at its time), the same target verdict."""
    from casadi_interp.check import verify
    from casadi_interp.motion.trajectory import Trajectory

    target, X0 = ci.paper_target(), np.zeros((4, 6))
    res = ci.plan(irb120, target, T, q0=np.zeros(6), solver="sqp")
    U = scale * res.controls
    p = Problem(irb120, ProblemSpec()).parameters(X0, target, duration)
    code, info = cplanner.check_p(p, U)
    ref = verify.check(Trajectory(duration, X0, U, robot=irb120), irb120, target)
    assert info["dense_samples"] == ref.n_samples
    for q, r in ref.max_ratio.items():
        assert abs(info[f"max_ratio_{q}"] - r) <= 1e-12 * (1 + r), q
    assert (info["violated_joint"] >= 0) == bool(ref.violations)
    if ref.violations:
        got = (info["violated_joint"], QUANTITY[info["violated_quantity"]])
        hit = [v for v in ref.violations if (v.joint_index, v.quantity) == got]
        assert hit and abs(hit[0].time - info["violated_time"]) <= 1e-12
    assert (code == 0) == ref.ok
    assert (code == 6) == (not ref.target_reached)  # the target is judged first
    assert code in (0, 6, 7)
    bad = U.copy()
    bad[0, 0] = np.nan
    assert cplanner.check_p(p, bad)[0] == 1


def test_codegen_plans_are_judged_by_the_c_check_unless_workspace(cplanner, irb120, monkeypatch):
    """codegen=True on Table IV: the C's dense check decides (verify.check is not called), and
    the result's ratios and errors are verify.check's on the same trajectory to 1e-12; with a
    floor (exact distances) verify.check decides."""
    from casadi_interp.check import verify

    calls = []
    real = verify.check
    monkeypatch.setattr(verify, "check", lambda *a, **k: calls.append(1) or real(*a, **k))
    res = ci.plan(irb120, ci.paper_target(), T, q0=np.zeros(6), codegen=True)
    assert res.success and res.attempts[0].solver == "c" and not calls
    ref = real(res.trajectory, irb120, ci.paper_target())
    assert res.max_ratio.keys() == ref.max_ratio.keys()
    assert all(abs(res.max_ratio[q] - r) <= 1e-12 for q, r in ref.max_ratio.items())
    assert res.dense_samples == ref.n_samples
    assert abs(res.errors["position"] - ref.position_error) <= 1e-12
    floor = ci.plan(irb120, ci.paper_target(), T, q0=np.zeros(6), codegen=True, floor=True,
                    raise_on_failure=False)  # fmt: skip
    assert calls and floor.attempts[0].solver == "c"


@pytest.mark.parametrize("seed", [2, 4])
def test_codegen_on_a_redundant_arm_steers_the_c_reach_as_in_memory(cache, seed):
    """Panda (7 joints), a full pose from rest: with codegen=True the C planner's reach is
    steered to the redundancy-resolved end state (C's stage 1, the resolved end, C's reach),
    as the in-memory planner's first guess is: the C plan is the result, with the in-memory
    controls to 1e-8. Seed 4: steered to stage 1's own end instead (ci_plan_p), the C reach
    crawled along the self-motion to its iteration limit until the reach's second-order
    correction (sqp_core.Options.soc; test_solvers_cplan_trace): now it plans there too."""
    panda = ci.load_robot("panda")
    q = np.random.default_rng(seed).uniform(0.7 * panda.q_min, 0.7 * panda.q_max)
    target = ci.Target.from_pose(panda.fk(q))
    res = ci.plan(panda, target, T, codegen=True)
    mem = ci.plan(panda, target, T)
    assert res.success and res.winner == "c/paper-seeded" and res.attempts[0].solver == "c"
    assert mem.winner == "reach/paper-seeded"
    assert np.abs(res.controls - mem.controls).max() <= 1e-8 * (1 + np.abs(mem.controls).max())
    if seed == 4:
        X0 = np.zeros((4, 7))
        X0[0] = panda.home
        p = Problem(panda, ProblemSpec()).parameters(X0, target, T)
        code, _, _ = native.compiled_planner(panda, ProblemSpec()).plan_p(p)
        assert code == 0  # CI_PLAN_OK (CI_PLAN_ITERATION_LIMIT without the correction)
