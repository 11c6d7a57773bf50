"""_util: atomic writes leave no partial file, TOML errors name line and column, validators."""

from __future__ import annotations

import numpy as np
import pytest

from casadi_interp._util import as_array, as_number, atomic_write, finite_vec3, read_toml, readonly
from casadi_interp.errors import InputError, ModelError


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
