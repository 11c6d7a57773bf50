"""The ctypes binding of the C planner (casadi_interp/solvers/cplan_ctypes.py) against the
header it binds (templates/casadi_interp_plan.h.in): every structure's fields in order with
their C types, the return codes and the no-dense-check flag (the calls themselves run in
test_solvers_cplan*.py and test_solvers_native.py, on compiled libraries)."""

from __future__ import annotations

import ctypes
import re
from importlib import resources

import pytest

from casadi_interp.solvers import cplan_ctypes as cc

HEADER = (resources.files("casadi_interp.solvers") / "templates"
          / "casadi_interp_plan.h.in").read_text()  # fmt: skip
C_TYPES = {"int": ctypes.c_int, "double": ctypes.c_double}


def _struct(name: str) -> list[tuple[str, str, str]]:
    """(C type, field, array size or "") of ``typedef struct {...} name;`` in the header."""
    body = re.search(r"typedef struct \{([^{}]*)\} " + name + ";", HEADER)
    assert body, name
    text = re.sub(r"/\*.*?\*/", "", body.group(1), flags=re.S)
    out = []
    for decl in filter(None, (d.strip() for d in text.split(";"))):
        m = re.fullmatch(r"(\w+)\s*(\*?)\s*(\w+)(?:\[(.*)\])?", decl)
        assert m, decl
        out.append((m.group(1) + m.group(2), m.group(3), m.group(4) or ""))
    return out


def _fields(struct) -> list[tuple[str, type]]:
    return list(struct._fields_)


@pytest.mark.parametrize("name, struct", [("ci_target", cc.CTarget), ("ci_plan_info", cc.CInfo)])
def test_structures_are_the_headers(name, struct):
    header = _struct(name)
    assert [f for _, f, _ in header] == [f for f, _ in _fields(struct)]
    for (ctype, _, size), (_, t) in zip(header, _fields(struct)):
        want = C_TYPES[ctype]
        assert t == (want * int(size) if size else want)
    assert [f for _, f, _ in _struct("ci_plan_info")] == [n for n, _ in cc.INFO_FIELDS]


def test_trace_row_and_trace_are_the_headers():
    header = _struct("ci_plan_trace_row")
    row = cc.trace_row_type(12)
    assert [f for _, f, _ in header] == [*cc.TRACE_FIELDS, "x"] == [f for f, _ in _fields(row)]
    for (ctype, _, size), (_, t) in zip(header, _fields(row)):
        assert t == (ctypes.c_double * 12 if size else C_TYPES[ctype])
    trace = _struct("ci_plan_trace")
    assert [f for _, f, _ in trace] == [f for f, _ in _fields(cc.CTrace)]
    assert trace[0][0] == "ci_plan_trace_row*" and cc.CTrace._fields_[0][1] is ctypes.c_void_p


def test_codes_and_flag_are_the_headers():
    codes = {int(v): k for k, v in re.findall(r"#define CI_PLAN_(\w+) (\d+)\s+/\*", HEADER)
             if k not in ("P_START", "NO_DENSE_CHECK")}  # fmt: skip
    assert sorted(codes) == sorted(cc.CODES) == list(range(8))
    for code, name in codes.items():  # the C name and the Python text say the same thing
        words = cc.CODES[code].replace(" ", "_").upper()
        assert set(name.split("_")) & set(words.split("_")), (name, cc.CODES[code])
    flag = re.search(r"#define CI_PLAN_NO_DENSE_CHECK (\d+)", HEADER)
    assert flag and int(flag.group(1)) == cc.NO_DENSE_CHECK
