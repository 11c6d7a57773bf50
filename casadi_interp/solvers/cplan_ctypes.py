"""The ctypes binding of the compiled C planner (a shared library of ``casadi_interp_plan*.c``,
sources: :mod:`.cplan`): the structures of ``casadi_interp_plan.h`` (``ci_target``,
``ci_plan_info``, ``ci_plan_trace``), the entry points' signatures, their calls on numpy
arrays, and :class:`CPlanner` on a library file."""

from __future__ import annotations

import ctypes

import numpy as np

from ..errors import CodegenError


class CTarget(ctypes.Structure):
    _fields_ = [("position", ctypes.c_double * 3), ("rotation", ctypes.c_double * 9),
                ("linear_velocity", ctypes.c_double * 3),
                ("angular_velocity", ctypes.c_double * 3)]  # fmt: skip

INFO_FIELDS = (("iterations", "i"), ("stage1_iterations", "i"), ("stage1_trials", "i"),
               ("elastic_steps", "i"), ("stage1_loss", "d"), ("objective", "d"),
               ("position_error", "d"), ("rotation_error", "d"), ("twist_error", "d"),
               ("max_ratio_position", "d"), ("max_ratio_velocity", "d"),
               ("max_ratio_torque", "d"), ("dense_samples", "i"), ("violated_joint", "i"),
               ("violated_quantity", "i"), ("violated_time", "d"),
               ("goal_violation", "d"), ("max_ratio_acceleration", "d"),
               ("max_ratio_jerk", "d"))  # fmt: skip

class CInfo(ctypes.Structure):
    _fields_ = [(n, ctypes.c_int if t == "i" else ctypes.c_double) for n, t in INFO_FIELDS]

CODES = {0: "ok", 1: "bad input", 2: "iteration limit", 3: "infeasible QP",
         4: "line search failed", 5: "stage 1 stalled", 6: "target missed",
         7: "limits broken between samples"}  # fmt: skip

TRACE_FIELDS = ("stage", "trial", "iteration", "kept", "active", "elastic", "objective",
                "violation", "step", "alpha", "mu")  # fmt: skip


def trace_row_type(nx: int) -> type[ctypes.Structure]:
    """``ci_plan_trace_row`` for nx = k·m controls."""
    fields: list[tuple[str, type]] = [(n, ctypes.c_int if i < 6 else ctypes.c_double)
              for i, n in enumerate(TRACE_FIELDS)]  # fmt: skip
    fields.append(("x", ctypes.c_double * nx))
    return type("CTraceRow", (ctypes.Structure,), {"_fields_": fields})


class CTrace(ctypes.Structure):
    _fields_ = [("rows", ctypes.c_void_p), ("capacity", ctypes.c_int),
                ("count", ctypes.c_int), ("needed", ctypes.c_int)]  # fmt: skip


def bind(lib: ctypes.CDLL) -> None:
    """ctypes signatures of the library's entry points (``ci_plan`` only in a classic build)."""
    f = lib.ci_plan_p
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(CInfo), ctypes.c_void_p]
    f = lib.ci_plan_p_trace
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(CInfo), ctypes.c_void_p,
                  ctypes.POINTER(CTrace)]  # fmt: skip
    f = lib.ci_plan_p_ex
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(CInfo), ctypes.c_void_p,
                  ctypes.c_void_p, ctypes.c_int]  # fmt: skip
    f = lib.ci_plan_p_stage1
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(CInfo),
                  ctypes.c_void_p]  # fmt: skip
    f = lib.ci_plan_p_from_end
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(CInfo),
                  ctypes.c_void_p, ctypes.c_int]  # fmt: skip
    f = lib.ci_plan_check_p
    f.restype = ctypes.c_int
    f.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.POINTER(CInfo), ctypes.c_void_p]
    f = lib.ci_plan_torques
    f.restype = None
    f.argtypes = [ctypes.c_void_p] * 4
    if hasattr(lib, "ci_plan"):
        lib.ci_plan.restype = ctypes.c_int
        lib.ci_plan.argtypes = [ctypes.POINTER(CTarget), ctypes.c_void_p, ctypes.c_double,
                                ctypes.c_void_p, ctypes.POINTER(CInfo), ctypes.c_void_p]
    lib.ci_plan_work_size.restype = ctypes.c_size_t


#: ci_plan_p_ex's flag (casadi_interp_plan.h): no dense check in C, the caller runs its own
NO_DENSE_CHECK = 1


def call_p(lib, p, k: int, m: int, work, dense_check: bool = True
           ) -> tuple[int, np.ndarray, dict]:  # fmt: skip
    """``ci_plan_p`` on the parameter vector p: (code, controls (k, m), info); without
    ``dense_check`` ``ci_plan_p_ex`` with :data:`NO_DENSE_CHECK`."""
    P = np.ascontiguousarray(p, float)
    U = np.zeros((k, m))
    info = CInfo()
    code = lib.ci_plan_p_ex(P.ctypes.data, U.ctypes.data, ctypes.byref(info), work, None,
                            0 if dense_check else NO_DENSE_CHECK)  # fmt: skip
    return code, U, {n: getattr(info, n) for n, _ in INFO_FIELDS}


def call_stage1(lib, p, n: int, k: int, m: int, work) -> tuple[int, np.ndarray, np.ndarray, dict]:
    """``ci_plan_p_stage1``: stage 1 alone, (code, end state (n, m), controls (k, m), info)."""
    P = np.ascontiguousarray(p, float)
    E, U = np.zeros((n, m)), np.zeros((k, m))
    info = CInfo()
    code = lib.ci_plan_p_stage1(P.ctypes.data, E.ctypes.data, U.ctypes.data, ctypes.byref(info),
                                work)  # fmt: skip
    return code, E, U, {n: getattr(info, n) for n, _ in INFO_FIELDS}


def call_from_end(lib, p, end, k: int, m: int, work, dense_check: bool = True
                  ) -> tuple[int, np.ndarray, dict]:  # fmt: skip
    """``ci_plan_p_from_end``: the reach from the steer to ``end`` (n, m), (code, controls
    (k, m), info); ``dense_check`` as :func:`call_p`."""
    P = np.ascontiguousarray(p, float)
    E = np.ascontiguousarray(end, float)
    U = np.zeros((k, m))
    info = CInfo()
    code = lib.ci_plan_p_from_end(P.ctypes.data, E.ctypes.data, U.ctypes.data,
                                  ctypes.byref(info), work,
                                  0 if dense_check else NO_DENSE_CHECK)  # fmt: skip
    return code, U, {n: getattr(info, n) for n, _ in INFO_FIELDS}


def call_check_p(lib, p, controls, work) -> tuple[int, dict]:
    """``ci_plan_check_p``: the C's dense check of ``controls`` (k, m) for the parameters p:
    (code, info)."""
    P = np.ascontiguousarray(p, float)
    U = np.ascontiguousarray(controls, float)
    info = CInfo()
    code = lib.ci_plan_check_p(P.ctypes.data, U.ctypes.data, ctypes.byref(info), work)
    return code, {n: getattr(info, n) for n, _ in INFO_FIELDS}


def call_torques(lib, q, qd, qdd) -> np.ndarray:
    """``ci_plan_torques`` at one state (m,) each: τ (m,)."""
    q, qd, qdd = (np.ascontiguousarray(x, float) for x in (q, qd, qdd))
    tau = np.zeros(q.size)
    lib.ci_plan_torques(q.ctypes.data, qd.ctypes.data, qdd.ctypes.data, tau.ctypes.data)
    return tau


def call_p_trace(lib, p, k: int, m: int, work, capacity: int = 1000):
    """``ci_plan_p_trace``: (code, controls (k, m), info, trace rows) with each row a dict of
    :data:`TRACE_FIELDS` and its iterate ``x`` (k·m,); at most ``capacity`` rows
    (:class:`~casadi_interp.errors.CodegenError` if the plan had more)."""
    P = np.ascontiguousarray(p, float)
    U = np.zeros((k, m))
    info = CInfo()
    rows = (trace_row_type(k * m) * capacity)()
    tr = CTrace(ctypes.addressof(rows), capacity, 0, 0)
    code = lib.ci_plan_p_trace(P.ctypes.data, U.ctypes.data, ctypes.byref(info), work,
                               ctypes.byref(tr))  # fmt: skip
    if tr.needed > tr.count:
        raise CodegenError(f"ci_plan_p_trace: {tr.needed} iterations, capacity {capacity}")
    out = [{n: getattr(r, n) for n in TRACE_FIELDS} | {"x": np.array(r.x)}
           for r in rows[: tr.count]]  # fmt: skip
    return code, U, {n: getattr(info, n) for n, _ in INFO_FIELDS}, out


class CPlanner:
    """The compiled C planner (a shared library of ``casadi_interp_plan*.c``) through ctypes;
    ctypes releases the GIL during ``ci_plan``, so threads with their own instances plan in
    parallel."""

    def __init__(self, library, dof: int, order: int, intervals: int):
        self.lib = ctypes.CDLL(str(library))
        bind(self.lib)
        self.m, self.n, self.k = dof, order, intervals
        self.work = (ctypes.c_double * (self.lib.ci_plan_work_size() // 8 + 1))()

    @staticmethod
    def c_target(target) -> CTarget:
        t = CTarget()
        t.position[:] = list(map(float, target.position))
        t.rotation[:] = list(map(float, np.asarray(target.orientation).ravel()))
        t.linear_velocity[:] = list(map(float, target.linear_velocity))
        t.angular_velocity[:] = list(map(float, target.angular_velocity))
        return t

    def plan(self, target, start, duration: float, controls=None):
        """(return code, controls (k, m), info dict); ``target`` a Target or a CTarget (the
        classic task's ``ci_plan``; any task: :meth:`plan_p`)."""
        if not hasattr(self.lib, "ci_plan"):
            raise CodegenError("this C planner's task is not the full pose: it has ci_plan_p"
                               " only; call plan_p(Problem.parameters(...))")  # fmt: skip
        ct = target if isinstance(target, CTarget) else self.c_target(target)
        X0 = np.ascontiguousarray(start, float)
        U = np.zeros((self.k, self.m)) if controls is None else controls
        info = CInfo()
        code = self.lib.ci_plan(ctypes.byref(ct), X0.ctypes.data, float(duration),
                                U.ctypes.data, ctypes.byref(info),
                                ctypes.addressof(self.work))  # fmt: skip
        return code, U, {n: getattr(info, n) for n, _ in INFO_FIELDS}

    def plan_p(self, p):
        """(return code, controls (k, m), info dict) of ``ci_plan_p`` for the NLP's p."""
        return call_p(self.lib, p, self.k, self.m, ctypes.addressof(self.work))
