"""The C planner for an exported plan (``generate(..., planner=True)``): what it plans
(:func:`refuse_unsupported`), its sources (:func:`casadi_interp.solvers.cplan.planner_sources`),
and :func:`reference_plan` / :func:`reference_case`, the same rule run in Python (the
agreement tests' reference)."""

from __future__ import annotations

import numpy as np

from ..errors import CodegenError
from ..motion.trajectory import Trajectory
from ..nlp import rules
from ..nlp.spec import ProblemSpec
from ..planning import seed
from ..planning.attempt import Case
from ..planning.inputs import make_case
from ..solvers import native
from ..solvers.cplan import planner_sources


def refuse_unsupported(result) -> ProblemSpec:
    """The reach spec of ``result`` with its task, or CodegenError for what the C planner does
    not plan: other formulations or objectives, order < 3, a task plan loaded from a file
    (only its task's text is kept)."""
    info = dict(result.problem or {})
    fields = {f: info[f] for f in ("order", "intervals", "formulation", "constraint_points",
                                   "smoothness") if f in info}  # fmt: skip
    final = (result.extras or {}).get("final_spec") or {}
    task = final.get("task") if isinstance(final, dict) else None
    if isinstance(task, str):
        raise CodegenError(f"codegen --planner: this plan was loaded from a file and keeps only"
                           f" its task's text ({task}); plan it again to export its C planner")
    spec = ProblemSpec(**fields, task=task)
    if not native.supported(spec):
        raise CodegenError(f"codegen --planner: formulation {spec.formulation!r}, smoothness"
                           f" {spec.smoothness!r}, order {spec.order}; the C planner plans"
                           " reach/jerk with order >= 3 only")  # fmt: skip
    return spec


def plan_sources(result) -> dict[str, str]:
    """File name -> text of the C planner for ``result``'s robot and structure."""
    return planner_sources(result.robot, refuse_unsupported(result))


def task_case(planner, target, duration: float, start, **task) -> Case:
    """The :class:`~casadi_interp.planning.attempt.Case` ``planner.plan(target, duration,
    start=start, **task)`` plans (``task``: via, end, obstacles, floor, self_collision,
    clearance, radii, allowed_pairs, constraints)."""
    kw = {"via": (), "end": "free", "obstacles": (), "floor": False, "self_collision": False,
          "clearance": 0.01, "radii": None, "allowed_pairs": (), "constraints": ()} | task
    return make_case(planner.robot, planner.spec, planner.intervals is not None, target,
                     duration, None, np.asarray(start, float), kw["via"], kw["end"],
                     kw["obstacles"], kw["floor"], kw["self_collision"], kw["clearance"],
                     kw["radii"], kw["allowed_pairs"], 10.0, kw["constraints"])  # fmt: skip


def reference_case(planner, case: Case):
    """What ci_plan_p computes for ``case``, in Python: ``planner`` (solver "sqp")'s stage 1,
    its seed and the first reach attempt, judged by verify.check — the same stopping rule as
    the C planner (no fallbacks). (ok, controls (k, m) or None when stage 1 stalled)."""
    s = case.spec
    end, loss, _, _ = planner._stage1(case)
    if loss > rules.STAGE1_STALLED:
        return False, None
    x0 = seed.steer_controls(s.order, s.intervals, case.X0, end, case.T).ravel()
    built = planner._build(s, "sqp")
    rep = built.backend.solve(x0, case.params(built))
    U = rep.x.reshape(s.intervals, -1)
    chk = case.check(Trajectory(case.T, case.X0, U, robot=planner.robot), planner.robot)
    return chk.ok, U


def reference_plan(planner, target, duration: float, start, **task):
    """:func:`reference_case` for ``planner.plan(target, duration, start=start, **task)``."""
    return reference_case(planner, task_case(planner, target, duration, start, **task))
