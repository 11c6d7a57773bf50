"""casadi_interp: task-space goal → smooth, limit-respecting joint trajectory (CasADi + Ipopt)."""

from __future__ import annotations

import importlib
from typing import Any

# collision and symbolic serve Robot.collision_model and Robot.symbolic (through robot.hooks)
from . import collision, symbolic  # noqa: F401
from .batch.feasibility import feasibility_map
from .batch.front import plan_many
from .check.verify import Violation
from .collision import Box, Capsule, CollisionViolation, Plane, Sphere, StartCollisionError
from .errors import (
    CasadiInterpError,
    CodegenError,
    InfeasibleError,
    InputError,
    ModelError,
    ModelWarning,
    PlanningError,
    SolverError,
    TargetError,
    UnitsWarning,
    UnreachableError,
)
from .motion.segments import SegmentedTrajectory
from .motion.trajectory import Trajectory
from .nlp.problem import Problem
from .nlp.spec import ProblemSpec
from .planning.planner import Planner, plan
from .results.replan import splice
from .results.result import AttemptRecord, PlanResult, load_result
from .robot import (
    CollisionShape,
    DHJoint,
    Joint,
    Limits,
    LinkInertia,
    Robot,
    list_robots,
    load_dh_toml,
    load_robot,
    load_urdf,
    robot_from_dh,
)
from .solvers import SolveReport, list_solvers
from .task.paper import paper_target
from .task.paths import KeepAxis, LinePath, MaxTcpAcceleration, MaxTcpSpeed, TcpBox
from .task.target import JointTarget, Target, Waypoint

__version__ = "0.1.0"

#: heavy or optional submodules, imported on first attribute access (PEP 562)
_LAZY = ("codegen", "plots")

__all__ = [
    "codegen",
    "plots",
    "AttemptRecord",
    "CasadiInterpError",
    "CodegenError",
    "CollisionShape",
    "DHJoint",
    "InfeasibleError",
    "InputError",
    "Joint",
    "Limits",
    "LinkInertia",
    "ModelError",
    "ModelWarning",
    "StartCollisionError",
    "CollisionViolation",
    "PlanningError",
    "Robot",
    "SolveReport",
    "SolverError",
    "TargetError",
    "UnreachableError",
    "UnitsWarning",
    "PlanResult",
    "Planner",
    "Problem",
    "ProblemSpec",
    "Target",
    "JointTarget",
    "Waypoint",
    "LinePath",
    "KeepAxis",
    "MaxTcpSpeed",
    "MaxTcpAcceleration",
    "TcpBox",
    "Plane",
    "Sphere",
    "Box",
    "Capsule",
    "Trajectory",
    "SegmentedTrajectory",
    "splice",
    "Violation",
    "list_robots",
    "list_solvers",
    "load_result",
    "feasibility_map",
    "load_urdf",
    "paper_target",
    "plan",
    "plan_many",
    "load_dh_toml",
    "load_robot",
    "robot_from_dh",
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
