"""The ``casadi-interp`` argument parser (argparse; no library imports beyond names)."""

from __future__ import annotations

import argparse
import re

from .. import __version__
from ..nlp.spec import FORMULATIONS, SMOOTHNESS
from ..results.export import OUTPUTS
from ..solvers import list_solvers
from ..task.orientation import EULER_SEQS

PROG = "casadi-interp"


class UsageError(Exception):
    """Bad command-line usage (exit status 2)."""


# ---- argument parsing ---------------------------------------------------------------------
class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error message (exit status 2) instead of usage + message, and
    negative numbers in exponent form (-1.5e-3) taken as values, not as options."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def error(self, message: str):
        sub = self.prog[len(PROG) :].strip()
        hint = f"{PROG} {sub} --help" if sub else f"{PROG} --help"
        self.exit(2, f"{PROG}: error: {message} (see '{hint}')\n")


def _duration(text: str):
    if text == "min":
        return text
    try:
        return float(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f'{text!r} is not a number of seconds or "min"') from e


def _formatter(prog):
    return argparse.RawDescriptionHelpFormatter(prog, max_help_position=34, width=100)


def _add_rpy(group) -> None:
    group.add_argument("--rpy", nargs=3, type=float, metavar=("R", "P", "Y"),
                       help="roll, pitch, yaw [rad, or deg with --deg]; R = Rz(Y) Ry(P) Rx(R)")


def _add_quat(group) -> None:
    group.add_argument("--quat", nargs=4, type=float, metavar=("W", "X", "Y", "Z"),
                       help="unit quaternion (w, x, y, z) [-]")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=PROG,
        formatter_class=_formatter,
        description="Smooth, limit-respecting joint trajectories for robot manipulators from a"
        " task-space goal (pose and twist at t = T). SI units throughout (m, rad, s, N m);"
        " degrees only where a flag says so.",
        epilog="examples:\n"
        f"  {PROG} paper --out paper_out\n"
        f"  {PROG} plan examples/irb120_table4.toml --out out\n"
        f"  {PROG} plan --robot irb120 --position 0.3 0.1 0.4 --rpy 180 0 0 --deg"
        " --duration 2\n"
        f"  {PROG} inspect irb120\n\n"
        "exit status: 0 success, 1 error (bad input, planning failed), 2 usage error",
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    p.add_argument("-v", "--verbose", action="store_true",
                   help="solver log, debug messages and tracebacks on errors")  # fmt: skip
    # accepted after the subcommand too; SUPPRESS keeps the sub-parser from resetting it
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("-v", "--verbose", action="store_true", default=argparse.SUPPRESS,
                        help="solver log, debug messages and tracebacks on errors")  # fmt: skip
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def add(name, help_, desc=None):
        return sub.add_parser(name, help=help_, description=desc or help_, parents=[common],
                              formatter_class=_formatter)  # fmt: skip

    def out_args(sp, default=None):
        d = f" (default: {default})" if default else " (default: write nothing)"
        sp.add_argument("--out", metavar="DIR", default=default,
                        help="folder for " + ", ".join(OUTPUTS) + d)  # fmt: skip
        sp.add_argument("--rate", metavar="HZ", type=float, default=1000.0,
                        help="sampling rate of trajectory.csv [Hz] (default: 1000)")  # fmt: skip
        sp.add_argument("--no-figures", action="store_true",
                        help="with --out: skip the figures and the animation (PNG, GIF)")
        sp.add_argument("--html-only", action="store_true",
                        help="with --out: write only scene.html (the interactive 3-D scene)"
                        " and result.json")  # fmt: skip

    sp = add("paper", "the paper's IRB-120 example (Table IV, T = 2 s from rest): summary and"
             " figures")  # fmt: skip
    out_args(sp, "paper_out")

    sp = add("plan", "plan a trajectory from a problem file and/or flags (flags override the"
             " file)", "Plan a trajectory. Give a problem file (TOML, see docs/api.md) and/or"
             " flags;"
             " flags override the file's values. Angles are in rad (rad/s) unless --deg is"
             " given, which applies to the angles on the command line only (--rpy, --euler,"
             " --q0 of revolute joints, --angular-velocity); a file's own angle_unit applies to"
             " the file.")  # fmt: skip
    sp.add_argument("problem", nargs="?", metavar="PROBLEM.toml", help="problem file (TOML)")
    out_args(sp)
    g = sp.add_argument_group("robot")
    g.add_argument(
        "--robot",
        metavar="NAME|PATH",
        help="built-in robot name (see 'robots') or a DH .toml / .urdf file",
    )
    g.add_argument("--base", metavar="LINK", help="URDF base link of the chain")
    g.add_argument("--tip", metavar="LINK", help="URDF tip (flange) link of the chain")
    g = sp.add_argument_group("target at t = T (base frame)")
    g.add_argument("--position", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="flange position [m]")  # fmt: skip
    o = g.add_mutually_exclusive_group()
    _add_rpy(o)
    o.add_argument(
        "--euler",
        nargs=3,
        type=float,
        metavar=("A", "B", "C"),
        help="Euler angles [rad, or deg with --deg] in the order of --euler-seq",
    )
    _add_quat(o)
    o.add_argument("--axis", nargs=3, type=float, metavar=("X", "Y", "Z"),
                   help="instead of an orientation: the flange tool axis (the file's tool_axis,"
                   " default z) points along this base-frame direction [-], free rotation about"
                   " it")  # fmt: skip
    g.add_argument("--euler-seq", choices=EULER_SEQS, metavar="SEQ",
                   help="Euler sequence: upper case intrinsic (XYZ: R = Rx(A) Ry(B) Rz(C)), lower"
                   " case extrinsic (default: the file's, else XYZ)")  # fmt: skip
    g.add_argument("--linear-velocity", nargs=3, type=float, metavar=("VX", "VY", "VZ"),
                   help="flange linear velocity [m/s] (default 0)")  # fmt: skip
    g.add_argument(
        "--angular-velocity",
        nargs=3,
        type=float,
        metavar=("WX", "WY", "WZ"),
        help="flange angular velocity [rad/s, or deg/s with --deg] (default 0)",
    )
    g = sp.add_argument_group("start and timing")
    g.add_argument("--duration", type=_duration, metavar="T",
                   help='duration T [s], or "min" (the shortest feasible)')  # fmt: skip
    g.add_argument("--end", choices=("free", "smooth"),
                   help="free: pose and twist at T only (default); smooth: also q̈(T) = … = 0")
    g.add_argument("--from", dest="from_result", metavar="RESULT.json",
                   help="re-plan from mid-motion: start from this plan's state at --at and write"
                   " the spliced plan (old until --at, then the new one)")  # fmt: skip
    g.add_argument("--at", type=float, metavar="T0",
                   help="the time [s] of --from's plan to re-plan from, in (0, its duration)")
    g.add_argument("--q0", nargs="+", type=float, metavar="Q",
                   help="start joint positions, one per joint [rad, or deg with --deg; m for"
                   " prismatic joints] (default: the robot home; start speeds etc. 0)")  # fmt: skip
    g.add_argument(
        "--deg", action="store_true", help="the command line's angles are in degrees (deg, deg/s)"
    )
    g = sp.add_argument_group("task-space path (the whole motion, checked densely)")
    g.add_argument("--line-path", type=float, metavar="TOL",
                   help="the TCP stays within TOL [m] of the straight segments start -> via-points"
                   " -> target")  # fmt: skip
    g.add_argument("--hold-orientation", type=float, metavar="ANG",
                   help="with --line-path: the orientation stays within ANG [rad, or deg with"
                   " --deg] of the start's")  # fmt: skip
    g.add_argument("--max-tcp-speed", type=float, metavar="V", help="|v_TCP| <= V [m/s]")
    g.add_argument("--max-tcp-acceleration", type=float, metavar="A",
                   help="|a_TCP| <= A [m/s^2]")  # fmt: skip
    g = sp.add_argument_group("planner")
    g.add_argument(
        "--order",
        type=int,
        metavar="N",
        help="chain order n: the control is q^(n) (default 4, jounce)",
    )
    g.add_argument(
        "--intervals", type=int, metavar="K", help="number of control intervals k >= n (default 6)"
    )
    g.add_argument(
        "--solver",
        choices=list_solvers(),
        help="NLP solver (default auto: the dense SQP, then Ipopt, then IK seeds): "
        + ", ".join(list_solvers()),
    )
    g.add_argument("--formulation", choices=FORMULATIONS,
                   help="reach: target as hard constraint, smoothest path (default); paper:"
                   " minimise eq. (12) only")  # fmt: skip
    g.add_argument(
        "--constraint-points",
        type=int,
        metavar="P",
        help="limit-enforcement points per interval besides the knots (default 3)",
    )
    g.add_argument(
        "--smoothness",
        choices=SMOOTHNESS,
        help="measure minimised by the reach formulation (default jerk)",
    )

    add("robots", "list the built-in robots")
    sp = add("inspect", "a robot's DH table, joint limits (deg and SI), masses, model"
             " warnings and collision model")  # fmt: skip
    sp.add_argument("robot", metavar="ROBOT", help="built-in name, DH .toml or .urdf file")
    sp.add_argument("--base", metavar="LINK", help="URDF base link")
    sp.add_argument("--tip", metavar="LINK", help="URDF tip link")

    def parallel(sp):
        g = sp.add_mutually_exclusive_group()
        g.add_argument(
            "--workers",
            type=int,
            metavar="N",
            help="plan on N local worker processes (default: in this process)",
        )
        g.add_argument("--scheduler", metavar="ADDRESS",
                       help="plan on a Dask cluster, e.g. tcp://host:8786 (pip install"
                       " 'casadi-interp[distributed]')")  # fmt: skip

    sp = add("batch", "plan many targets from a CSV or JSON-lines file (resumable)",
             "Plan every target of TARGETS: CSV with a header, or JSON lines with the same keys:"
             " x,y,z [m]; roll,pitch,yaw (R = Rz(yaw) Ry(pitch) Rx(roll)) [rad, or deg with"
             " --deg] or qw,qx,qy,qz; optional vx,vy,vz [m/s], wx,wy,wz [rad/s, or deg/s with"
             " --deg], duration [s]. Writes DIR/summary.csv (one row per target), DIR/batch.json"
             " and DIR/feasibility.png. Re-run with the same --out after an interruption: only"
             " the missing rows are planned. Exit status 0 when the batch ran, whatever the"
             " targets' outcomes.")  # fmt: skip
    sp.add_argument("targets", metavar="TARGETS", help="targets file (.csv, or .jsonl)")
    sp.add_argument("--out", metavar="DIR", required=True, help="output folder")
    parallel(sp)
    sp.add_argument(
        "--robot",
        metavar="NAME|PATH",
        default="irb120",
        help="built-in robot name or DH .toml / .urdf file (default: irb120)",
    )
    sp.add_argument(
        "--duration",
        type=float,
        default=2.0,
        metavar="T",
        help="duration T [s] of rows without a duration (default: 2)",
    )
    sp.add_argument(
        "--deg", action="store_true", help="roll, pitch, yaw [deg] and wx, wy, wz [deg/s]"
    )
    sp.add_argument(
        "--keep-results", action="store_true", help="also write DIR/results/<index>.json per target"
    )
    sp.add_argument(
        "--force", action="store_true", help="replace the outputs of another batch in DIR"
    )

    sp = add("reachmap", "plan a grid of positions at one orientation: where it works and what"
             " binds", "Plan every position of a grid at a fixed orientation (zero twist) from"
             " the robot's home; draw per cell success or the binding limit and the plan time"
             " (a 2-D slice per z and a 3-D scatter) into DIR/reachmap.png and"
             " DIR/reachmap.csv, and every cell into the interactive 3-D scene"
             " DIR/reachmap.html (a click on a target shows its outcome).")  # fmt: skip
    sp.add_argument(
        "--robot",
        metavar="NAME|PATH",
        default="irb120",
        help="built-in robot name or DH .toml / .urdf file (default: irb120)",
    )
    o = sp.add_mutually_exclusive_group(required=True)
    _add_rpy(o)
    _add_quat(o)
    sp.add_argument("--deg", action="store_true", help="--rpy in degrees")
    sp.add_argument("--duration", type=float, required=True, metavar="T", help="duration [s]")
    sp.add_argument(
        "--grid",
        required=True,
        metavar="X0:X1:DX,Y0:Y1:DY,Z",
        help="positions [m], ends included; z a value or Z0:Z1:DZ",
    )
    sp.add_argument("--out", metavar="DIR", required=True, help="output folder")
    parallel(sp)

    sp = add("codegen", "plan a problem file and write C sources, header and Makefile of its"
             " planner/sampler")  # fmt: skip
    sp.add_argument("problem", metavar="PROBLEM.toml", help="problem file (TOML)")
    sp.add_argument("--out", metavar="DIR", required=True, help="output folder")
    sp.add_argument("--planner", action="store_true",
                    help="also write the planner itself as C99 (casadi_interp_plan.h/.c:"
                         " ci_plan_p plans the problem's task on its parameter vector,"
                         " ci_plan any full pose-and-twist target)")  # fmt: skip

    sp = add("cache", "the compiled-planner cache: where it is and how big (info), or empty it"
             " (clear)", "The cache of compiled NLPs (codegen=True): $CASADI_INTERP_CACHE, else"
             " ~/.cache/casadi_interp (see docs/api.md). 'clear' removes only the entries the"
             " cache made.")  # fmt: skip
    sp.add_argument("action", choices=("info", "clear"), help="info: location, entries, size;"
                    " clear: remove the entries")  # fmt: skip
    return p
