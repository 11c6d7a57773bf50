"""codegen.sampler: the C sampler's source bakes in the trajectory exactly; spliced plans are
refused (no compiler needed)."""

from __future__ import annotations

import re

import numpy as np
import pytest

import casadi_interp as ci
from casadi_interp.codegen.sampler import sampler_source


def _baked(source: str, name: str) -> np.ndarray:
    body = re.search(rf"const double {name}\[(\d+)\] = \{{(.*?)\}};", source, re.S)
    assert body, name
    values = np.array([float(v) for v in body.group(2).replace("\n", " ").split(",")])
    assert values.size == int(body.group(1))
    return values


def test_sampler_source_bakes_in_controls_and_start_bit_for_bit():
    rng = np.random.default_rng(5)
    traj = ci.Trajectory(1.7, rng.normal(size=(3, 2)), rng.normal(size=(4, 2)) * 1e3)
    header, source = sampler_source(traj, what="demo")
    np.testing.assert_array_equal(_baked(source, "ci_traj_controls"), traj.controls.ravel())
    np.testing.assert_array_equal(_baked(source, "ci_traj_start"), traj.start.ravel())
    assert "#define CI_DURATION 1.7 " in header and "#define CI_DOF 2" in header
    assert "the plan demo" in header and "the plan demo" in source


def test_sampler_source_refuses_a_spliced_trajectory():
    rng = np.random.default_rng(6)
    a = ci.Trajectory(2.0, rng.normal(size=(2, 2)), rng.normal(size=(3, 2)))
    s = a.splice(0.5, ci.Trajectory(1.0, a.state(0.5), rng.normal(size=(2, 2))))
    with pytest.raises(ci.CodegenError, match="spliced.*t = 0.5 s"):
        sampler_source(s)
