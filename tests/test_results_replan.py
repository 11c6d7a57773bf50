"""Re-planning and splicing: continuity up to q^(n-1), the dense check, JSON, exports, figures,
the CLI's --from/--at and the C sampler's refusal."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp import cli
from casadi_interp.check import verify
from casadi_interp.results.result import result_from_dict
from casadi_interp.results.serialize import FORMAT_VERSION, result_to_dict

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def spliced():
    """The paper's plan, re-planned at 0.8 s to a nearby position: (old, new, spliced)."""
    robot = ci.load_robot("irb120")
    old = ci.plan(robot, ci.paper_target(), 2.0)
    p = robot.fk(old.trajectory.position(1.2)[0])[:3, 3] + [0.0, 0.03, 0.02]
    new = ci.plan(robot, ci.Target(position=p), 1.5, start=old.trajectory.state(0.8))
    return old, new, ci.splice(old, 0.8, new)


def test_spliced_result_passes_the_dense_check(spliced):
    old, new, res = spliced
    assert res.success and res.status == "solved" and not res.violations
    assert res.duration == pytest.approx(2.3)
    chk = verify.check(res.trajectory, res.robot, res.target)
    assert chk.ok and chk.n_samples == res.dense_samples
    assert res.problem["splice_times"] == [0.8]
    np.testing.assert_allclose(res.trajectory.state(res.duration),
                               new.trajectory.state(new.duration), atol=1e-12)  # fmt: skip
    tau = res.trajectory.torques([0.1, 0.8, 2.3])
    np.testing.assert_allclose(tau[0], old.trajectory.torques(0.1)[0], atol=1e-12)


def test_splice_of_a_failed_plan_fails(spliced):
    old, new, _ = spliced
    failed = ci.PlanResult(**{**{f: getattr(new, f) for f in new.__dataclass_fields__},
                              "success": False, "status": "max_iter"})  # fmt: skip
    res = ci.splice(old, 0.8, failed)
    assert not res.success and "new plan: max_iter" in res.message


def test_spliced_result_json_round_trip_is_exact(spliced, tmp_path):
    res = spliced[2]
    res.save(tmp_path / "r.json")
    d = json.loads((tmp_path / "r.json").read_text())
    assert d["format_version"] == FORMAT_VERSION == 3 and len(d["segments"]) == 2
    back = ci.load_result(tmp_path / "r.json")
    assert isinstance(back.trajectory, ci.SegmentedTrajectory)
    assert back.trajectory == res.trajectory
    t = res.trajectory.dense_times(20, 100.0)
    np.testing.assert_array_equal(back.trajectory.sample(t), res.trajectory.sample(t))
    assert result_to_dict(back) == result_to_dict(res)


def test_version_2_files_still_load(spliced):
    old = spliced[0]
    d = result_to_dict(old)
    d["format_version"] = 2
    del d["segments"]
    back = result_from_dict(d)
    assert back.trajectory == old.trajectory and isinstance(back.trajectory, ci.Trajectory)


def test_spliced_result_exports_and_figures(spliced, tmp_path):
    res = spliced[2]
    rows = res.to_csv(tmp_path / "t.csv", rate=100.0).read_text().splitlines()
    assert len(rows) == 1 + 231 and rows[-1].startswith("2.2999999999999998,")
    msg = res.to_joint_trajectory(rate=10.0)
    assert msg["points"][-1]["time_from_start"] == {"sec": 2, "nanosec": 300_000_000}
    fig = ci.plots.plot_joints(res)
    (splices,) = [c for c in fig.axes[0].collections if c.get_gid() == "splices"]
    assert [seg[0, 0] for seg in splices.get_segments()] == [0.8]
    assert "spliced at t = 0.8 s" in fig._suptitle.get_text()


def test_c_sampler_refuses_a_spliced_plan(spliced, tmp_path):
    res = spliced[2]
    with pytest.raises(ci.CodegenError, match="spliced"):
        ci.codegen.generate(res, tmp_path / "c")
    assert not (tmp_path / "c").exists()


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = cli.main([str(a) for a in argv])
    return rc, out.getvalue(), err.getvalue()


def test_cli_from_at_writes_a_spliced_result(spliced, tmp_path):
    old = spliced[0]
    old.save(tmp_path / "old.json")
    prob = tmp_path / "re.toml"
    prob.write_text('robot = "irb120"\nduration = 1.5\n[target]\nposition = [0.2, 0.3, 0.3]\n')
    rc, out, err = _run(["plan", prob, "--from", tmp_path / "old.json", "--at", 0.8,
                         "--out", tmp_path / "out"])  # fmt: skip
    assert rc == 0, err
    res = ci.load_result(tmp_path / "out" / "result.json")
    assert isinstance(res.trajectory, ci.SegmentedTrajectory) and res.success
    assert res.duration == pytest.approx(2.3)
    np.testing.assert_allclose(res.trajectory.state(0.8), old.trajectory.state(0.8), atol=1e-12)
    np.testing.assert_allclose(res.robot.fk(res.trajectory.position(2.3)[0])[:3, 3],
                               [0.2, 0.3, 0.3], atol=1e-8)  # fmt: skip


@pytest.mark.parametrize(
    "extra, words",
    [(["--at", "2.5"], ["--at", "outside (0, 2)"]), (["--at", "0"], ["--at", "outside"]),
     ([], ["--from needs --at"])],
)  # fmt: skip
def test_cli_from_at_usage_errors(spliced, tmp_path, extra, words):
    spliced[0].save(tmp_path / "old.json")
    rc, out, err = _run(["plan", EXAMPLES / "irb120_table4.toml", "--from",
                         tmp_path / "old.json", *extra])  # fmt: skip
    assert rc == 2 and len(err.strip().splitlines()) == 1
    for w in words:
        assert w in err


def test_cli_at_without_from_is_a_usage_error():
    rc, out, err = _run(["plan", EXAMPLES / "irb120_table4.toml", "--at", "0.5"])
    assert rc == 2 and "--at needs --from" in err


