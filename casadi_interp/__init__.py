"""casadi_interp: task-space goal → smooth, limit-respecting joint trajectory (CasADi + Ipopt)."""

from . import codegen, plots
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
from .planner import Planner, PlanResult, plan
from .problem import Problem, ProblemSpec
from .results import load_result
from .robots import list_robots, load_robot
from .solvers import list_solvers
from .target import Target, paper_target
from .trajectory import Trajectory
from .urdf import load_urdf
from .verify import Violation

__version__ = "0.1.0"

__all__ = [
    "codegen",
    "plots",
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
    "PlanResult",
    "Planner",
    "Problem",
    "ProblemSpec",
    "Target",
    "Trajectory",
    "Violation",
    "list_robots",
    "list_solvers",
    "load_result",
    "load_urdf",
    "paper_target",
    "plan",
    "load_dh_toml",
    "load_robot",
    "robot_from_dh",
]
