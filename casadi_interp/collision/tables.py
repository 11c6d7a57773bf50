"""Workspace keys of problem files: ``[[obstacles]]`` tables, floor, self-collision, clearance,
``[radii]`` and ``allowed_pairs``, validated into the keyword arguments of ``plan``."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import InputError
from ..rotation import rpy_to_matrix
from .model import link_names
from .shapes import Box, Capsule, Plane, Sphere

__all__ = ["WORKSPACE_KEYS", "OBSTACLE_FIELDS", "header_lines", "parse_workspace",
           "check_link_names", "workspace_table"]  # fmt: skip

WORKSPACE_KEYS = ("obstacles", "floor", "self_collision", "clearance", "radii", "allowed_pairs")
#: per obstacle type: (required fields, optional fields); lengths in metres, rpy in angle_unit
OBSTACLE_FIELDS = {
    "plane": (("normal",), ("offset", "exempt")),
    "sphere": (("center", "radius"), ("exempt",)),
    "box": (("center", "size"), ("rotation", "rpy", "exempt")),
    "capsule": (("a", "b", "radius"), ("exempt",)),
}
_CLASSES = {"plane": Plane, "sphere": Sphere, "box": Box, "capsule": Capsule}


def header_lines(text: str, name: str) -> list[int]:
    """Line numbers (1-based) of the ``[[name]]`` headers of a TOML text, in order."""
    pat = re.compile(rf"^\s*\[\[\s*{re.escape(name)}\s*\]\]")
    return [k + 1 for k, line in enumerate(text.splitlines()) if pat.match(line)]


def _kind(v: Any) -> str:
    return {str: "string", bool: "boolean", int: "integer", float: "float", list: "array",
            dict: "table"}.get(type(v), type(v).__name__)  # fmt: skip


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _vector(v: Any, what: str, shape: tuple[int, ...], unit: str) -> np.ndarray:
    a = np.asarray(v, dtype=object) if isinstance(v, list) else None
    if a is None or a.shape != shape or not all(_is_number(x) for x in a.reshape(-1)):
        want = f"{shape[0]} numbers" if len(shape) == 1 else f"an array of shape {shape}"
        raise InputError(f"{what}: expected {want} [{unit}], got {v!r}")
    return a.astype(float)


def _names(v: Any, what: str) -> tuple[str, ...]:
    if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
        raise InputError(f"{what}: expected an array of link names, got {v!r} ({_kind(v)})")
    return tuple(v)


def _obstacle(t: Any, where: str, angle: float, angle_unit: str):
    if not isinstance(t, Mapping):
        raise InputError(f"{where}: expected a table, got {t!r} ({_kind(t)})")
    kind = t.get("type")
    if kind not in OBSTACLE_FIELDS:
        valid = ", ".join(OBSTACLE_FIELDS)
        raise InputError(f"{where}: type {kind!r} is not known; valid: {valid}")
    need, opt = OBSTACLE_FIELDS[kind]
    keys = ("type", *need, *opt)
    bad = [k for k in t if k not in keys]
    if bad:
        raise InputError(f"{where}: unknown key(s) {', '.join(map(repr, bad))} for a {kind};"
                         f" valid keys: {', '.join(keys)}")  # fmt: skip
    missing = [k for k in need if k not in t]
    if missing:
        raise InputError(f"{where}: a {kind} needs {', '.join(map(repr, missing))}")
    kw: dict[str, Any] = {}
    for key in ("normal", "center", "size", "a", "b"):
        if key in t:
            kw[key] = _vector(t[key], f"{where}.{key}", (3,), "m")
    for key in ("radius", "offset"):
        if key in t:
            if not _is_number(t[key]):
                raise InputError(f"{where}.{key}: expected a finite number [m], got {t[key]!r}")
            if key == "radius" and t[key] < 0:
                raise InputError(f"{where}.radius: {t[key]!r} must be >= 0 [m]")
            kw[key] = float(t[key])
    if "rotation" in t and "rpy" in t:
        raise InputError(f"{where}: give the box orientation once, as rotation or as rpy")
    if "rotation" in t:
        kw["rotation"] = _vector(t["rotation"], f"{where}.rotation", (3, 3), "3x3 matrix, rows")
    if "rpy" in t:
        kw["rotation"] = rpy_to_matrix(_vector(t["rpy"], f"{where}.rpy", (3,), angle_unit) * angle)
    if "exempt" in t:
        kw["exempt"] = _names(t["exempt"], f"{where}.exempt")
    try:
        return _CLASSES[kind](**kw)
    except InputError as e:
        raise InputError(f"{where}: {e}") from e


def parse_workspace(data: Mapping[str, Any], where: str, angle: float = 1.0,
                    angle_unit: str = "rad",
                    lines: Sequence[int] = ()) -> dict[str, Any]:  # fmt: skip
    """The workspace keys of one parsed source as ``plan`` keyword arguments (SI units);
    ``lines``: the line of each ``[[obstacles]]`` header, for the messages."""
    out: dict[str, Any] = {}
    if "obstacles" in data:
        obs = data["obstacles"]
        if not isinstance(obs, list):
            raise InputError(f"{where}: obstacles must be an array of tables ([[obstacles]]),"
                             f" got {_kind(obs)}")  # fmt: skip
        out["obstacles"] = tuple(
            _obstacle(t, f"{where}: [[obstacles]] #{i + 1}"
                      + (f" (line {lines[i]})" if i < len(lines) else ""), angle, angle_unit)
            for i, t in enumerate(obs)
        )  # fmt: skip
    for key in ("floor", "self_collision"):
        if key in data:
            if not isinstance(data[key], bool):
                raise InputError(f"{where}: {key}: expected true or false, got {data[key]!r}")
            out[key] = data[key]
    if "clearance" in data:
        c = data["clearance"]
        if not _is_number(c) or c < 0:
            raise InputError(f"{where}: clearance: {c!r} must be a finite number >= 0 [m]")
        out["clearance"] = float(c)
    if "radii" in data:
        radii = data["radii"]
        if not isinstance(radii, Mapping):
            raise InputError(f"{where}: [radii] must be a table {{link = radius [m]}},"
                             f" got {_kind(radii)}")  # fmt: skip
        for link, r in radii.items():
            if not _is_number(r) or r < 0:
                raise InputError(f"{where}: radii.{link}: {r!r} must be a finite number >= 0 [m]")
        out["radii"] = {str(k): float(v) for k, v in radii.items()}
    if "allowed_pairs" in data:
        pairs = data["allowed_pairs"]
        ok = isinstance(pairs, list) and all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(x, str) for x in p)
            for p in pairs
        )
        if not ok:
            raise InputError(f"{where}: allowed_pairs: expected an array of [link, link] pairs,"
                             f" got {pairs!r}")  # fmt: skip
        out["allowed_pairs"] = tuple(tuple(p) for p in pairs)
    return out


def _obstacle_table(ob: Any) -> dict[str, Any]:
    """One obstacle as a ``[[obstacles]]`` table (the inverse of :func:`_obstacle`)."""
    kind = next(k for k, c in _CLASSES.items() if isinstance(ob, c))
    need, opt = OBSTACLE_FIELDS[kind]
    t: dict[str, Any] = {"type": kind}
    for key in (*need, *opt):
        if key == "rpy" or not hasattr(ob, key):
            continue
        v = getattr(ob, key)
        t[key] = list(v) if key == "exempt" else np.asarray(v, float).tolist()
    if not t.get("exempt"):
        t.pop("exempt", None)
    return t


def workspace_table(kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The workspace keyword arguments of ``plan`` (obstacles, floor, …) as the problem-file
    tables :func:`parse_workspace` reads back (result.json's ``workspace``)."""
    out: dict[str, Any] = {}
    for key, v in kwargs.items():
        if key == "obstacles":
            out[key] = [_obstacle_table(ob) for ob in v]
        elif key == "radii":
            out[key] = {str(k): float(r) for k, r in dict(v).items()}
        elif key == "allowed_pairs":
            out[key] = [list(pair) for pair in v]
        elif key in WORKSPACE_KEYS:
            out[key] = v
    return out


def check_link_names(robot, kwargs: Mapping[str, Any], where: Mapping[str, str]) -> None:
    """InputError naming the field when radii, allowed_pairs or an obstacle's exempt list
    names a link the robot does not have; ``where[key]``: the source of each key."""
    valid = link_names(robot)

    def bad(names, what: str, src: str) -> None:
        unknown = [n for n in names if n not in valid]
        if unknown:
            raise InputError(f"{src}: {what}: unknown link name(s) {unknown};"
                             f" valid: {', '.join(valid)}")  # fmt: skip

    bad(kwargs.get("radii", {}), "radii", where.get("radii", ""))
    for k, pair in enumerate(kwargs.get("allowed_pairs", ())):
        bad(pair, f"allowed_pairs[{k}]", where.get("allowed_pairs", ""))
    for k, ob in enumerate(kwargs.get("obstacles", ())):
        bad(ob.exempt, f"[[obstacles]] #{k + 1} exempt", where.get("obstacles", ""))
