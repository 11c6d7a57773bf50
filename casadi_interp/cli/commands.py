"""The ``paper`` and ``plan`` commands, and the table of every command (the others live in
``cmd_*.py``); thin: they call the API and :mod:`casadi_interp.results.export`."""

from __future__ import annotations

import logging
import math

from ..errors import PlanningError
from ..problem_file.load import load_problem
from ..results.export import write_outputs
from ..results.replan import splice
from ..results.result import load_result
from ..robot import load_robot
from ..task.paper import paper_target
from ..task.target import Waypoint
from ..viewer import scene_html
from .cmd_batch import cmd_batch, cmd_reachmap, parse_grid
from .cmd_codegen import cmd_cache, cmd_codegen
from .cmd_robots import cmd_inspect, cmd_robots
from .parser import UsageError
from .progress import Progress, Status
from .run_plan import check_rate, plan_with_status, print_report

#: Status, Progress and parse_grid are re-exported: they lived here before the split
__all__ = ["COMMANDS", "FLAG_NAMES", "Progress", "Status", "parse_grid"]

log = logging.getLogger("casadi_interp.cli")

#: problem-file keys → the flags that set them, so messages name what the user typed
FLAG_NAMES = {"robot": "--robot", "base": "--base", "tip": "--tip", "duration": "--duration",
              "order": "--order", "intervals": "--intervals", "solver": "--solver",
              "formulation": "--formulation", "constraint_points": "--constraint-points",
              "smoothness": "--smoothness", "start.q": "--q0",
              **{f"target.{k}": "--" + k.replace("_", "-")
                 for k in ("position", "rpy", "euler", "quat", "euler_seq", "linear_velocity",
                           "angular_velocity", "axis")}, "end": "--end"}  # fmt: skip


def cmd_paper(args, status) -> int:
    robot = load_robot("irb120")
    print("paper example: IRB-120, Table IV target (errata item 4: R = Rx Ry Rz), T = 2 s from"
          " rest, order 4, 6 intervals")  # fmt: skip
    check_rate(args.rate)  # bad --rate fails before planning
    res = _plan_keeping_failures(robot, paper_target(), 2.0, {}, args, status)
    files = _write(res, args, status, {})
    status.clear()
    print_report(res, files)
    return 0


def _write(res, args, status, kwargs, shift: float = 0.0) -> list:
    """The files of --out: scene.html always (the plan's via-points, moved by ``shift`` [s]
    for a spliced plan, and its workspace drawn); --no-figures / --html-only leave out the
    figures / everything but scene.html and result.json."""
    status("drawing the 3-D scene …")
    via = [Waypoint(w.time + shift, w.target) for w in kwargs.get("via", ())]
    page = scene_html(res, via=via, obstacles=kwargs.get("obstacles", ()),
                      floor=kwargs.get("floor", False), radii=kwargs.get("radii"))  # fmt: skip
    return write_outputs(res, args.out, args.rate, status,
                         figures=not (args.no_figures or args.html_only), csv=not args.html_only,
                         pages={"scene.html": page})  # fmt: skip


def _plan_keeping_failures(robot, target, duration, kwargs, args, status, shift=0.0):
    """The plan; a failed one (PlanningError) with --out still writes its result.json
    (``"success": false``) and the figures of its best attempt before the error is reported."""
    try:
        return plan_with_status(robot, target, duration, kwargs, args.verbose, status)
    except PlanningError as e:
        if args.out is not None and e.result is not None:
            files = _write(e.result, args, status, kwargs, shift=shift)
            status.clear()
            log.warning("the plan failed; wrote %s", ", ".join(str(f) for f in files))
        raise


def _overrides(args) -> dict:
    o: dict = {}
    if args.robot is not None:
        o["robot"] = args.robot
    for k in ("base", "tip", "duration", "order", "intervals", "solver", "formulation",
              "constraint_points", "smoothness", "end"):  # fmt: skip
        v = getattr(args, k)
        if v is not None:
            o[k] = v
    if args.deg:
        o["angle_unit"] = "deg"
    t = {}
    for k in ("position", "rpy", "euler", "quat", "euler_seq", "linear_velocity",
              "angular_velocity", "axis"):  # fmt: skip
        v = getattr(args, k)
        if v is not None:
            t[k] = v
    if t:
        o["target"] = t
    if args.q0 is not None:
        o["start"] = {"q": args.q0}
    cons = path_flags(args)
    if cons:
        o["constraints"] = cons
    return o


def path_flags(args) -> list[dict]:
    """--line-path (with --hold-orientation), --max-tcp-speed, --max-tcp-acceleration as
    [[constraints]] tables (added to the problem file's)."""
    out: list[dict] = []
    hold = getattr(args, "hold_orientation", None)
    if args.line_path is not None:
        line: dict = {"kind": "line_path", "tolerance": args.line_path}
        if hold is not None:
            line.update(orientation="hold", orientation_tolerance=hold)
        out.append(line)
    elif hold is not None:
        raise UsageError("--hold-orientation needs --line-path TOL")
    if args.max_tcp_speed is not None:
        out.append({"kind": "max_tcp_speed", "v": args.max_tcp_speed})
    if args.max_tcp_acceleration is not None:
        out.append({"kind": "max_tcp_acceleration", "a": args.max_tcp_acceleration})
    return out


def _replan_start(args):
    """--from/--at: the old plan and its state at --at, or (None, None)."""
    if (args.from_result is None) != (args.at is None):
        given, missing = ("--from", "--at") if args.at is None else ("--at", "--from")
        raise UsageError(f"{given} needs {missing} (re-plan from RESULT.json at T0 s)")
    if args.from_result is None:
        return None, None
    old = load_result(args.from_result)
    T = old.trajectory.duration
    if not (math.isfinite(args.at) and 0 < args.at < T):
        raise UsageError(f"--at: {args.at:g} s is outside (0, {T:g}) s, the duration of the"
                         f" plan in {args.from_result}")  # fmt: skip
    if args.q0 is not None:
        raise UsageError("--q0 and --from exclude each other: --from starts from the old plan")
    return old, old.trajectory.state(args.at)


def cmd_plan(args, status) -> int:
    old, start = _replan_start(args)
    if args.problem is None:
        missing = [f for f in ("robot", "position", "duration") if getattr(args, f) is None]
        if missing:
            raise UsageError(
                "plan needs a PROBLEM.toml, or at least "
                + ", ".join("--" + f for f in missing)
                + " on the command line"
            )
    if args.out is not None:
        check_rate(args.rate)
    prob = load_problem(args.problem, _overrides(args), FLAG_NAMES)
    kwargs = dict(prob.plan_kwargs)
    if old is not None:
        if old.robot.fingerprint != prob.robot.fingerprint:
            raise UsageError(f"--from: {args.from_result} is a plan for robot {old.robot.name!r},"
                             f" the problem is for {prob.robot.name!r} (fingerprints differ)")
        kwargs.pop("q0", None)
        kwargs["start"] = start
    res = _plan_keeping_failures(prob.robot, prob.target, prob.duration, kwargs, args, status,
                                 shift=args.at or 0.0)
    if old is not None:
        res = splice(old, args.at, res)
    files = _write(res, args, status, kwargs, shift=args.at or 0.0) if args.out else []
    status.clear()
    print_report(res, files)
    return 0


COMMANDS = {"paper": cmd_paper, "plan": cmd_plan, "robots": cmd_robots, "inspect": cmd_inspect,
            "codegen": cmd_codegen, "cache": cmd_cache, "batch": cmd_batch,
            "reachmap": cmd_reachmap}  # fmt: skip
