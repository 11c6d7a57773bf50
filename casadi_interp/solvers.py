"""Solver back-ends over one built :class:`~casadi_interp.problem.Problem`.

Each back-end is built once per problem and solved many times: ``solve(x0, p)`` returns
(x, info) with info = status, solved flag, iterations and the paper's loss per iteration."""

from __future__ import annotations

import contextlib
import io
import logging
import time

import casadi as ca
import numpy as np

from .errors import SolverError

log = logging.getLogger(__name__)
EXPAND = True

SOLVERS = {
    "ipopt": "Ipopt, exact Hessian of the Lagrangian (default)",
    "ipopt-lbfgs": "Ipopt, limited-memory quasi-Newton Hessian (the paper's method)",
    "sqp-gn": "CasADi sqpmethod (qpOASES) with a Gauss–Newton Hessian of the objective",
    "slsqp": "SciPy SLSQP fed CasADi's exact gradients and constraint Jacobians",
}


def list_solvers() -> list[str]:
    """Names accepted by ``plan(..., solver=...)``."""
    return list(SOLVERS)


def check_solver(name: str) -> None:
    if name not in SOLVERS:
        raise SolverError(f"solver: {name!r} is not known; valid: {list_solvers()}")


@contextlib.contextmanager
def _quiet_stdout(active: bool):
    """Silence what qpOASES prints (a licence banner per instance, whatever its printLevel):
    CasADi routes its plug-ins' output through Python's sys.stdout."""
    if not active:
        yield
        return
    with contextlib.redirect_stdout(io.StringIO()):
        yield


class _LossRecorder(ca.Callback):
    """Ipopt iteration callback: the paper's loss (eq. 12) at every iterate."""

    def __init__(self, problem):
        ca.Callback.__init__(self)
        self.problem, self.p, self.history = problem, None, []
        self.nx, self.ng, self.np = problem.n_x, problem.lbg.size, problem.n_p
        self.construct("loss_recorder", {})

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
        if self.p is not None:
            self.history.append(float(self.problem.loss_fn(arg[0], self.p)))
        return [0]


def gn_hessian(problem) -> ca.Function:
    """Gauss–Newton Hessian of the Lagrangian: constraint curvature dropped; for the paper's
    least-squares loss (eq. 12) 2 JᵣᵀJᵣ (+1e-8 I, as JᵣᵀJᵣ has rank 12 of k·m), for the
    smoothness objectives their (constant) Hessian."""
    x, p, f = problem.nlp["x"], problem.nlp["p"], problem.nlp["f"]
    lam_f = ca.MX.sym("lam_f")
    lam_g = ca.MX.sym("lam_g", problem.lbg.size)
    if problem.spec.formulation == "paper":
        Jr = ca.jacobian(problem.residual, x)
        H = 2 * ca.mtimes(Jr.T, Jr) + 1e-8 * ca.DM.eye(problem.n_x)
    else:
        H = ca.hessian(f, x)[0]
    return ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [lam_f * H],
                       ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])  # fmt: skip


class NlpsolBackend:
    """Ipopt / sqpmethod through casadi.nlpsol on the problem's expressions (expanded to SX)."""

    def __init__(self, problem, solver: str, verbose: bool = False, max_iter: int = 200,
                 max_cpu_time: float = 20.0):  # fmt: skip
        t0 = time.perf_counter()
        self.problem, self.name = problem, solver
        self.recorder = _LossRecorder(problem)
        common = {"expand": EXPAND, "print_time": False, "iteration_callback": self.recorder}
        if solver.startswith("ipopt"):
            ip = {"print_level": 5 if verbose else 0, "sb": "yes", "tol": 1e-10,
                  "constr_viol_tol": 1e-10, "max_iter": max_iter, "max_cpu_time": max_cpu_time,
                  "mu_strategy": "adaptive"}  # fmt: skip
            if solver == "ipopt-lbfgs":
                ip["hessian_approximation"] = "limited-memory"
                ip["max_iter"] = max(max_iter, 3000)
            self.solver = self._nlpsol("ipopt", {**common, "ipopt": ip})
        else:
            opts = {**common, "max_iter": max_iter, "tol_pr": 1e-10, "tol_du": 1e-10,
                    "qpsol": "qpoases", "print_header": verbose, "print_iteration": verbose,
                    "print_status": verbose, "error_on_fail": False,
                    "hess_lag": gn_hessian(problem),
                    "qpsol_options": {"printLevel": "tabular" if verbose else "none",
                                      "error_on_fail": False}}  # fmt: skip
            with _quiet_stdout(not verbose):
                self.solver = self._nlpsol("sqpmethod", opts)
        self.quiet = solver == "sqp-gn" and not verbose
        self.build_time = time.perf_counter() - t0

    # ---- hook (codegen): codegen.CompiledBackend overrides this to load the NLP and its
    # derivatives from generated C instead of the expressions; the options stay these
    def _nlpsol(self, plugin: str, opts: dict) -> ca.Function:
        return ca.nlpsol("nlp", plugin, self.problem.nlp, opts)

    def solve(self, x0: np.ndarray, p: np.ndarray):
        self.recorder.p, self.recorder.history = p, []
        try:
            with _quiet_stdout(self.quiet):
                sol = self.solver(x0=x0, p=p, lbg=self.problem.lbg, ubg=self.problem.ubg)
        except RuntimeError as e:  # evaluation errors (NaN) end the attempt, not the program
            log.debug("solver raised: %s", e)
            return np.asarray(x0, float), {"status": "solver_error", "solved": False,
                                           "iterations": 0, "loss_history": []}  # fmt: skip
        st = self.solver.stats()
        return np.asarray(sol["x"]).ravel(), {
            "status": str(st.get("return_status", "")),
            "solved": bool(st.get("success", False)),
            "iterations": int(st.get("iter_count", 0)),
            "loss_history": list(self.recorder.history),
        }


class ScipyBackend:
    """SciPy SLSQP with CasADi's exact first derivatives."""

    def __init__(self, problem, solver: str = "slsqp", verbose: bool = False, max_iter: int = 500,
                 max_cpu_time: float = 60.0):  # fmt: skip
        t0 = time.perf_counter()
        self.problem, self.verbose, self.max_iter = problem, verbose, max_iter
        x, p, f, g = (problem.nlp[k] for k in ("x", "p", "f", "g"))
        self.fg = ca.Function("fg", [x, p], [f, ca.gradient(f, x)]).expand()
        self.gj = ca.Function("gj", [x, p], [g, ca.jacobian(g, x)]).expand()
        lb, ub = problem.lbg, problem.ubg
        self.eq = np.flatnonzero(lb == ub)
        self.lo = np.flatnonzero(np.isfinite(lb) & (lb != ub))
        self.hi = np.flatnonzero(np.isfinite(ub) & (lb != ub))
        self.build_time = time.perf_counter() - t0

    def solve(self, x0, p):
        from scipy.optimize import minimize

        lb, ub = self.problem.lbg, self.problem.ubg
        hist = []

        def fun(x):
            f, df = self.fg(x, p)
            return float(f), np.asarray(df).ravel()

        last: dict = {}

        def g_all(x):
            """g and its Jacobian at x, evaluated once per point: SLSQP asks for them through
            up to four callbacks at the same x."""
            key = np.asarray(x, float).tobytes()
            if key not in last:
                g, J = self.gj(x, p)
                last.clear()
                last[key] = (np.asarray(g).ravel(), np.asarray(J.full()))
            return last[key]

        cons = [
            {"type": "eq", "fun": lambda x: g_all(x)[0][self.eq] - lb[self.eq],
             "jac": lambda x: g_all(x)[1][self.eq]},
            {"type": "ineq", "fun": lambda x: np.r_[g_all(x)[0][self.lo] - lb[self.lo],
                                                    ub[self.hi] - g_all(x)[0][self.hi]],
             "jac": lambda x: np.vstack([g_all(x)[1][self.lo], -g_all(x)[1][self.hi]])},
        ]  # fmt: skip
        cons = [c for c, idx in zip(cons, (self.eq, np.r_[self.lo, self.hi])) if idx.size]

        def cb(xk):
            hist.append(float(self.problem.loss_fn(xk, p)))

        res = minimize(fun, np.asarray(x0, float), jac=True, method="SLSQP", constraints=cons,
                       callback=cb, options={"maxiter": self.max_iter, "ftol": 1e-14,
                                             "disp": self.verbose})  # fmt: skip
        return np.asarray(res.x), {
            "status": str(res.message),
            "solved": bool(res.success),
            "iterations": int(res.nit),
            "loss_history": hist,
        }


def make_backend(problem, solver: str, **kw):
    check_solver(solver)
    if solver == "slsqp":
        return ScipyBackend(problem, solver, **kw)
    return NlpsolBackend(problem, solver, **kw)
