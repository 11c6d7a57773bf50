"""collision.model: the IRB-120 capsule model, its pairs and exemptions, bad model inputs."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.collision import (
    Sphere,
    collision_model,
    distance_rows,
    min_clearance,
)
from casadi_interp.errors import InputError


def test_irb120_model_is_sensible():
    """One capsule per link between joint origins; adjacent pairs allowed; link1/link4 checked;
    link4/link6 allowed (the wrist centre is shared); link1 exempt from the floor."""
    robot = ci.load_robot("irb120")
    m = collision_model(robot, radii={"link4": 0.04})
    assert m.links == tuple(f"link{i}" for i in range(1, 7))
    assert all(len(c) == 1 for c in m.capsules)
    np.testing.assert_allclose(m.capsules[0][0].b, [0, 0, 0.29])
    np.testing.assert_allclose(m.capsules[1][0].b, [0.27, 0, 0])
    assert m.capsules[4][0].length == 0  # link 5: a sphere at the wrist centre
    assert m.capsules[3][0].radius == 0.04 and m.capsules[0][0].radius == 0.05
    for i in range(1, 6):
        assert m.is_allowed(f"link{i}", f"link{i + 1}")
    assert m.is_allowed("link4", "link6")
    checked = {(m.links[i], m.links[j]) for i, j in m.checked_pairs()}
    assert ("link1", "link4") in checked and ("link1", "link3") in checked
    assert m.floor_exempt == ("link1",)
    text = m.describe()
    assert "link1 / link2: adjacent" in text and "link1/link4" in text
    m2 = collision_model(robot, allowed_pairs=[("link1", "link4")])
    assert m2.is_allowed("link4", "link1")


def test_bad_model_inputs_raise_input_error():
    robot = ci.load_robot("irb120")
    with pytest.raises(InputError, match=r"radii: unknown link.*'elbow'.*valid.*'link1'"):
        collision_model(robot, radii={"elbow": 0.1})
    with pytest.raises(InputError, match="radius"):
        collision_model(robot, default_radius=-1)
    bad = {"link2": [{"type": "sphere", "radius": -0.1}]}
    with pytest.raises(InputError, match=r"shapes\['link2'\]\[0\]: Capsule radius"):
        collision_model(robot, shapes=bad)
    with pytest.raises(InputError, match="length"):
        collision_model(robot, shapes={"link2": [{"type": "cylinder", "radius": 0.1}]})
    with pytest.raises(InputError, match="Sphere exempt"):
        Sphere([0, 0, 0], 1, exempt=(3,))
    with pytest.raises(InputError, match="allowed_pairs"):
        collision_model(robot, allowed_pairs=[("link1", "hand")])
    model = collision_model(robot)
    with pytest.raises(InputError, match="obstacle 0 exempt: unknown link"):
        min_clearance(robot, model, [Sphere([0, 0, 0], 1, exempt=("hand",))], np.zeros(6))
    with pytest.raises(InputError, match=r"obstacles\[0\]"):
        min_clearance(robot, model, ["wall"], np.zeros(6))
    with pytest.raises(InputError, match=r"Q: expected shape \(N, 6\)"):
        min_clearance(robot, model, [], np.zeros((3, 5)))
    with pytest.raises(InputError, match="q_sym"):
        distance_rows(robot, model, [], True, ca.SX.sym("q", 5))
