"""SciPy SLSQP fed CasADi's exact gradients and constraint Jacobians (a comparison baseline)."""

from __future__ import annotations

import time

import casadi as ca
import numpy as np

from ..errors import SolverError
from .base import CPU_BUDGET_STATUS, SolveReport, budget_message


class ScipyBackend:
    """SciPy SLSQP with CasADi's exact first derivatives (SciPy is the ``bench`` extra).

    ``max_cpu_time``: the CPU seconds (this thread's) one solve may take, checked after each
    iteration; a solve stopped there reports :data:`CPU_BUDGET_STATUS`."""

    def __init__(self, problem, name: str = "slsqp", *, verbose: bool = False,
                 max_iter: int = 500, history: bool = True,
                 max_cpu_time: float = 20.0):  # fmt: skip
        try:
            import scipy
            from scipy.optimize import minimize  # optional: only this back-end needs SciPy
        except ImportError as e:
            raise SolverError(
                "solver 'slsqp' needs SciPy (>= 1.11), which is not installed:"
                " pip install 'scipy>=1.11' (or casadi-interp[bench])"
            ) from e
        version = tuple(int(v) for v in scipy.__version__.split(".")[:2] if v.isdigit())
        if version < (1, 11):  # its callback's StopIteration (the CPU budget's stop) came then
            raise SolverError(f"solver 'slsqp' needs SciPy >= 1.11, found {scipy.__version__}:"
                              " pip install -U 'scipy>=1.11'")
        t0 = time.perf_counter()
        self._minimize = minimize
        self.name, self.problem, self.verbose, self.max_iter = name, problem, verbose, max_iter
        self.history, self.max_cpu_time = history, max_cpu_time
        x, p, f, g = (problem.nlp[k] for k in ("x", "p", "f", "g"))
        self.fg = ca.Function("fg", [x, p], [f, ca.gradient(f, x)]).expand()
        self.gj = ca.Function("gj", [x, p], [g, ca.jacobian(g, x)]).expand()
        lb, ub = problem.lbg, problem.ubg
        self.eq = np.flatnonzero(lb == ub)
        self.lo = np.flatnonzero(np.isfinite(lb) & (lb != ub))
        self.hi = np.flatnonzero(np.isfinite(ub) & (lb != ub))
        self.build_time = time.perf_counter() - t0

    def solve(self, x0: np.ndarray, p: np.ndarray) -> SolveReport:
        t0 = time.perf_counter()
        lb, ub = self.problem.bounds(p)
        hist: list[float] = []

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

        deadline = time.thread_time() + self.max_cpu_time
        over = []

        def cb(xk):
            if self.history:
                hist.append(float(self.problem.loss_fn(xk, p)))
            if time.thread_time() > deadline:
                over.append(True)
                raise StopIteration  # SciPy >= 1.11 ends the solve and returns this iterate

        res = self._minimize(fun, np.asarray(x0, float), jac=True, method="SLSQP",
                             constraints=cons, callback=cb,
                             options={"maxiter": self.max_iter, "ftol": 1e-14,
                                      "disp": self.verbose})  # fmt: skip
        status = CPU_BUDGET_STATUS if over else str(res.message)
        return SolveReport(x=res.x, status=status, solved=bool(res.success) and not over,
                           iterations=int(res.nit), solve_time=time.perf_counter() - t0,
                           message=budget_message(self.max_cpu_time) if over
                           else str(res.message), loss_history=tuple(hist),
                           extras={"cpu_budget": self.max_cpu_time} if over else {})  # fmt: skip
