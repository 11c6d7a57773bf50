"""``generate``: write a plan as a self-contained C folder (sampler, robot functions, NLP)."""

from __future__ import annotations

import tempfile
from pathlib import Path

from .._util import atomic_write
from ..compiled.build import NLPSOL_SOLVERS
from ..compiled.compiler import CFLAGS
from ..compiled.lift import nlp_functions, write_c
from ..errors import CodegenError, InputError
from ..motion.segments import SegmentedTrajectory
from ..nlp.problem import Problem
from ..nlp.spec import ProblemSpec
from .cplan import plan_sources
from .sampler import sampler_source, template


def _writable(out: Path) -> None:
    try:
        out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=out):
            pass
    except OSError as e:
        raise CodegenError(f"output directory {str(out)!r} is not writable ({e.strerror})") from e


def _task(result):
    """The plan's task beyond the paper's goal (a TaskSpec, or its text in a loaded result),
    None for the classic full pose-and-twist target."""
    spec = (result.extras or {}).get("final_spec") or {}
    return spec.get("task") if isinstance(spec, dict) else None


def task_family(task) -> str:
    """The task's families in words: "position-only goal, 2 via-points, end = smooth", …"""
    if task is None:
        return "full pose-and-twist target"
    if isinstance(task, str):  # a loaded result keeps the spec's text
        return task
    g = task.goals[0]
    kind = {"full": "full pose", "position": "position-only", "axis": "axis",
            "joint": "joint-space"}.get(g.kind, g.kind)  # fmt: skip
    free = [n for n, on in (("linear twist", g.linear), ("angular twist", g.angular)) if not on]
    parts = [f"{kind} goal" + (f" ({', '.join(free)} free)" if free and g.kind != "joint" else "")]
    if g.position_tol or g.orientation_tol:
        parts.append("goal tolerances")
    if len(task.goals) > 1:
        parts.append(f"{len(task.goals) - 1} via-point(s)")
    if task.end != "free":
        parts.append(f"end = {task.end!r}")
    if task.collision is not None:
        parts.append("workspace (obstacles/floor/self-collision)")
    if getattr(task, "paths", None) is not None:
        parts.append("path constraints (" + ", ".join(k[0] for k in task.paths.key) + ")")
    return ", ".join(parts)


def generate(result, out_dir, planner: bool = False) -> list[Path]:
    """Write the plan ``result`` as C to ``out_dir`` (see docs/api.md "Generated C"): for every
    plan the sampler ``casadi_interp_traj.{h,c}`` (piecewise-polynomial replay), the robot's
    FK/Jacobian/RNEA ``casadi_interp_robot.{h,c}``, a ``Makefile`` and ``plan.json``; for the
    plan held in memory also the NLP's derivative functions ``casadi_interp_nlp.{h,c}`` (the
    one NLP of its task; a task plan loaded from a file has only its task's text: none).
    With ``planner``: also the planner itself as C99, ``casadi_interp_plan.{h,c}`` and its
    CasADi-generated functions ``casadi_interp_plan_fns.{h,c}`` for the plan's task (every
    task of reach/jerk, order >= 3: :mod:`.cplan`; CodegenError, before anything is written,
    otherwise). Every file is written atomically. Returns the paths written."""
    if isinstance(result.trajectory, SegmentedTrajectory):
        sampler_source(result.trajectory)  # refuses (CodegenError) before touching out_dir
    task = _task(result)
    plan_texts = plan_sources(result) if planner else {}  # refuses before writing anything
    out = Path(out_dir)
    _writable(out)
    robot, info = result.robot, dict(result.problem)
    spec_fields = {k: v for k, v in ((result.extras or {}).get("final_spec") or {
        f: info[f] for f in ("order", "intervals", "formulation", "constraint_points", "smoothness")
    }).items() if k != "task"}  # fmt: skip
    solver = info.get("solver", "ipopt")
    what = f"for robot {robot.name!r} (T = {result.trajectory.duration:g} s)"
    header, source = sampler_source(result.trajectory, what)
    nlp = not isinstance(task, str)  # a loaded result keeps its task as text only
    texts = {"casadi_interp_traj.h": header, "casadi_interp_traj.c": source,
             "Makefile": template("Makefile").format(
                 nlp_flags=" ".join(CFLAGS),
                 nlp_lib=" libcasadi_interp_nlp.so" if nlp else "")}  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        sym = robot.symbolic
        paths = write_c([sym["fk"], sym["jacobian"], sym["inverse_dynamics"]], Path(tmp),
                         "casadi_interp_robot", header=True)  # fmt: skip
        if nlp:  # the one NLP of every task (a loaded task plan: its text cannot rebuild it)
            problem = Problem(robot, ProblemSpec(**spec_fields, task=task))
            funcs = nlp_functions(problem, solver if solver in NLPSOL_SOLVERS else "ipopt")
            paths += write_c(funcs.values(), Path(tmp), "casadi_interp_nlp", header=True)
        texts.update({f.name: f.read_text() for f in paths})
    texts.update(plan_texts)
    written = []
    try:
        for name, text in texts.items():
            atomic_write(out / name, text)
            written.append(out / name)
        result.save(out / "plan.json")
    except (InputError, OSError) as e:
        raise CodegenError(f"output directory {str(out)!r}: cannot write ({e})") from e
    return [*written, out / "plan.json"]
