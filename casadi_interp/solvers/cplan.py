"""The generated C planner's sources (``casadi_interp_plan.{h,c}``).

The SQP's nonlinear functions are CasADi-generated from the dense SQP back-ends' own MX graphs
(``SqpFunction.fn_mx`` / ``fn_val_mx`` with their real inputs Q, Q̇, Q̈, QG, Q̇G, GP, and
``goal_hess``; ``casadi_interp_plan_fns.{h,c}``: RNEA per point run in a loop, not unrolled), so
every task the SQP plans — goals at T and at via times, distance rows, path rows — is stated
once; the sizes, the goal rows' bounds, the distance bound, the smooth end's orders and every
SQP option are read from the back-ends; the rest — point and goal-time maps, linear rows, the
jerk quadratic, the chain rule of the rows to U, the SQP loop, the QP, stage 1, nearest turn,
steer_controls and the dense check — is the C in ``templates/``, but for the dense check's
own Newton–Euler (``ci_plan_torques``: :mod:`.cplan_dynamics`, not the NLP's graph).
Exported files: :mod:`casadi_interp.codegen`; run in this process: :mod:`.native`; the ctypes
binding of the compiled library: :mod:`.cplan_ctypes`.
"""

from __future__ import annotations

import inspect
import os
import tempfile
from importlib import resources
from pathlib import Path
from typing import cast

import casadi as ca
import daqp
import numpy as np

from .. import tolerances
from ..errors import CodegenError
from ..nlp import rules
from ..nlp.problem import Problem
from ..nlp.spec import ProblemSpec, stage1_spec
from ..task.goal import goal_params
from ..task.target import Target
from . import curvature, sqp, sqp_core
from .cplan_dynamics import torques_source
from .sqp import SqpBackend


def template(name: str) -> str:
    """The text of ``templates/<name>.in``."""
    return (resources.files(__package__) / "templates" / f"{name}.in").read_text()



def _c(v: float) -> str:
    v = float(v)
    if np.isinf(v):
        return "INFINITY" if v > 0 else "-INFINITY"
    return v.hex()

def _arr(name: str, values, shape: str) -> str:
    vals = np.asarray(values, float)
    if vals.ndim == 1:
        body = ", ".join(_c(v) for v in vals)
    else:
        body = ",\n    ".join("{" + ", ".join(_c(v) for v in row) + "}" for row in vals)
    return f"static const double {name}{shape} = {{\n    {body}}};"

def _renamed(fn: ca.Function, name: str) -> ca.Function:
    ins = [ca.MX.sym(f"i{i}", fn.sparsity_in(i)) for i in range(fn.n_in())]
    return ca.Function(name, ins, fn.call(ins))

def backends(robot, spec: ProblemSpec) -> tuple[SqpBackend, SqpBackend]:
    """The Python SQP back-ends of stage 1 (the task's "paper" problem at the knots,
    :func:`~casadi_interp.nlp.spec.stage1_spec`) and of the reach NLP, over their real
    problems: the C planner is generated from their graphs and options (``SqpBackend.opts``)."""
    return tuple(SqpBackend(Problem(robot, s))
                 for s in (stage1_spec(spec), spec))  # type: ignore[return-value]

def plan_functions(robot, spec: ProblemSpec, bes=None) -> list[ca.Function]:
    """The C planner's CasADi functions: the SQP back-ends' own stage-1 and reach functions
    (``SqpFunction.fn_mx`` / ``fn_val_mx``: (Q, Q̇, Q̈ at the points, goal states QG, Q̇G, the
    goal/obstacle/path numbers GP)), the reach goal rows' curvature (``goal_hess``), RNEA and
    FK+twist for the dense check."""
    bes = bes or backends(robot, spec)
    fns = []
    for tag, be in zip(("s1", "s2"), bes):
        fns += [_renamed(be.function.fn_mx, f"ci_plan_{tag}_nl"),
                _renamed(be.function.fn_val_mx, f"ci_plan_{tag}_val")]  # fmt: skip
    fns.append(_renamed(bes[1].function.goal_hess, "ci_plan_s2_gh"))
    if bes[1].function.path_hess is not None:  # the path rows' curvature (Newton steps)
        fns.append(_renamed(bes[1].function.path_hess, "ci_plan_s2_ph"))
    m = robot.dof
    q, qd, qdd = (ca.SX.sym(n, m) for n in ("q", "qd", "qdd"))
    fns.append(ca.Function("ci_plan_rnea", [q, qd, qdd],
                           [robot.symbolic["inverse_dynamics"](q, qd, qdd)]))  # fmt: skip
    T, tw = robot.symbolic["fk_twist"](q, qd)
    fns.append(ca.Function("ci_plan_fkt", [q, qd], [T, tw]))
    be = bes[1]
    if be.function.n_dist:  # the same distance rows at one state, for the dense check
        op = ca.SX.sym("op", be.problem.n_obstacle)
        dist, _ = be.collision.rows(robot, q, op)
        fns.append(ca.Function("ci_plan_dist", [q] + ([op] if op.numel() else []), [dist]))
    return fns

def classic(spec: ProblemSpec) -> bool:
    """The paper's full-pose task (``ci_plan`` with a ``ci_target`` exists)."""
    return spec.task is None or spec.task.classic

def describe_task(spec: ProblemSpec) -> str:
    """One line on what the C planner's task is (its header says it)."""
    t = spec.task
    if classic(spec):
        return "the classic full pose and twist at T"
    parts = [f"goal {t.goals[0].kind}"]
    if len(t.goals) > 1:
        parts.append(f"{len(t.goals) - 1} via-point(s) ("
                     + ", ".join(g.kind for g in t.goals[1:]) + ")")  # fmt: skip
    if t.end != "free":
        parts.append(f"end {t.end}")
    if t.collision is not None:
        parts.append("workspace distance rows")
    if t.paths is not None:
        parts.append("path rows (" + ", ".join(t.paths.labels()) + ")")
    return ", ".join(parts)

def layout(robot, spec: ProblemSpec) -> dict[str, int]:
    """Where ci_plan_p's p holds what (Problem.parameters/Problem.unpack's layout)."""
    pr = Problem(robot, spec)
    nm = spec.order * robot.dof
    return {"NP": pr.n_p, "P_GOAL": nm, "NP_GOAL": pr.n_goal, "P_VIA": nm + pr.n_goal,
            "P_T": pr.n_p - 1, "GOALS": len(pr.goals)}  # fmt: skip

_SHARED = ("tol_feas", "tol_step", "screen", "elastic_penalty", "max_backtracks",
           "screen_rounds", "screen_break", "mu_factor", "mu_floor", "armijo", "tiny_step",
           "stall_feas", "stall_window")

def _options(bes) -> list[str]:
    """The SQP's options as C, read from the back-ends' own ``sqp_core.Options``: shared by
    both stages, or per stage (iteration cap, objective stop, curvature)."""
    o1, o2 = bes[0].opts, bes[1].opts
    out = []
    for f in _SHARED:
        if getattr(o1, f) != getattr(o2, f):
            raise CodegenError(f"codegen --planner: sqp option {f} differs between stage 1"
                               f" ({getattr(o1, f)!r}) and stage 2 ({getattr(o2, f)!r}); the C"
                               " planner shares it")  # fmt: skip
        v = getattr(o1, f)
        out.append(f"#define {f.upper()} {int(v) if isinstance(v, int) else _c(v)}")
    # the row DAQP (sqp_core's QP solver) ignores: |row · R⁻¹|² below its zero_tol
    zero_tol = inspect.signature(daqp.solve).parameters["zero_tol"].default
    out.append(f"#define ZERO_TOL {_c(zero_tol)}")
    out.append(f"#define QP_PRIMAL_TOL {_c(sqp_core.QP_PRIMAL_TOL)}")
    for name in ("TARGET_TOL", "LIMIT_RTOL", "LIMIT_ATOL", "START_TOL", "KNOT_TOL",
                 "ROTATION_TOL"):  # what the check and the input checks accept
        out.append(f"#define {name} {_c(getattr(tolerances, name))}")
    for name in ("STAGE1_STALLED", "STEER_REG"):  # stage 1's and the seed's
        out.append(f"#define {name} {_c(getattr(rules, name))}")
    out.append(f"#define GN_REG {_c(sqp.GN_REG)}")
    if o1.max_elastic or o2.max_elastic:
        raise CodegenError("codegen --planner: sqp option max_elastic is not in the C planner")
    for tag, o in (("S1", o1), ("S2", o2)):
        out += [f"#define {tag}_MAX_ITER {int(o.max_iter)}", f"#define {tag}_TOL_F {_c(o.tol_f)}",
                f"#define {tag}_CURVATURE {int(bool(o.curvature))}",
                f"#define {tag}_F_STALL {_c(o.f_stall)}",
                f"#define {tag}_F_STALL_NEAR {_c(o.f_stall_near)}",
                f"#define {tag}_NEAR_F {_c(o.near_f)}",
                f"#define {tag}_SOC {int(bool(o.soc))}",
                f"#define {tag}_NEWTON_FEAS {_c(o.newton_feas if o.curvature else 0.0)}"]
    out += [f"#define NRHO {len(curvature.RHO_STEPS)}",
            _arr("RHO_STEPS", curvature.RHO_STEPS, "[NRHO]")]  # fmt: skip
    return out

def _data(robot, spec: ProblemSpec, fns, bes) -> str:
    lim, m, n, k = robot.limits, robot.dof, spec.order, spec.intervals
    tmax = lim.tau_max
    x, w = rules.quadrature(n + 1)
    perturb = [rules.perturbed_guess(t, k * m) for t in range(rules.STAGE1_TRIALS)]
    sizes = {nm: max(getattr(f, f"sz_{nm}")() for f in fns) for nm in ("arg", "res", "iw", "w")}
    margin = cast(float, spec.margin)  # a float after ProblemSpec.__post_init__
    lines = [
        f"#define M {m}", f"#define N {n}", f"#define K {k}",
        f"#define CP {spec.constraint_points}", f"#define NDV {max(4, n + 1)}",
        f"#define NGL {n + 1}", f"#define NTRIALS {rules.STAGE1_TRIALS}",
        f"#define MARGIN {_c(margin)}",
        f"#define FINITE_ACC {int(bool(np.any(np.isfinite(lim.a_max))) and n >= 2)}",
        f"#define FINITE_JERK {int(bool(np.any(np.isfinite(lim.j_max))) and n >= 3)}",
        *(f"#define CI_SZ_{nm.upper()} {v}" for nm, v in sizes.items()),
        *_options(bes),
        _arr("QMIN", lim.q_min, "[M]"), _arr("QMAX", lim.q_max, "[M]"),
        _arr("VMAX", lim.v_max, "[M]"), _arr("AMAX", lim.a_max, "[M]"),
        _arr("JMAX", lim.j_max, "[M]"), _arr("TAUMAX", tmax, "[M]"),
        _arr("TAUSCALE", np.where(np.isfinite(tmax), tmax, 1.0), "[M]"),
        _arr("LIM", [np.ones(m), lim.v_max, lim.a_max, lim.j_max], "[4][M]"),
        _arr("GLX", x, "[NGL]"), _arr("GLW", w, "[NGL]"),
        _arr("PERTURB", perturb, "[NTRIALS][K * M]"),
        _arr("STEP1_MAX", bes[0].opts.step_max, "[M]"),
        "static const int REVOLUTE[M] = {"
        + ", ".join(str(int(j.kind == "revolute")) for j in robot.joints) + "};",
        *_task_data(robot, spec, bes),
    ]  # fmt: skip
    return "\n".join(lines)

def _ints(name: str, values) -> str:
    vals = [int(v) for v in values] or [0]  # C99 has no empty arrays
    return f"static const int {name}[{len(vals)}] = {{{', '.join(map(str, vals))}}};"

def _task_data(robot, spec: ProblemSpec, bes) -> list[str]:
    """The task's sizes and bounds, read from the back-ends: the goal rows' bounds
    (``SqpFunction.end_lo``/``end_hi``), the distance rows' (``rules.distance_bound``), the
    smooth end's orders (``rules.smooth_end_orders``) and, for the classic task, the fixed
    part of a full target's goal numbers."""
    b1, b2 = bes
    f1, f2 = b1.function, b2.function
    coll = b2.collision
    orders = list(rules.smooth_end_orders(spec)) if b2.end == "smooth" else []
    gp = goal_params(Target(np.zeros(3), np.eye(3), np.zeros(3), np.zeros(3)), robot.dof)
    cl = classic(spec)
    return [f"#define G {len(b2.goals)}", f"#define NGP2 {b2.problem.n_goal}",
            f"#define NE1 {f1.ne}", f"#define NE2 {f2.ne}", f"#define ND {f2.n_dist}",
            f"#define NPR {f2.n_path}", f"#define NSE {len(orders)}",
            f"#define CLASSIC {int(cl)}", f"#define NOBS {b2.problem.n_obstacle}",
            f"#define GP_OBS {b2.problem.n_goal_only}",
            f"#define CLEARANCE {_c(coll.clearance) if coll else '0.0'}",
            f"#define DIST_LO {_c(rules.distance_bound(coll.clearance)) if coll else '0.0'}",
            _ints("SMOOTH_ORDERS", orders),
            _arr("END_LO", f2.end_lo, "[NE2]"), _arr("END_HI", f2.end_hi, "[NE2]"),
            *([_arr("CLASSIC_GP", gp, "[NGP2]")] if cl else [])]  # fmt: skip

def planner_sources(robot, spec: ProblemSpec) -> dict[str, str]:
    """File name -> text of the C planner for ``robot`` and the reach/jerk ``spec``."""
    bes = backends(robot, spec)
    fns = plan_functions(robot, spec, bes)
    what = f"robot {robot.name!r}, order {spec.order}, {spec.intervals} intervals"
    subs = {"@WHAT@": what, "@DOF@": str(robot.dof), "@ORDER@": str(spec.order),
            "@K@": str(spec.intervals), "@CP@": str(spec.constraint_points),
            "@TASK@": describe_task(spec), "@CLASSIC@": str(int(classic(spec))),
            **{f"@{k}@": str(v) for k, v in layout(robot, spec).items()}}  # fmt: skip
    header = template("casadi_interp_plan.h")
    for key, val in subs.items():
        header = header.replace(key, val)
    source = (template("casadi_interp_plan.c").replace("/*@DATA@*/", _data(robot, spec, fns, bes))
              .replace("/*@TORQUES@*/", torques_source(robot)))
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator("casadi_interp_plan_fns.c", {"with_header": True})
        for f in fns:
            cg.add(f)
        cg.generate(tmp + os.sep)
        texts = {f"casadi_interp_plan_fns.{e}": (Path(tmp) / f"casadi_interp_plan_fns.{e}")
                 .read_text() for e in ("c", "h")}  # fmt: skip
    texts["casadi_interp_plan_fns.c"] = _quiet(texts["casadi_interp_plan_fns.c"])
    return {"casadi_interp_plan.h": header, "casadi_interp_plan.c": source, **texts}

_SIG = "(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem) {"

def _quiet(text: str) -> str:
    """CasADi's C with its unused parameters marked, for -Wall -Wextra -Werror."""
    mark = " (void)arg; (void)res; (void)iw; (void)w; (void)mem;"
    return text.replace(_SIG, _SIG + mark).replace("(int mem) {", "(int mem) { (void)mem;")
