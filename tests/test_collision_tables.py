"""collision.tables: workspace keys of a problem/robot file → plan keyword arguments (SI units),
errors naming the key and the [[obstacles]] line."""

from __future__ import annotations

import math

import numpy as np
import pytest
import tomllib

import casadi_interp as ci
from casadi_interp.collision import Box, Plane, Sphere
from casadi_interp.collision.tables import header_lines, parse_workspace, workspace_table
from casadi_interp.errors import InputError
from casadi_interp.rotation import rpy_to_matrix

TEXT = """floor = true
clearance = 0.01

[[obstacles]]
type = "sphere"
center = [0.4, 0.0, 0.3]
radius = 0.1

  [[ obstacles ]]
type = "box"
center = [0.0, 0.5, 0.2]
size = [0.2, 0.2, 0.2]
rpy = [0.0, 0.0, 90.0]

[[obstacles]]
type = "plane"
normal = [0.0, 0.0, 2.0]
offset = 0.4

[radii]
link2 = 0.07
"""


def test_header_lines_finds_every_array_of_tables_header():
    assert header_lines(TEXT, "obstacles") == [4, 9, 15]
    assert header_lines(TEXT, "via") == []


def test_parse_workspace_gives_si_plan_kwargs():
    out = parse_workspace(tomllib.loads(TEXT), "p.toml", angle=math.pi / 180, angle_unit="deg",
                          lines=header_lines(TEXT, "obstacles"))  # fmt: skip
    assert out["floor"] is True and out["clearance"] == 0.01 and out["radii"] == {"link2": 0.07}
    sphere, box, plane = out["obstacles"]
    assert isinstance(sphere, Sphere) and sphere.radius == 0.1
    assert isinstance(box, Box)
    Rz90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(box.rotation, Rz90, atol=1e-12)  # degrees converted once
    assert isinstance(plane, Plane)
    np.testing.assert_allclose(plane.normal, [0, 0, 1])
    assert plane.offset == pytest.approx(0.2)
    assert parse_workspace({}, "p.toml") == {}


@pytest.mark.parametrize(
    "data, match",
    [
        ({"floor": 1}, "floor: expected true or false"),
        ({"clearance": -0.1}, "clearance: -0.1 must be a finite number >= 0"),
        ({"radii": {"link2": "big"}}, "radii.link2"),
        ({"radii": [0.1]}, r"\[radii\] must be a table"),
        ({"allowed_pairs": [["a"]]}, "allowed_pairs: expected an array of"),
        ({"obstacles": {"type": "sphere"}}, "obstacles must be an array of tables"),
    ],
)
def test_parse_workspace_errors_name_the_key(data, match):
    with pytest.raises(InputError, match=match) as e:
        parse_workspace(data, "p.toml")
    assert str(e.value).startswith("p.toml: ")


def test_obstacle_errors_name_the_header_line():
    data = {"obstacles": [{"type": "sphere", "center": [0, 0, 0], "radius": 0.1},
                          {"type": "cone"}]}  # fmt: skip
    with pytest.raises(InputError, match=r"\[\[obstacles\]\] #2 \(line 9\)"):
        parse_workspace(data, "p.toml", lines=[4, 9])


def test_workspace_table_is_read_back_by_parse_workspace_for_every_obstacle_kind():
    """result.json's ``workspace`` is the problem-file tables: writing and parsing them gives
    the same obstacles (a rotated box, a scaled plane normal, exempt links), floor, radii."""
    R = rpy_to_matrix([0.3, -0.2, 1.1])
    kw = {"obstacles": (ci.Sphere((0.1, 0.2, 0.3), 0.05, exempt=("link1",)),
                        ci.Box((0.4, -0.1, 0.2), (0.1, 0.2, 0.3), rotation=R),
                        ci.Capsule((0, 0, 1), (0.2, 0, 1), 0.03),
                        ci.Plane((0, 0, 2.0), 0.4)),
          "floor": True, "self_collision": True, "clearance": 0.02,
          "radii": {"link2": 0.07}, "allowed_pairs": (("link1", "link3"),)}  # fmt: skip
    back = parse_workspace(workspace_table(kw), "test")
    assert back["floor"] is True and back["self_collision"] is True
    assert back["clearance"] == 0.02 and back["radii"] == {"link2": 0.07}
    assert back["allowed_pairs"] == (("link1", "link3"),)
    sph, box, cap, pla = back["obstacles"]
    np.testing.assert_array_equal(sph.center, [0.1, 0.2, 0.3])
    assert sph.radius == 0.05 and sph.exempt == ("link1",)
    np.testing.assert_array_equal(box.rotation, R)
    np.testing.assert_array_equal(box.size, [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(cap.b, [0.2, 0, 1])
    assert cap.radius == 0.03
    np.testing.assert_array_equal(pla.normal, [0, 0, 1.0])
    assert pla.offset == 0.2  # normalised once, not twice
