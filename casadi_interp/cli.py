"""The ``casadi-interp`` command line: paper, plan, robots, inspect, codegen."""

from __future__ import annotations

import argparse
import io
import logging
import math
import re
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path

import numpy as np

PROG = "casadi-interp"
OUTPUTS = ("result.json", "trajectory.csv", "cost.png", "joints.png", "path.png")
log = logging.getLogger(__name__)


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


def _formatter(prog):
    return argparse.RawDescriptionHelpFormatter(prog, max_help_position=34, width=100)


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    from .problem import FORMULATIONS, SMOOTHNESS
    from .solvers import list_solvers
    from .target import EULER_SEQS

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

    sp = add("paper", "the paper's IRB-120 example (Table IV, T = 2 s from rest): summary and"
             " figures")  # fmt: skip
    out_args(sp, "paper_out")

    sp = add("plan", "plan a trajectory from a problem file and/or flags (flags override the"
             " file)", "Plan a trajectory. Give a problem file (TOML, see api.md) and/or flags;"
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
    o.add_argument(
        "--rpy",
        nargs=3,
        type=float,
        metavar=("R", "P", "Y"),
        help="roll, pitch, yaw [rad, or deg with --deg]; R = Rz(Y) Ry(P) Rx(R)",
    )
    o.add_argument(
        "--euler",
        nargs=3,
        type=float,
        metavar=("A", "B", "C"),
        help="Euler angles [rad, or deg with --deg] in the order of --euler-seq",
    )
    o.add_argument(
        "--quat",
        nargs=4,
        type=float,
        metavar=("W", "X", "Y", "Z"),
        help="unit quaternion (w, x, y, z) [-]",
    )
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
    g.add_argument("--duration", type=float, metavar="T", help="duration T [s]")
    g.add_argument("--q0", nargs="+", type=float, metavar="Q",
                   help="start joint positions, one per joint [rad, or deg with --deg; m for"
                   " prismatic joints] (default 0; start velocities etc. 0)")  # fmt: skip
    g.add_argument(
        "--deg", action="store_true", help="the command line's angles are in degrees (deg, deg/s)"
    )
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
        help="NLP solver (default ipopt): " + ", ".join(list_solvers()),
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
    sp = add("inspect", "a robot's DH table, joint limits (deg and SI), masses and model"
             " warnings")  # fmt: skip
    sp.add_argument("robot", metavar="ROBOT", help="built-in name, DH .toml or .urdf file")
    sp.add_argument("--base", metavar="LINK", help="URDF base link")
    sp.add_argument("--tip", metavar="LINK", help="URDF tip link")

    sp = add("codegen", "plan a problem file and write C sources, header and Makefile of its"
             " planner/sampler")  # fmt: skip
    sp.add_argument("problem", metavar="PROBLEM.toml", help="problem file (TOML)")
    sp.add_argument("--out", metavar="DIR", required=True, help="output folder")
    return p


# ---- progress and logging -----------------------------------------------------------------
class Status:
    """One overwritten status line on stderr, only when stderr is a terminal."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.on = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()

    def __call__(self, msg: str) -> None:
        if self.on:
            self.stream.write(f"\r\033[K{PROG}: {msg}")
            self.stream.flush()

    def clear(self) -> None:
        if self.on:
            self.stream.write("\r\033[K")
            self.stream.flush()


class _LineFormatter(logging.Formatter):
    def format(self, record):
        return f"{PROG}: {record.levelname.lower()}: {' '.join(record.getMessage().split())}"


def _logging(verbose: bool):
    """Library log records on stderr, one line each; returns an undo function."""
    h = logging.StreamHandler(sys.stderr)
    h.setFormatter(logging.Formatter("%(name)s: %(levelname)s: %(message)s") if verbose
                   else _LineFormatter())  # fmt: skip
    lg = logging.getLogger("casadi_interp")
    level = lg.level
    lg.addHandler(h)
    lg.setLevel(logging.DEBUG if verbose else logging.WARNING)

    def undo():
        lg.removeHandler(h)
        lg.setLevel(level)

    return undo


# ---- outputs ------------------------------------------------------------------------------
def sample_times(duration: float, rate: float) -> np.ndarray:
    """0, 1/rate, 2/rate, … and exactly T as the last row [s]."""
    if not (math.isfinite(rate) and rate > 0):
        raise UsageError(f"--rate: {rate!r} must be a finite number > 0 [Hz]")
    n = int(math.floor(duration * rate + 1e-9))
    if n > 10_000_000:
        raise UsageError(f"--rate: {rate:g} Hz over {duration:g} s gives {n} rows; lower it")
    t = np.arange(n + 1) / rate
    if duration - t[-1] > 1e-9 / rate:
        t = np.append(t, duration)
    t[-1] = duration
    return t


def trajectory_csv(result, rate: float = 1000.0) -> str:
    """CSV text: t, then q, q̇, q̈ and τ of every joint, at ``rate`` Hz including t = T."""
    traj, robot = result.trajectory, result.robot
    t = sample_times(traj.duration, rate)
    m = traj.dof
    lin = [j.kind != "revolute" for j in robot.joints]
    cols = ["t [s]"]
    for sym, unit in (("q", ""), ("qd", "/s"), ("qdd", "/s^2")):
        cols += [f"{sym}{j + 1} [{'m' if lin[j] else 'rad'}{unit}]" for j in range(m)]
    cols += [f"tau{j + 1} [{'N' if lin[j] else 'N m'}]" for j in range(m)]
    data = np.column_stack(
        [t, traj.position(t), traj.velocity(t), traj.acceleration(t), traj.torques(t)]
    )
    buf = io.StringIO()
    buf.write(",".join(cols) + "\n")
    np.savetxt(buf, data, fmt="%.17g", delimiter=",")
    return buf.getvalue()


def write_outputs(result, out_dir: str | Path, rate: float = 1000.0, status=None) -> list[Path]:
    """Every output file, each written atomically; everything is rendered before the first
    write, so a failure leaves the folder as it was."""
    from .plots import figure_bytes
    from .results import atomic_write

    status = status or (lambda msg: None)
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        from .errors import InputError

        raise InputError(f"--out {str(out)!r} exists and is not a folder")
    status("writing trajectory.csv …")
    files = {"trajectory.csv": trajectory_csv(result, rate)}
    status("drawing figures …")
    files.update(figure_bytes(result))
    status("writing outputs …")
    result.save(out / "result.json")
    for name, data in files.items():
        atomic_write(out / name, data)
    return [out / name for name in OUTPUTS]


# ---- commands -----------------------------------------------------------------------------
def _plan(robot, target, duration, kwargs, verbose, status):
    from .planner import Planner

    opts = {k: kwargs[k] for k in ("order", "intervals", "formulation", "constraint_points",
                                   "solver", "smoothness") if k in kwargs}  # fmt: skip
    status(f"building the NLP and solver for {robot.name} …")
    planner = Planner(robot, verbose=verbose, **opts)
    status(f"solving (T = {duration:g} s) …")
    return planner.plan(target, duration, q0=kwargs.get("q0"), start=kwargs.get("start"))


def _report(result, files) -> None:
    print(result.summary())
    pos = result.robot.fk(result.trajectory.knots[-1, 0])[:3, 3]
    T = result.trajectory.duration
    print(f"flange at T = {T:g} s: {np.array2string(pos, precision=5)} m, target"
          f" {np.array2string(result.target.position, precision=5)} m")  # fmt: skip
    if files:
        print("wrote: " + ", ".join(str(f) for f in files))


def cmd_paper(args, status) -> int:
    from .robots import load_robot
    from .target import paper_target

    robot = load_robot("irb120")
    print("paper example: IRB-120, Table IV target (errata item 4: R = Rx Ry Rz), T = 2 s from"
          " rest, order 4, 6 intervals")  # fmt: skip
    sample_times(2.0, args.rate)  # bad --rate fails before planning
    res = _plan(robot, paper_target(), 2.0, {}, args.verbose, status)
    files = write_outputs(res, args.out, args.rate, status)
    status.clear()
    _report(res, files)
    return 0


def _overrides(args) -> dict:
    o: dict = {}
    if args.robot is not None:
        o["robot"] = args.robot
    for k in ("base", "tip", "duration", "order", "intervals", "solver", "formulation",
              "constraint_points", "smoothness"):  # fmt: skip
        v = getattr(args, k)
        if v is not None:
            o[k] = v
    if args.deg:
        o["angle_unit"] = "deg"
    t = {}
    for k in ("position", "rpy", "euler", "quat", "euler_seq", "linear_velocity",
              "angular_velocity"):  # fmt: skip
        v = getattr(args, k)
        if v is not None:
            t[k] = v
    if t:
        o["target"] = t
    if args.q0 is not None:
        o["start"] = {"q": args.q0}
    return o


def cmd_plan(args, status) -> int:
    from .problem_file import load_problem

    if args.problem is None:
        missing = [f for f in ("robot", "position", "duration") if getattr(args, f) is None]
        if missing:
            raise UsageError(
                "plan needs a PROBLEM.toml, or at least "
                + ", ".join("--" + f for f in missing)
                + " on the command line"
            )
    if args.out is not None:
        sample_times(1.0, args.rate)
    prob = load_problem(args.problem, _overrides(args))
    res = _plan(prob.robot, prob.target, prob.duration, dict(prob.plan_kwargs), args.verbose,
                status)  # fmt: skip
    files = write_outputs(res, args.out, args.rate, status) if args.out else []
    status.clear()
    _report(res, files)
    return 0


def cmd_robots(args, status) -> int:
    from .robots import list_robots, load_robot

    for name in list_robots():
        r = load_robot(name)
        kinds = sorted({j.kind for j in r.joints})
        conv = f", {r.dh_convention} DH" if r.dh_convention else ""
        mass = sum(li.mass for li in r.links)
        print(f"{name}\t{r.dof} joints ({'/'.join(kinds)}{conv}), moving mass {mass:.3g} kg")
    return 0


def _fmt(x: float, k: float = 1.0, nd: int = 4) -> str:
    return "inf" if not np.isfinite(x) else f"{x * k:.{nd}g}"


def cmd_inspect(args, status) -> int:
    from .robots import load_robot

    robot = load_robot(args.robot, base=args.base, tip=args.tip)
    src = robot.source.get("kind", "?")
    where = robot.source.get("path") or robot.source.get("name", "")
    mass = sum(li.mass for li in robot.links)
    print(f"robot {robot.name!r}: {robot.dof} joints, source {src} {where}".rstrip())
    print(f"gravity [m/s^2]: {robot.gravity.tolist()}; moving mass {mass:.4g} kg")
    T0 = robot.fk(np.zeros(robot.dof))
    print(f"flange at q = 0: position {np.round(T0[:3, 3], 4).tolist()} m")
    deg = 180 / math.pi
    if robot.dh:
        print(f"\nDH table ({robot.dh_convention} convention; revolute: theta = q + offset,"
              " prismatic: d = d + q)")  # fmt: skip
        print(f"  {'joint':<6}{'type':<11}{'d [m]':>9}{'a [m]':>9}{'alpha [deg]':>13}"
              f"{'offset [deg]':>14}")  # fmt: skip
        for i, r in enumerate(robot.dh):
            print(f"  {i + 1:<6}{r.kind:<11}{r.d:>9.4f}{r.a:>9.4f}{r.alpha * deg:>13.3f}"
                  f"{r.offset * deg:>14.3f}")  # fmt: skip
    lim = robot.limits
    extra = [f for f in ("a_max", "j_max") if np.any(np.isfinite(getattr(lim, f)))]
    print("\njoint limits (revolute joints in deg and rad; prismatic joints in m, m/s, N)")
    hdr = (f"  {'joint':<6}{'name':<21}{'q range [deg]':>18}{'v_max [deg/s]':>15}"
           f"{'tau_max [N m]':>15}{'q range [rad]':>20}{'v_max [rad/s]':>15}")  # fmt: skip
    for f in extra:
        hdr += f"{f + (' [rad/s^2]' if f == 'a_max' else ' [rad/s^3]'):>18}"
    print(hdr)
    for i, j in enumerate(robot.joints):
        k, rev = (deg, True) if j.kind == "revolute" else (1.0, False)
        rd = f"[{_fmt(lim.q_min[i], k)}, {_fmt(lim.q_max[i], k)}]" if rev else "-"
        rr = f"[{_fmt(lim.q_min[i])}, {_fmt(lim.q_max[i])}]"
        line = (f"  {i + 1:<6}{j.name[:20]:<21}{rd:>18}{_fmt(lim.v_max[i], k) if rev else '-':>15}"
                f"{_fmt(lim.tau_max[i]):>15}{rr:>20}{_fmt(lim.v_max[i]):>15}")  # fmt: skip
        for f in extra:
            line += f"{_fmt(getattr(lim, f)[i]):>18}"
        print(line + ("" if rev else "  (prismatic)"))
    if robot.dh:  # Table III style: in each link's DH frame
        rows = [(f"link{i + 1}", r.mass, np.asarray(r.com, float), np.asarray(r.inertia, float))
                for i, r in enumerate(robot.dh)]  # fmt: skip
        frame = "DH frame"
    else:
        rows = [(li.name, li.mass, li.com, li.inertia) for li in robot.links]
        frame = "body frame"
    print(f"\nlinks (centre of mass in the link's {frame}; inertia about the centre of mass)")
    print(f"  {'link':<20}{'mass [kg]':>10}  {'com [m]':<26}principal moments [kg m^2]")
    for name, m, com, inertia in rows:
        ev = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
        print(f"  {name[:19]:<20}{m:>10.4g}  {str(np.round(com, 4).tolist()):<26}"
              f"{np.round(ev, 6).tolist()}")  # fmt: skip
    model_log = logging.getLogger("casadi_interp.model")
    level = model_log.level
    model_log.setLevel(logging.ERROR)  # printed below; not again on stderr
    try:
        warnings = robot.check()
    finally:
        model_log.setLevel(level)
    print(f"\nmodel warnings ({len(warnings)}):" if warnings else "\nmodel warnings: none")
    for w in warnings:
        print(f"  - {w}")
    return 0


def cmd_codegen(args, status) -> int:
    from .errors import CodegenError
    from .problem_file import load_problem

    try:
        from . import codegen
    except ImportError as e:
        raise CodegenError(
            f"code generation is not available: casadi_interp.codegen cannot be imported ({e})"
        ) from e
    if not hasattr(codegen, "generate"):
        raise CodegenError("code generation is not available: casadi_interp.codegen has no"
                           " generate()")  # fmt: skip
    prob = load_problem(args.problem)
    res = _plan(prob.robot, prob.target, prob.duration, dict(prob.plan_kwargs), args.verbose,
                status)  # fmt: skip
    status(f"generating C into {args.out} …")
    codegen.generate(res, args.out)
    status.clear()
    print(res.summary())
    print(f"wrote C sources, header and Makefile to {args.out}")
    return 0


COMMANDS = {"paper": cmd_paper, "plan": cmd_plan, "robots": cmd_robots, "inspect": cmd_inspect,
            "codegen": cmd_codegen}  # fmt: skip


def _one_line(e: BaseException) -> str:
    msg = " ".join(str(e).split()) or type(e).__name__
    return f"{PROG}: error: {msg}"


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (0 ok, 1 error, 2 usage)."""
    from .errors import CasadiInterpError

    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # --help, --version, usage errors
        return e.code if isinstance(e.code, int) else (0 if e.code is None else 2)
    verbose = bool(getattr(args, "verbose", False))
    args.verbose = verbose
    undo_logging = _logging(verbose)
    status = Status()
    try:
        return COMMANDS[args.command](args, status)
    except UsageError as e:
        status.clear()
        hint = f" (see '{PROG} {args.command} --help')"
        print(_one_line(e) + hint, file=sys.stderr)
        return 2
    except (CasadiInterpError, OSError) as e:
        status.clear()
        if verbose:
            traceback.print_exc()
        if isinstance(e, OSError) and e.filename:
            e = OSError(f"{e.filename}: {e.strerror}")
        print(_one_line(e), file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        status.clear()
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except Exception as e:  # a bug: still one line unless --verbose
        status.clear()
        if verbose:
            traceback.print_exc()
        print(f"{PROG}: error: internal error: {type(e).__name__}: {' '.join(str(e).split())}"
              " (run with --verbose for the traceback)", file=sys.stderr)  # fmt: skip
        return 1
    finally:
        undo_logging()


if __name__ == "__main__":
    raise SystemExit(main())
