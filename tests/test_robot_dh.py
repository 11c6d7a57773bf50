"""robot.dh: the elementary transforms and DHJoint.split against the written-out DH matrices."""

from __future__ import annotations

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.errors import ModelError
from casadi_interp.robot.dh import DHJoint, robot_from_toml_dict, rot_x, rot_z, trans

from .oracles import numpy_dh_fk, rx, rz, tr


def test_elementary_transforms_equal_the_oracle_ones():
    for a in (-2.0, 0.0, 0.3, 3.1):
        np.testing.assert_allclose(rot_x(a), rx(a), atol=1e-15)
        np.testing.assert_allclose(rot_z(a), rz(a), atol=1e-15)
    np.testing.assert_array_equal(trans(1, -2, 3), tr(1, -2, 3))


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("kind", ["revolute", "prismatic"])
def test_split_gives_the_dh_matrix_around_the_joint_motion(convention, kind):
    """A(q) = pre · motion(q) · post equals the one-row DH product for any q."""
    row = dict(d=0.3, a=-0.2, alpha=0.7, offset=0.4, kind=kind)
    pre, post = DHJoint(**row).split(convention)
    for q in (-1.1, 0.0, 0.6):
        motion = rz(q) if kind == "revolute" else tr(z=q)
        np.testing.assert_allclose(pre @ motion @ post, numpy_dh_fk([row], [q], convention),
                                   atol=1e-14)  # fmt: skip


def test_toml_dict_in_degrees_equals_radians():
    rows = [{"d": 0.1, "a": 0.2, "alpha": 90.0, "offset": -30.0, "q_min": -170.0,
             "q_max": 170.0, "v_max": 180.0, "tau_max": 10.0}]  # fmt: skip
    deg = robot_from_toml_dict({"name": "d", "angle_unit": "deg", "joints": rows})
    rad_rows = [dict(rows[0], alpha=np.pi / 2, offset=-np.pi / 6, q_min=np.radians(-170),
                     q_max=np.radians(170), v_max=np.pi)]  # fmt: skip
    rad = robot_from_toml_dict({"name": "r", "angle_unit": "rad", "joints": rad_rows})
    for q in ([0.0], [0.8]):
        np.testing.assert_allclose(deg.fk(q), rad.fk(q), atol=1e-14)
    np.testing.assert_allclose(deg.v_max, [np.pi])


def test_a_dh_file_with_absurdly_many_joints_is_refused(tmp_path):
    row = "[[joints]]\nd = 0.1\na = 0.1\nalpha = 0\nq_min = -1\nq_max = 1\nv_max = 1\ntau_max = 1\n"
    p = tmp_path / "huge.toml"
    p.write_text('name = "huge"\n' + row * 10_001)
    with pytest.raises(ci.ModelError, match=r"10001 \[\[joints\]\] is beyond the 10000"):
        ci.load_dh_toml(p)


@pytest.mark.parametrize("edit, match", [
    (("[[joints]]", "base = [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n[[joints]]"),
     r"base: expected shape \(4, 4\), got \(3, 3\)"),
    (("mass = 1.0", "mass = -1.0"), r"link 'link1' mass: -1.0 must be a finite number >= 0"),
    (("q_max = 2.0", "q_max = -3.0"), r"q_min = -2 > q_max = -3"),
])
def test_a_robot_files_model_errors_name_the_file(tmp_path, edit, match):
    text = """name = "t"
[[joints]]
d = 0.3
a = 0.0
alpha = 1.0
q_min = -2.0
q_max = 2.0
v_max = 2.0
tau_max = 10.0
mass = 1.0
"""
    p = tmp_path / "arm1.toml"
    p.write_text(text.replace(*edit))
    with pytest.raises(ModelError, match=r"^robot file 'arm1.toml': .*" + match):
        ci.load_robot(p)
