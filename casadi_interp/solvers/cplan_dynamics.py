"""The C planner's dense check's own inverse dynamics (``ci_plan_torques``): Newton–Euler in
link frames, emitted as straight-line C99 with the robot's numbers folded in (terms with a zero
factor dropped, unit factors elided), by the small expression writer here — not from the NLP's
CasADi graph (:mod:`casadi_interp.symbolic.dynamics`), so that the check is an implementation of
its own, as Python's (:mod:`casadi_interp.robot.rnea`) is.

Per joint i with origin (Ro, po), unit axis a and link (mass m, centre of mass c, inertia I_c
about it, link frame), the parent's angular velocity ω, acceleration ω̇ and origin acceleration
v̇ (the base's: −R_baseᵀ g):

    R = Ro Rot(a, q) (revolute; Rodrigues) or Ro,  p = po (+ Ro a q, prismatic)
    ω_i = Rᵀω + a q̇,  ω̇_i = Rᵀω̇ + (Rᵀω) × a q̇ + a q̈,  v̇_i = Rᵀ(v̇ + ω̇ × p + ω × (ω × p))
    (prismatic: ω_i = Rᵀω, ω̇_i = Rᵀω̇, v̇_i += 2 (Rᵀω) × a q̇ + a q̈)
    F_i = m (v̇_i + ω̇_i × c + ω_i × (ω_i × c)),  N_i = I_c ω̇_i + ω_i × I_c ω_i
    f_i = F_i + R_c f_c,  n_i = N_i + R_c n_c + c × F_i + p_c × R_c f_c  (c: the child joint)
    τ_i = aᵀ n_i (revolute) or aᵀ f_i (prismatic)
"""

from __future__ import annotations

import re

import numpy as np


class Writer:
    """Straight-line C: every operation on a variable is one ``const double`` statement;
    constants fold, a zero factor drops its term, a unit factor is elided."""

    def __init__(self) -> None:
        self.lines: list[str] = []
        self.n = 0

    def _let(self, expr: str) -> str:
        self.n += 1
        name = f"t{self.n}"
        self.lines.append(f"    const double {name} = {expr};")
        return name

    @staticmethod
    def lit(v: float) -> str:
        return f"({float(v).hex()})"

    def mul(self, a, b):
        if isinstance(a, float) and isinstance(b, float):
            return a * b
        if isinstance(a, float) or isinstance(b, float):
            c, x = (a, b) if isinstance(a, float) else (b, a)
            if c == 0.0:
                return 0.0
            if c == 1.0:
                return x
            if c == -1.0:
                return self._let(f"-{x}")
            return self._let(f"{self.lit(c)} * {x}")
        return self._let(f"{a} * {b}")

    def add(self, a, b):
        if isinstance(a, float) and isinstance(b, float):
            return a + b
        if isinstance(a, float) and a == 0.0:
            return b
        if isinstance(b, float) and b == 0.0:
            return a
        return self._let(f"{self.lit(a) if isinstance(a, float) else a}"
                         f" + {self.lit(b) if isinstance(b, float) else b}")  # fmt: skip

    def neg(self, a):
        return -a if isinstance(a, float) else self.mul(-1.0, a)

    def sub(self, a, b):
        if isinstance(b, float) or isinstance(a, float):
            return self.add(a, self.neg(b))
        return self._let(f"{a} - {b}")

    def sum(self, terms):
        out: float | str = 0.0
        for t in terms:
            out = self.add(out, t)
        return out

    def dot(self, a, b):
        return self.sum(self.mul(x, y) for x, y in zip(a, b))

    def cross(self, a, b):
        return [self.sub(self.mul(a[1], b[2]), self.mul(a[2], b[1])),
                self.sub(self.mul(a[2], b[0]), self.mul(a[0], b[2])),
                self.sub(self.mul(a[0], b[1]), self.mul(a[1], b[0]))]  # fmt: skip

    def matvec(self, M, v):
        return [self.dot(M[r], v) for r in range(3)]

    def tmatvec(self, M, v):
        return [self.dot([M[0][c], M[1][c], M[2][c]], v) for c in range(3)]

    def vadd(self, *vs):
        return [self.sum(v[r] for v in vs) for r in range(3)]

    def scale(self, s, v):
        return [self.mul(s, x) for x in v]


def _consts(A) -> list:
    return [[float(x) for x in row] for row in np.atleast_2d(np.asarray(A, float))]


def _live(lines: list[str], outs: list[str]) -> list[str]:
    """The statements the outputs need (the others would be unused variables: dead code)."""
    need = set(re.findall(r"\bt\d+\b", " ".join(outs)))
    keep = []
    for line in reversed(lines):
        name, expr = line.split(" = ", 1)
        if name.split()[-1] in need:
            need |= set(re.findall(r"\bt\d+\b", expr))
            keep.append(line)
    return keep[::-1]


def torques_source(robot) -> str:
    """The C function ``void ci_plan_torques(const double *q, const double *qd, const double
    *qdd, double *tau)`` for ``robot`` (see the module docstring)."""
    W = Writer()
    w: list = [0.0, 0.0, 0.0]
    dw: list = [0.0, 0.0, 0.0]
    dv: list = [float(x) for x in -(robot.base[:3, :3].T @ robot.gravity)]
    frames, forces = [], []
    for i, (joint, link) in enumerate(zip(robot.joints, robot.links)):
        Ro, po, a = joint.origin[:3, :3], joint.origin[:3, 3], np.asarray(joint.axis, float)
        q, qd, qdd = f"q[{i}]", f"qd[{i}]", f"qdd[{i}]"
        ax = [float(x) for x in a]
        if joint.kind == "revolute":  # R = Ro (c I + s K + (1 − c) a aᵀ)
            # = c Ro (I − a aᵀ) + s Ro K + Ro a aᵀ: the last constant, axis-aligned rows sparse
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            c = W._let(f"cos({q})")
            s = W._let(f"sin({q})")
            aa = np.outer(a, a)
            RC, RK, RA = _consts(Ro @ (np.eye(3) - aa)), _consts(Ro @ K), _consts(Ro @ aa)
            R = [[W.sum([W.mul(c, RC[r][k]), W.mul(s, RK[r][k]), RA[r][k]])
                  for k in range(3)] for r in range(3)]  # fmt: skip
            p: list = [float(x) for x in po]
        else:
            R = _consts(Ro)
            p = [W.add(float(po[r]), W.mul(float((Ro @ a)[r]), q)) for r in range(3)]
        acc = W.vadd(dv, W.cross(dw, p), W.cross(w, W.cross(w, p)))
        wl, dwl, dvl = W.tmatvec(R, w), W.tmatvec(R, dw), W.tmatvec(R, acc)
        wxa = W.cross(wl, ax)
        if joint.kind == "revolute":
            w = W.vadd(wl, W.scale(qd, ax))
            dw = W.vadd(dwl, W.scale(qd, wxa), W.scale(qdd, ax))
            dv = dvl
        else:
            w, dw = wl, dwl
            dv = W.vadd(dvl, W.scale(W.mul(2.0, qd), wxa), W.scale(qdd, ax))
        com, Ic = [float(x) for x in link.com], _consts(link.inertia)
        F = W.scale(float(link.mass), W.vadd(dv, W.cross(dw, com), W.cross(w, W.cross(w, com))))
        N = W.vadd(W.matvec(Ic, dw), W.cross(w, W.matvec(Ic, w)))
        frames.append((R, p))
        forces.append((F, N, com, ax, joint.kind == "revolute"))
    f: list = [0.0, 0.0, 0.0]
    n: list = [0.0, 0.0, 0.0]
    taus = []
    for i in reversed(range(robot.dof)):
        F, N, com, ax, revolute = forces[i]
        if i + 1 < robot.dof:
            Rc, pc = frames[i + 1]
            Rf, Rn = W.matvec(Rc, f), W.matvec(Rc, n)
            n = W.vadd(N, Rn, W.cross(com, F), W.cross(pc, Rf))
            f = W.vadd(F, Rf)
        else:
            n, f = W.vadd(N, W.cross(com, F)), F
        taus.append((i, W.dot(ax, n if revolute else f)))
    outs = [f"    tau[{i}] = {W.lit(t) if isinstance(t, float) else t};" for i, t in sorted(taus)]
    body = _live(W.lines, outs) + outs
    return ("void ci_plan_torques(const double *q, const double *qd, const double *qdd,"
            " double *tau) {\n    (void)q; (void)qd; (void)qdd;\n" + "\n".join(body) + "\n}\n")
