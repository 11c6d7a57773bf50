"""_util: atomic writes leave no partial file, TOML errors name line and column, validators."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp import Target, UnitsWarning
from casadi_interp._util import (
    as_array,
    as_number,
    as_rotation,
    atomic_write,
    finite_vec3,
    read_toml,
    readonly,
)
from casadi_interp.errors import InputError, ModelError
from casadi_interp.problem_file.load import load_problem


def test_atomic_write_replaces_the_file_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "sub" / "out.txt"
    atomic_write(path, "first")
    atomic_write(path, b"second")
    assert path.read_text() == "second"
    assert sorted(p.name for p in path.parent.iterdir()) == ["out.txt"]


def test_atomic_write_failing_mid_write_keeps_the_old_file_and_no_partial(tmp_path):
    path = tmp_path / "out.txt"
    atomic_write(path, "old")
    with pytest.raises(TypeError):
        atomic_write(path, 12345)  # not str/bytes: the write itself fails
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_atomic_write_into_a_file_as_folder_is_an_input_error(tmp_path):
    (tmp_path / "f").write_text("")
    with pytest.raises(InputError, match="cannot write"):
        atomic_write(tmp_path / "f" / "x.txt", "data")


def test_read_toml_returns_data_and_text_and_names_line_and_column(tmp_path):
    good = tmp_path / "a.toml"
    good.write_text('x = 1\n[t]\ny = "z"\n')
    data, text = read_toml(good)
    assert data == {"x": 1, "t": {"y": "z"}} and text == good.read_text()
    bad = tmp_path / "b.toml"
    bad.write_text("x = 1\ny = = 2\n")
    with pytest.raises(ModelError, match=r"robot file .*b\.toml.*line 2, column \d+"):
        read_toml(bad, "robot file", ModelError)
    with pytest.raises(InputError, match="cannot read"):
        read_toml(tmp_path / "missing.toml")


def test_readonly_is_a_float_copy_that_refuses_writes():
    src = [1, 2, 3]
    a = readonly(src)
    assert a.dtype == float and a.tolist() == [1.0, 2.0, 3.0]
    with pytest.raises(ValueError):
        a[0] = 5.0


def test_as_number_accepts_finite_numbers_and_names_what_is_wrong():
    assert as_number("2.5", "duration", "s") == 2.5
    with pytest.raises(InputError, match=r"duration: expected a number \[s\], got 'x'"):
        as_number("x", "duration", "s")
    with pytest.raises(InputError, match="must be finite"):
        as_number(float("nan"), "duration", "s")
    with pytest.raises(ModelError, match=r"v_max: -1 must be a finite number >= 0 \[rad/s\]"):
        as_number(-1, "v_max", "rad/s", ModelError, minimum=0.0)


def test_finite_vec3_and_as_array_check_shape_and_finiteness():
    np.testing.assert_array_equal(finite_vec3((1, 2, 3), "p"), [1.0, 2.0, 3.0])
    with pytest.raises(InputError, match=r"p: expected shape \(3,\)"):
        finite_vec3([1, 2], "p")
    with pytest.raises(InputError, match="must be finite"):
        finite_vec3([1, np.inf, 2], "p")
    assert as_array([[1, 2]], (1, 2), "X").shape == (1, 2)
    with pytest.raises(InputError, match=r"X: expected shape \(2, 1\), got \(1, 2\)"):
        as_array([[1, 2]], (2, 1), "X")


# ---- the units rule: radians beyond 2π, metres beyond 10 m ------------------------------------
def _units(record) -> list[str]:
    return [str(w.message) for w in record if issubclass(w.category, UnitsWarning)]


def test_units_warning_is_exported_and_a_user_warning():
    assert ci.UnitsWarning is UnitsWarning and issubclass(UnitsWarning, UserWarning)


@pytest.mark.parametrize("kw", [{"rpy": (180, 10, 0)}, {"euler": (0, 90, 0)}])
def test_a_target_with_degrees_warns_once_naming_the_angle(kw):
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        Target((0.3, 0.1, 0.4), **kw)
    msgs = _units(rec)
    assert len(msgs) == 1
    key = next(iter(kw))
    assert msgs[0].startswith(key) and "2π" in msgs[0] and "degrees" in msgs[0]
    assert "np.radians" in msgs[0]


def test_in_range_angles_and_near_positions_do_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitsWarning)
        Target((0.3, 0.1, 0.4), rpy=(np.pi, -np.pi, 2 * np.pi))
        Target((9.0, 0.0, 1.0))


def test_a_position_in_millimetres_hints_at_mm():
    with pytest.warns(UnitsWarning, match=r"millimetres.*1000"):
        Target((300.0, 100.0, 400.0))


def test_start_and_joint_targets_in_degrees_warn_only_on_revolute_joints():
    """A UR5 joint range is ±2π: q0 = 90 (degrees) lands outside it, warns and the error says
    degrees; on a continuous joint (inf range) it would plan silently without the warning."""
    ur5 = ci.load_robot("ur5")
    with pytest.warns(UnitsWarning, match="q0"), pytest.raises(ci.InputError, match="degrees"):
        ci.plan(ur5, Target((0.3, 0.1, 0.4)), 1.0, q0=[90, 0, 0, 0, 0, 0])
    wide = ur5.with_limits(q_min=-np.inf, q_max=np.inf)
    with pytest.warns(UnitsWarning, match="JointTarget"), pytest.raises(ci.InputError):
        # a clearance < 0 stops the call after the goals were read, before any solve
        ci.plan(wide, ci.JointTarget([90, 0, 0, 0, 0, 0]), 1.0, q0=[0] * 6, floor=True,
                clearance=-1)


def test_limits_warn_beyond_two_turns_only():
    """Real axes span up to ±400° (IRB-120 axis 6 = 6.98 rad): ranges get two turns."""
    irb = ci.load_robot("irb120")
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitsWarning)
        irb.with_limits(q_max=irb.q_max)
    with pytest.warns(UnitsWarning, match=r"q_max .*: 165 rad is more than 2·2π"):
        irb.with_limits(q_max=[165, 110, 70, 160, 120, 400])


def test_a_problem_file_in_rad_warns_naming_file_key_and_angle_unit(tmp_path):
    p = tmp_path / "p.toml"
    p.write_text('robot = "irb120"\nduration = 2.0\n[start]\nq = [0, 0, 0, 0, 90, 0]\n'
                 '[target]\nposition = [350, 100, 400]\nrpy = [180, 0, 0]\n')
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        prob = load_problem(p)
        with pytest.raises(ci.InputError):  # 90 rad is outside joint 5's range
            prob.plan()
    msgs = _units(rec)
    assert len(msgs) == 3, msgs  # rpy, position, start q: each once (not again from Target)
    assert all(f"{p.name!r}" in m for m in msgs)
    rpy = next(m for m in msgs if "rpy" in m)
    assert 'angle_unit = "deg"' in rpy and "np.radians" not in rpy
    assert any("millimetres" in m for m in msgs) and any("q =" in m for m in msgs)
    p.write_text('robot = "irb120"\nduration = 2.0\nangle_unit = "deg"\n'
                 '[target]\nposition = [0.35, 0.1, 0.4]\nrpy = [180, 0, 0]\n')
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnitsWarning)
        load_problem(p)


def test_a_dh_file_with_degree_limits_in_rad_warns(tmp_path):
    p = tmp_path / "arm.toml"
    p.write_text('name = "a"\n[[joints]]\nd = 0.1\na = 0.2\nalpha = 0\nq_min = -170\n'
                 'q_max = 170\nv_max = 2\ntau_max = 10\nmass = 1\n')
    with pytest.warns(UnitsWarning, match=r"q_min = .*angle_unit"):
        ci.load_dh_toml(p)


def test_graph_property_builds_once_under_the_graph_lock_from_many_threads():
    """Ten threads read one lazily built graph at once: it is built once, while GRAPH_LOCK is
    held, and every thread gets that one object (two threads building CasADi graphs at once
    crashed a thread-pool batch)."""
    import threading
    import time

    from casadi_interp._util import GRAPH_LOCK, graph_property

    calls = []

    class Lazy:
        @graph_property
        def graph(self):
            calls.append(GRAPH_LOCK._is_owned())  # RLock: held by this thread
            time.sleep(0.05)
            return object()

    lazy, got = Lazy(), []
    threads = [threading.Thread(target=lambda: got.append(lazy.graph)) for _ in range(10)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert calls == [True] and len(got) == 10 and all(g is got[0] for g in got)
    assert Lazy.graph.name == "graph" and lazy.graph is got[0]


def test_as_rotation_reorthonormalises_and_names_the_error_class():
    """A rotation off by 1e-9 comes back exactly orthonormal (SVD), one exact to round-off
    bit for bit; a reflection or a wrong shape raises the given error class."""
    c, s_ = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
    off = as_rotation(R + 1e-9, "R")
    np.testing.assert_allclose(off @ off.T, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(off, R, atol=1e-8)
    np.testing.assert_array_equal(as_rotation(R, "R"), R)
    with pytest.raises(ModelError, match=r"tool: not a rotation matrix"):
        as_rotation(np.diag([1.0, -1.0, 1.0]), "tool", ModelError)
    with pytest.raises(InputError, match=r"R: expected a 3x3 rotation matrix, got shape \(2, 2\)"):
        as_rotation(np.eye(2), "R")
