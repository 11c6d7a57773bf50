"""casadi_interp: task-space goal → smooth, limit-respecting joint trajectory (CasADi + Ipopt)."""

from .dh import DHJoint, load_dh_toml, robot_from_dh
from .errors import (
    CasadiInterpError,
    CodegenError,
    InfeasibleError,
    InputError,
    ModelError,
    PlanningError,
    SolverError,
    TargetError,
)
from .model import Joint, Limits, LinkInertia, Robot
from .robots import list_robots, load_robot

__version__ = "0.1.0"

__all__ = [
    "CasadiInterpError",
    "CodegenError",
    "DHJoint",
    "InfeasibleError",
    "InputError",
    "Joint",
    "Limits",
    "LinkInertia",
    "ModelError",
    "PlanningError",
    "Robot",
    "SolverError",
    "TargetError",
    "list_robots",
    "load_dh_toml",
    "load_robot",
    "robot_from_dh",
]
