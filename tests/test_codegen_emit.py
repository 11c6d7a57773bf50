"""codegen.emit: generate() refuses a spliced plan before touching the output folder."""

from __future__ import annotations

import types

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.codegen.emit import generate


def test_generate_refuses_a_spliced_plan_and_writes_nothing(tmp_path):
    rng = np.random.default_rng(7)
    a = ci.Trajectory(2.0, rng.normal(size=(2, 3)), rng.normal(size=(3, 3)))
    s = a.splice(1.0, ci.Trajectory(1.0, a.state(1.0), rng.normal(size=(2, 3))))
    out = tmp_path / "gen"
    with pytest.raises(ci.CodegenError, match="spliced"):
        generate(types.SimpleNamespace(trajectory=s), out)
    assert not out.exists()
