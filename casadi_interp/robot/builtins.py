"""Built-in robots and ``load_robot``: dispatch by built-in name or file extension."""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from ..errors import ModelError
from .dh import load_dh_toml
from .home import warn_home
from .joint_limits import apply_joint_limits
from .model import Robot
from .urdf import load_urdf


@dataclass(frozen=True)
class Builtin:
    """One built-in robot: a file in ``robot/data`` and, for URDF, its default chain and home."""

    file: str
    licence: str  # file in robot/data, or a note on where the numbers come from
    base: str | None = None
    tip: str | None = None
    home: tuple[float, ...] | None = None  # URDF only; a DH file states its own home
    # URDF only (a URDF has none; a DH file states its own): (joint name, a_max [rad/s^2],
    # j_max [rad/s^3]) for the joints of any chain that has them, and where they come from
    accel_jerk: tuple[tuple[str, float, float], ...] = ()
    limits_source: str = ""

    @property
    def kind(self) -> str:
        return "urdf" if self.file.endswith(".urdf") else "dh"


_HALF_PI = math.pi / 2
#: the UR5's acceleration and jerk limits: Universal Robots publish no joint acceleration limit
#: for the arm (only torques); 5 rad/s^2 is the value of their own MoveIt configuration
#: (UniversalRobots/Universal_Robots_ROS2_Driver, ur_moveit_config/config/joint_limits.yaml,
#: "chosen conservatively to work in most use cases"); no jerk limit is published either:
#: 100 rad/s^3 is MoveIt's default for a joint without one (ruckig_traj_smoothing.cpp,
#: DEFAULT_MAX_JERK)
_UR5_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
               "wrist_2_joint", "wrist_3_joint")  # fmt: skip
_UR5_LIMITS = ("a_max 5 rad/s^2: Universal Robots' ur_moveit_config joint_limits.yaml"
               " (conservative); j_max 100 rad/s^3: MoveIt's default (ruckig smoothing)")
_BUILTINS = {
    "irb120": Builtin("irb120.toml", "parameters of the paper (Tables I-III)"),
    "panda": Builtin("panda.toml", "published parameters (Franka Emika; Gaz et al. 2019)"),
    "ur5": Builtin("ur5.urdf", "LICENSE-example-robot-data", "base_link", "tool0",
                   (0.0, -_HALF_PI, _HALF_PI, -_HALF_PI, -_HALF_PI, 0.0),
                   accel_jerk=tuple((j, 5.0, 100.0) for j in _UR5_JOINTS),
                   limits_source=_UR5_LIMITS),  # fmt: skip
}


def list_robots() -> list[str]:
    """Names of the built-in robots."""
    return sorted(_BUILTINS)


def builtin_info(name: str) -> Builtin:
    """Where built-in ``name`` comes from (file, licence, default chain)."""
    try:
        return _BUILTINS[name.lower()]
    except KeyError:
        raise ModelError(f"{name!r} is not a built-in robot; built-ins: {list_robots()}") from None


def _load_builtin(key: str, base: str | None, tip: str | None) -> Robot:
    b = _BUILTINS[key]
    if b.kind == "dh" and (base is not None or tip is not None):
        raise ModelError(f"base/tip apply to URDF robots only, not to built-in {key!r}")
    with resources.as_file(resources.files(__package__) / "data" / b.file) as p:
        if b.kind == "dh":
            robot = load_dh_toml(p)
        else:
            base, tip = base or b.base, tip or b.tip
            robot = load_urdf(p, base=base, tip=tip)
            if (base, tip) == (b.base, b.tip):  # the home is for the default chain only
                home = None if b.home is None else np.array(b.home, float)
                robot = dataclasses.replace(robot, home=home)
            robot = _with_accel_jerk(robot, b)
    src = {k: v for k, v in robot.source.items() if k in ("sha256", "base", "tip")}
    src.update(kind="builtin", name=key, file=b.file, licence=b.licence)
    if b.limits_source:
        src["limits"] = b.limits_source
    return dataclasses.replace(robot, source=src)


def _known_home(robot: Robot) -> Robot:
    """A URDF file that is a built-in's own (same SHA-256), on the joints of its default chain,
    starts at the built-in's home: ``load_robot("ur5.urdf")`` and ``load_robot("ur5")`` start alike
    (the UR5's all-zeros pose has its wrist 5.5 cm below the base plane)."""
    for key, b in _BUILTINS.items():
        if b.kind != "urdf" or b.home is None or _file_sha256(b.file) != robot.source.get("sha256"):
            continue
        if robot.joint_names == _default_joints(key):  # the same joints
            return dataclasses.replace(robot, home=np.array(b.home, float))
    return robot


@functools.cache
def _file_sha256(name: str) -> str:
    """SHA-256 of a built-in's data file (read once per process)."""
    return hashlib.sha256((resources.files(__package__) / "data" / name).read_bytes()).hexdigest()


@functools.cache
def _default_joints(key: str) -> tuple[str, ...]:
    """The joint names of built-in ``key``'s default chain (loaded once per process)."""
    return _load_builtin(key, None, None).joint_names


def _with_accel_jerk(robot: Robot, b: Builtin) -> Robot:
    """``robot`` with the built-in's acceleration and jerk limits on the joints it names."""
    table = {name: (a, j) for name, a, j in b.accel_jerk}
    if not table:
        return robot
    lim = robot.limits
    a_max, j_max = np.array(lim.a_max, float), np.array(lim.j_max, float)
    for i, name in enumerate(robot.joint_names):
        if name in table:
            a_max[i], j_max[i] = table[name]
    limits = dataclasses.replace(lim, a_max=a_max, j_max=j_max)
    return dataclasses.replace(robot, limits=limits)


def load_robot(name_or_path: str | Path, base: str | None = None, tip: str | None = None,
               joint_limits: str | Path | None = None) -> Robot:  # fmt: skip
    """A built-in robot by name, a DH robot ``.toml`` file, or a URDF serial chain base→tip.

    URDF built-ins (``ur5``) take ``base``/``tip`` too; by default their documented chain.
    ``joint_limits``: a ROS-style ``joint_limits.yaml`` whose limits (position, velocity,
    acceleration, jerk, effort; by joint name) override the description's
    (:mod:`.joint_limits`). A home the arm cannot hold against gravity within τ_max, or in
    collision (itself, the floor z = 0), warns (:class:`~casadi_interp.errors.ModelWarning`)."""
    robot = _load(name_or_path, base, tip)
    robot = robot if joint_limits is None else apply_joint_limits(robot, joint_limits)
    return warn_home(robot)  # a home it cannot hold, or in collision, warns (ModelWarning)


def _load(name_or_path: str | Path, base: str | None, tip: str | None) -> Robot:
    key = str(name_or_path)
    if key.lower() in _BUILTINS and not Path(key).is_file():
        return _load_builtin(key.lower(), base, tip)
    path = Path(key)
    suffix = path.suffix.lower()
    if suffix in (".toml", ".urdf", ".xml"):
        if not path.is_file():
            raise ModelError(f"robot file {key!r} does not exist")
        if suffix == ".toml":
            if base is not None or tip is not None:
                raise ModelError("base/tip apply to URDF files only, not to DH .toml files")
            return load_dh_toml(path)
        return _known_home(load_urdf(path, base=base, tip=tip))
    raise ModelError(
        f"robot {key!r} is neither a built-in robot {list_robots()} nor a .toml/.urdf file"
    )
