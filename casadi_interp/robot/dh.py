"""Denavit–Hartenberg tables (standard and modified/Craig) and the DH robot TOML file."""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .._util import as_array, check_angles, read_toml
from ..errors import ModelError
from .model import Joint, Limits, LinkInertia, Robot

CONVENTIONS = ("standard", "modified")
ANGLE_UNITS = ("deg", "rad")


def rot_x(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


@dataclass(frozen=True)
class DHJoint:
    """One DH row, SI units. Revolute: θ = q + offset; prismatic: θ = offset, d = d + q.

    Standard (distal): A = Rz(θ) Tz(d) Tx(a) Rx(α). Modified (Craig): A = Rx(α) Tx(a) Rz(θ) Tz(d),
    with α and a those of the previous axis. ``com``/``inertia`` are in the link's DH frame {i};
    ``radius`` [m] (optional) is the link's collision capsule radius.
    """

    d: float
    a: float
    alpha: float
    offset: float = 0.0
    kind: str = "revolute"
    q_min: float = -math.pi
    q_max: float = math.pi
    v_max: float = math.inf
    tau_max: float = math.inf
    a_max: float = math.inf
    j_max: float = math.inf
    mass: float = 0.0
    com: Any = field(default=(0.0, 0.0, 0.0))
    inertia: Any = field(default=((0.0, 0, 0), (0, 0.0, 0), (0, 0, 0.0)))
    name: str = ""
    radius: float | None = None  # collision capsule radius of the link [m]; not kinematics

    def split(self, convention: str) -> tuple[np.ndarray, np.ndarray]:
        """(pre, post): A(q) = pre · motion(q) · post (motion about/along z)."""
        if convention == "standard":
            if self.kind == "revolute":
                return rot_z(self.offset), trans(z=self.d) @ trans(x=self.a) @ rot_x(self.alpha)
            return rot_z(self.offset) @ trans(z=self.d), trans(x=self.a) @ rot_x(self.alpha)
        pre = rot_x(self.alpha) @ trans(x=self.a) @ rot_z(self.offset) @ trans(z=self.d)
        return pre, np.eye(4)


def _dh_row(j: DHJoint | Mapping[str, Any], i: int) -> DHJoint:
    if isinstance(j, DHJoint):
        return j
    valid = [f.name for f in fields(DHJoint)]
    if not isinstance(j, Mapping):
        raise ModelError(f"joints[{i}]: expected a DHJoint or a mapping, got {j!r}")
    _unknown(j.keys(), valid, f"joints[{i}]")
    missing = [k for k in ("d", "a", "alpha") if k not in j]
    if missing:
        raise ModelError(f"joints[{i}]: missing key(s) {missing}; valid keys: {sorted(valid)}")
    return DHJoint(**j)


def robot_from_dh(
    name: str,
    joints: Sequence[DHJoint | Mapping[str, Any]],
    convention: str = "standard",
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    base: Any = None,
    tool: Any = None,
    source: dict | None = None,
    home: Any = None,
) -> Robot:
    """A :class:`Robot` from a DH table (SI units: m, rad); ``home`` (dof,) [rad or m]."""
    if convention not in CONVENTIONS:
        raise ModelError(f"convention: {convention!r} is not known; valid: {CONVENTIONS}")
    rows = [_dh_row(j, i) for i, j in enumerate(joints)]
    if not rows:
        raise ModelError(f"robot {name!r}: the DH table has no joints")
    base = np.eye(4) if base is None else as_array(base, (4, 4), "base", ModelError)
    tool = np.eye(4) if tool is None else as_array(tool, (4, 4), "tool", ModelError)
    chain, links = [], []
    post_prev = np.eye(4)
    for i, r in enumerate(rows):
        jname = r.name or f"joint{i + 1}"
        for key in ("d", "a", "alpha", "offset"):
            v = getattr(r, key)
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float, np.number))
                or not (math.isfinite(v))
            ):
                raise ModelError(f"joints[{i}] ({jname!r}): {key} = {v!r} must be a finite number")
        pre, post = r.split(convention)
        chain.append(Joint(jname, r.kind, post_prev @ pre, np.array([0.0, 0.0, 1.0])))
        li = LinkInertia(r.mass, r.com, r.inertia, name=f"link{i + 1}")
        links.append(li.transformed(post))  # DH frame {i} = body frame · post
        r_ok = r.radius is None or (
            not isinstance(r.radius, bool) and isinstance(r.radius, (int, float, np.number))
            and math.isfinite(r.radius) and r.radius >= 0
        )  # fmt: skip
        if not r_ok:
            raise ModelError(
                f"joints[{i}] ({jname!r}): radius = {r.radius!r} must be a finite number >= 0 [m]"
            )
        post_prev = post
    names = tuple(j.name for j in chain)
    radii = tuple(r.radius for r in rows) if any(r.radius is not None for r in rows) else ()
    lim = Limits(
        q_min=np.array([r.q_min for r in rows], float),
        q_max=np.array([r.q_max for r in rows], float),
        v_max=np.array([r.v_max for r in rows], float),
        tau_max=np.array([r.tau_max for r in rows], float),
        a_max=np.array([r.a_max for r in rows], float),
        j_max=np.array([r.j_max for r in rows], float),
        names=names,
    )
    return Robot(
        name=name,
        joints=tuple(chain),
        links=tuple(links),
        limits=lim,
        gravity=np.asarray(gravity, float),
        base=base,
        tool=post_prev @ tool,
        source=source or {"kind": "dh"},
        dh=tuple(rows),
        dh_convention=convention,
        home=home,
        collision_radii=radii,
    )


TOP_KEYS = {"name", "convention", "angle_unit", "gravity", "base", "tool", "home", "joints"}
JOINT_KEYS = {
    "name", "type", "d", "a", "alpha", "offset", "q_min", "q_max", "v_max", "tau_max",
    "a_max", "j_max", "mass", "com", "inertia", "radius",
}  # fmt: skip
JOINT_REQUIRED = ("d", "a", "alpha", "q_min", "q_max", "v_max", "tau_max")
ANGLE_KEYS = ("alpha", "offset")
MAX_JOINTS = 10_000  # a robot file from a stranger with more is refused before building


def _unknown(keys, valid, where: str) -> None:
    bad = sorted(set(keys) - set(valid))
    if bad:
        raise ModelError(f"{where}: unknown key(s) {bad}; valid keys: {sorted(valid)}")


def _num(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ModelError(f"{where}: expected a number, got {value!r}")
    return float(value)


def robot_from_toml_dict(data: Mapping[str, Any], where: str = "robot file") -> Robot:
    """Build a robot from the parsed DH TOML (schema in docs/api.md)."""
    _unknown(data.keys(), TOP_KEYS, where)
    for key in ("name", "joints"):
        if key not in data:
            raise ModelError(f"{where}: missing key {key!r}; valid keys: {sorted(TOP_KEYS)}")
    unit = data.get("angle_unit", "rad")
    if unit not in ANGLE_UNITS:
        raise ModelError(f"{where}: angle_unit {unit!r} is not known; valid: {ANGLE_UNITS}")
    if data.get("convention", "standard") not in CONVENTIONS:
        raise ModelError(
            f"{where}: convention {data['convention']!r} is not known; valid: {CONVENTIONS}"
        )
    k = math.pi / 180 if unit == "deg" else 1.0
    rows = []
    joints = data["joints"]
    if not isinstance(joints, list) or not joints:
        raise ModelError(f"{where}: 'joints' must be a non-empty array of tables ([[joints]])")
    if len(joints) > MAX_JOINTS:
        raise ModelError(f"{where}: {len(joints)} [[joints]] is beyond the {MAX_JOINTS} a robot"
                         " file may have")  # fmt: skip
    for i, j in enumerate(joints):
        jw = f"{where}: joints[{i}]"
        if not isinstance(j, Mapping):
            raise ModelError(f"{jw}: expected a table, got {j!r}")
        _unknown(j.keys(), JOINT_KEYS, jw)
        for key in JOINT_REQUIRED:
            if key not in j:
                raise ModelError(f"{jw}: missing key {key!r}; required: {list(JOINT_REQUIRED)}")
        kind = j.get("type", "revolute")
        if kind not in ("revolute", "prismatic"):
            raise ModelError(f"{jw}.type: {kind!r} is not valid; valid: revolute, prismatic")
        kq = k if kind == "revolute" else 1.0  # prismatic positions/speeds are metres
        vals = {key: _num(j[key], f"{jw}.{key}") for key in j if key not in ("name", "type")
                and key not in ("com", "inertia")}  # fmt: skip
        for key in ANGLE_KEYS:
            if key in vals:
                vals[key] *= k
        if vals.get("radius", 0.0) < 0:
            raise ModelError(f"{jw}.radius: {vals['radius']!r} must be >= 0 [m] (capsule radius)")
        if kind == "revolute" and k == 1.0:  # the units rule (_util): two turns for ranges
            for key in ("q_min", "q_max"):
                if key in vals:
                    check_angles([vals[key]], f"{jw}.{key} =", 'set angle_unit = "deg"', turns=2)
        for key in ("q_min", "q_max", "v_max", "a_max", "j_max"):
            if key in vals:
                vals[key] *= kq
        try:
            rows.append(
                DHJoint(
                    kind=kind,
                    name=str(j.get("name", "")),
                    com=j.get("com", (0.0, 0.0, 0.0)),
                    inertia=j.get("inertia", np.zeros((3, 3))),
                    **vals,
                )
            )
        except ModelError as e:  # the row's own check: name the file too
            raise ModelError(f"{where}: {e}") from e
    home = None
    if "home" in data:
        h = data["home"]
        if not isinstance(h, list) or len(h) != len(rows):
            raise ModelError(f"{where}: home must be an array of {len(rows)} numbers, got {h!r}")
        home = [
            _num(v, f"{where}: home[{i}]") * (k if r.kind == "revolute" else 1.0)
            for i, (v, r) in enumerate(zip(h, rows))
        ]
    try:
        return robot_from_dh(
            str(data["name"]),
            rows,
            home=home,
            convention=data.get("convention", "standard"),
            gravity=data.get("gravity", (0.0, 0.0, -9.81)),
            base=data.get("base"),
            tool=data.get("tool"),
            source={"kind": "dh"},
        )
    except ModelError as e:  # the model's checks (limits, base, gravity, ...): name the file
        raise ModelError(f"{where}: {e}") from e


def load_dh_toml(path: str | Path) -> Robot:
    """Read a DH robot TOML file (see docs/api.md)."""
    p = Path(path)
    data, text = read_toml(p, "robot file", ModelError)
    robot = robot_from_toml_dict(data, where=f"robot file {p.name!r}")
    return dataclasses.replace(
        robot, source={**robot.source, "path": str(p.resolve()), "sha256": _sha(text)}
    )


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode()).hexdigest()
