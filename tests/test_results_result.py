"""result: the lazy clearance mapping and the attempt records."""

from __future__ import annotations

import copy
import json
import pickle

import numpy as np

import casadi_interp as ci
from casadi_interp.results.result import LazyMapping, _frozen


def test_lazy_mapping_computes_once_on_first_read_and_acts_as_its_dict():
    made = []
    m = LazyMapping(lambda: made.append(1) or {"a": 1.0, "b": 2.0})
    assert _frozen(m) is m and made == []
    assert m == {"a": 1.0, "b": 2.0} and made == [1]
    assert list(m) == ["a", "b"] and m["b"] == 2.0 and len(m) == 2 and made == [1]
    assert repr(m) == "{'a': 1.0, 'b': 2.0}"
    assert pickle.loads(pickle.dumps(m)) == {"a": 1.0, "b": 2.0}
    assert copy.deepcopy(m) == m


def test_attempt_records_name_their_solver_and_round_trip(tmp_path):
    """Every record of a solver attempt names the engine that ran it ("sqp" for stage 1 and
    the reach SQP); it survives save/load, and a file written before the field existed loads
    with solver "" ."""
    robot = ci.load_robot("irb120")
    res = ci.plan(robot, ci.paper_target(), 2.0, q0=np.zeros(6))
    assert [a.solver for a in res.attempts][:2] == ["sqp", "sqp"], res.attempts
    res.save(tmp_path / "r.json")
    back = ci.load_result(tmp_path / "r.json")
    assert [a.solver for a in back.attempts] == [a.solver for a in res.attempts]
    d = json.loads((tmp_path / "r.json").read_text())
    for a in d["attempts"]:
        del a["solver"]
    (tmp_path / "old.json").write_text(json.dumps(d))
    old = ci.load_result(tmp_path / "old.json")
    assert [a.solver for a in old.attempts] == [""] * len(res.attempts)
