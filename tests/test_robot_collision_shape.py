"""robot.collision_shape: one collision primitive of a link, checked per kind, read-only; the
shapes of a robot each on a body in -1..dof-1."""

from __future__ import annotations

import numpy as np
import pytest

from casadi_interp.errors import ModelError
from casadi_interp.robot.collision_shape import CollisionShape, check_shapes


def test_parameters_become_floats_and_tuples_read_only():
    box = CollisionShape("l1", 0, "box", np.eye(4), {"size": [0.1, 0.2, 0.3]}, "b")
    assert box.params["size"] == (0.1, 0.2, 0.3)
    cyl = CollisionShape("l1", 0, "cylinder", np.eye(4), {"radius": 1, "length": 2})
    assert dict(cyl.params) == {"radius": 1.0, "length": 2.0}
    assert isinstance(cyl.params["radius"], float)
    mesh = CollisionShape("l1", -1, "mesh", np.eye(4), {"filename": "a.stl", "scale": [1, -1, 2]})
    assert mesh.params["scale"] == (1.0, -1.0, 2.0)  # a mirror is allowed, zero is not
    with pytest.raises(TypeError):
        box.params["size"] = (1, 1, 1)
    with pytest.raises(ValueError):
        box.origin[0, 0] = 2.0


@pytest.mark.parametrize(
    "kind, params, pattern",
    [("capsule", {"radius": 1}, r"link 'l1' collision 'c': geometry 'capsule' is not known"),
     ("sphere", {}, r"sphere needs parameters \['radius'\], got \[\]"),
     ("sphere", {"radius": 1, "length": 1}, r"needs parameters \['radius'\]"),
     ("sphere", {"radius": 0}, r"sphere radius = 0.0 must be finite and > 0 \[m\]"),
     ("box", {"size": [1, 1]}, r"box size.*shape \(3,\)"),
     ("mesh", {"filename": "", "scale": [1, 1, 1]}, "mesh filename '' must be a non-empty"),
     ("mesh", {"filename": "a", "scale": [1, 0, 1]}, "must be finite and non-zero")],
)  # fmt: skip
def test_bad_shapes_name_the_link_and_the_parameter(kind, params, pattern):
    with pytest.raises(ModelError, match=pattern):
        CollisionShape("l1", 0, kind, np.eye(4), params, "c")


def test_check_shapes_keeps_bodies_within_the_chain():
    s = CollisionShape("l1", 2, "sphere", np.eye(4), {"radius": 0.1})
    assert check_shapes("r", [s], 3) == (s,)
    with pytest.raises(ModelError, match=r"(?s)robot 'r': collision_shapes: .* body in -1\.\.1"):
        check_shapes("r", [s], 2)
    with pytest.raises(ModelError, match="must be a CollisionShape"):
        check_shapes("r", [{"link": "l1"}], 3)
    with pytest.raises(ModelError, match="collision origin: the 3x3 block is not a rotation"):
        CollisionShape("l1", 0, "sphere", np.diag([1.0, 1, -1, 1]), {"radius": 0.1})
