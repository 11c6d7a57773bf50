"""Ipopt and CasADi's sqpmethod through ``casadi.nlpsol``, on the expressions or compiled C."""

from __future__ import annotations

import contextlib
import io
import logging
import math
import time
from pathlib import Path

import casadi as ca
import numpy as np

from ..compiled.build import compiled_library
from ..errors import CodegenError
from ..nlp.hessian import gn_hessian
from .base import CPU_BUDGET_STATUS, SolveReport, budget_message

log = logging.getLogger(__name__)

@contextlib.contextmanager
def _quiet_stdout(active: bool):
    """Silence what qpOASES prints (a licence banner per instance, whatever its printLevel):
    CasADi routes its plug-ins' output through Python's sys.stdout."""
    if not active:
        yield
        return
    with contextlib.redirect_stdout(io.StringIO()):
        yield


class _Recorder(ca.Callback):
    """nlpsol iteration callback: per iterate the paper's loss (eq. 12), the NLP's objective
    and its largest constraint violation (with ``history``: ~0.25 ms per iteration), and the
    stop once the solve's CPU budget is spent."""

    def __init__(self, problem, loss_fn: ca.Function, history: bool = True):
        ca.Callback.__init__(self)
        self.problem, self.loss_fn, self.p, self.history = problem, loss_fn, None, history
        self.loss: list[float] = []
        self.objective: list[float] = []
        self.violation: list[float] = []
        self.nx, self.ng, self.np = problem.n_x, problem.lbg.size, problem.n_p
        self.deadline = math.inf  # thread CPU time [s] past which the solve stops
        self.over = False  # the last solve was stopped at its budget
        self.construct("recorder", {})

    def reset(self, p, cpu_budget: float | None = None) -> None:
        self.p, self.loss, self.objective, self.violation = p, [], [], []
        self.lbg, self.ubg = self.problem.bounds(p)
        self.deadline = math.inf if cpu_budget is None else time.thread_time() + cpu_budget
        self.over = False

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "ret"

    def get_sparsity_in(self, i):
        n = ca.nlpsol_out(i)
        size = {"f": 1, "x": self.nx, "lam_x": self.nx, "g": self.ng, "lam_g": self.ng,
                "lam_p": self.np}[n]  # fmt: skip
        return ca.Sparsity.dense(size, 1)

    def eval(self, arg):
        if self.history and self.p is not None:
            self.loss.append(float(self.loss_fn(arg[0], self.p)))
            self.objective.append(float(arg[1]))
            g = np.asarray(arg[2]).ravel()
            lb, ub = self.lbg, self.ubg
            viol = np.maximum(np.maximum(lb - g, g - ub), 0.0) if g.size else np.zeros(1)
            self.violation.append(float(viol.max()))
        if time.thread_time() > self.deadline:
            self.over = True
            return [1]
        return [0]


class NlpsolBackend:
    """Ipopt / sqpmethod through ``casadi.nlpsol`` on the problem's expressions (expanded to SX),
    or, with ``compiled=True``, on the NLP and its derivatives compiled to C (compiled.build).

    ``max_cpu_time``: the CPU seconds one solve may take (this thread's, checked by the
    iteration callback at every iterate, Ipopt's restoration phase's too; Ipopt's own option
    as well); a solve stopped there reports :data:`CPU_BUDGET_STATUS`."""

    def __init__(self, problem, name: str, *, verbose: bool = False, max_iter: int = 200,
                 max_cpu_time: float = 20.0, compiled: bool = False,
                 history: bool = False, hessian: str = "exact"):  # fmt: skip
        t0 = time.perf_counter()
        self.problem, self.name, self.compiled = problem, name, compiled
        self.max_cpu_time = max_cpu_time
        self.library: Path | None = compiled_library(problem, name) if compiled else None
        self.loss_fn = (ca.external("ci_loss", str(self.library)) if self.library
                        else problem.loss_fn)  # fmt: skip
        # always there: the CPU budget's stop (with Ipopt's own max_cpu_time alone one IRB-120
        # tight-start solve ran 23 s of wall time at a 3 s cap on a loaded VM; 3-10 s so)
        self.recorder: _Recorder = _Recorder(problem, self.loss_fn, history)
        common: dict = {"print_time": False}
        if not compiled:
            common["expand"] = True
        common["iteration_callback"] = self.recorder
        if name.startswith("ipopt"):
            ip = {"print_level": 5 if verbose else 0, "sb": "yes", "tol": 1e-10,
                  "constr_viol_tol": 1e-10, "max_iter": max_iter, "max_cpu_time": max_cpu_time,
                  "mu_strategy": "adaptive"}  # fmt: skip
            if name == "ipopt-lbfgs":
                ip["hessian_approximation"] = "limited-memory"
            opts = {**common, "ipopt": ip}
            if hessian == "gauss-newton" and name == "ipopt":
                opts["hess_lag"] = self._gn_hessian()
            self.solver = self._nlpsol("ipopt", opts)
        else:
            opts = {**common, "qpsol": "qpoases", "max_iter": max_iter,
                    "print_header": verbose, "print_iteration": verbose, "print_status": verbose,
                    "hess_lag": self._gn_hessian(),
                    # where qpOASES calls a linearisation infeasible (often only its hot start
                    # from the last working set, so it depended on the solves before), solve
                    # the ℓ1-relaxed QP instead of taking its unfinished step: without it, from
                    # a tight UR5 moving start the SQP diverged (inf_pr 1 -> 33 in 200
                    # iterations) where a fresh build planned; of the 23 plans of
                    # bench_named_engines.py the dense SQP planned, it failed 5 (1 with it)
                    "elastic_mode": True,
                    # every bound starts inactive (qpOASES' default is "lower"): from a
                    # stage-1 guess with via-points the first QP's TQ factorisation divided by
                    # zero and sqpmethod stopped after one iteration (via position and via q)
                    "qpsol_options": {"printLevel": "tabular" if verbose else "none",
                                      "error_on_fail": False,
                                      "initialStatusBounds": "inactive"}}  # fmt: skip
            if getattr(self.problem, "paths", None) is not None:  # their curvature: indefinite
                opts["convexify_strategy"] = "regularize"
            with _quiet_stdout(not verbose):
                self.solver = self._nlpsol("sqpmethod", opts)
        self.quiet = name == "sqp-gn" and not verbose
        self.build_time = time.perf_counter() - t0

    def _gn_hessian(self) -> ca.Function:
        if self.library is not None:
            return ca.external("ci_gn_hess", str(self.library))
        return gn_hessian(self.problem)

    def _nlpsol(self, plugin: str, opts: dict) -> ca.Function:
        if self.library is None:
            return ca.nlpsol("nlp", plugin, self.problem.nlp, opts)
        try:
            return ca.nlpsol("nlp", plugin, str(self.library), opts)
        except RuntimeError as e:
            raise CodegenError(f"cannot load the compiled NLP {self.library}: {e}") from e

    def solve(self, x0: np.ndarray, p: np.ndarray) -> SolveReport:
        t0 = time.perf_counter()
        self.recorder.reset(p, self.max_cpu_time)
        try:
            with _quiet_stdout(self.quiet):
                lbg, ubg = self.problem.bounds(p)
                sol = self.solver(x0=x0, p=p, lbg=lbg, ubg=ubg)
        except RuntimeError as e:  # evaluation errors (NaN) end the attempt, not the program
            log.warning("%s raised: %s", self.name, e)
            return SolveReport(x=np.asarray(x0, float), status="solver_error", solved=False,
                               iterations=0, solve_time=time.perf_counter() - t0,
                               message=str(e))  # fmt: skip
        st = self.solver.stats()
        rec = self.recorder
        status = str(st.get("return_status", ""))
        if rec.over:
            status = CPU_BUDGET_STATUS  # "User_Requested_Stop": the budget's
        over = status == CPU_BUDGET_STATUS
        return SolveReport(
            x=np.asarray(sol["x"]).ravel(), status=status,
            solved=bool(st.get("success", False)) and not over,
            iterations=int(st.get("iter_count", 0)), solve_time=time.perf_counter() - t0,
            message=budget_message(self.max_cpu_time) if over else status,
            loss_history=tuple(rec.loss), objective_history=tuple(rec.objective),
            violation_history=tuple(rec.violation),
            extras={"cpu_budget": self.max_cpu_time} if over else {},
        )
