"""The dense SQP's reach objective S(U): the exact smoothness quadratic ∫|q^(r)|² in numpy, or
with smoothness "torque" Σ w |τ/τ_max|² at the Gauss–Legendre nodes (eq. 11), by Gauss–Newton.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..motion.integrator import point_maps
from ..nlp import rules
from .linear_rows import quadratic_objective


class SmoothnessObjective:
    """S(U) of one structure (``robot``, ``spec``): its per-call maps (:meth:`context`), its
    value, gradient and (Gauss–Newton) Hessian (:meth:`evaluate`)."""

    def __init__(self, robot, spec):
        self.spec, self.robot = spec, robot
        self.n, self.k, self.m = spec.order, spec.intervals, robot.dof
        self._hessian: tuple[float, np.ndarray] | None = None  # the last dt's
        if spec.smoothness == "torque":  # the objective's torques at the nodes
            m = self.m
            q, qd, qdd = (ca.SX.sym(nm, m) for nm in ("q", "qd", "qdd"))
            z = ca.vertcat(q, qd, qdd)
            tau = robot.symbolic["inverse_dynamics"](q, qd, qdd) / ca.DM(
                rules.torque_scale(robot.limits))
            nq = self.k * (self.n + 1)
            self.node_fn = ca.Function("node_tau", [q, qd, qdd],
                                       [tau, ca.densify(ca.jacobian(tau, z))]).expand().map(nq)

    def context(self, X0, dt: float) -> dict:
        """What the reach objective needs (no rows): the smoothness quadratic, or the torque
        quadrature's maps."""
        n, k, m = self.n, self.k, self.m
        if self.spec.smoothness == "torque":  # Σ w |τ/τ_max|² at the quadrature nodes
            nodes, weights = rules.quadrature(n + 1)
            Cxn, Cun = point_maps(n, k, dt, nodes)
            return {"tquad": (Cxn @ X0, Cun, np.tile(weights * dt, k))}
        ox, Gq, W = quadratic_objective(self.spec, X0, dt)
        if self._hessian is None or self._hessian[0] != dt:  # the Hessian depends on dt only
            self._hessian = (dt, np.kron(2 * Gq.T @ (W[:, None] * Gq), np.eye(m)))
        return {"quad": (ox, Gq, W, self._hessian[1])}

    def evaluate(self, x, ctx, jac: bool = True):
        """(S, ∇S, Hessian) at x (vec U) with the maps of :meth:`context` (without jac: the
        gradient None; the quadratic's Hessian is exact and constant)."""
        if "tquad" in ctx:
            return self.torque(x, ctx, jac)
        ox, Gq, W, Hq = ctx["quad"]
        R = ox + Gq @ x.reshape(self.k, self.m)
        f = float(np.sum(W[:, None] * R * R))
        grad = (2 * Gq.T @ (W[:, None] * R)).ravel() if jac else None
        return f, grad, Hq

    def torque(self, x, ctx, jac: bool = True):
        """S(U) = Σ_nodes w |τ/τ_max|² (eq. 11 at the Gauss–Legendre nodes), its gradient and
        Gauss–Newton Hessian 2 Jᵀ W J (a sum of squares: exact first order, PSD)."""
        k, m = self.k, self.m
        off, Cun, W = ctx["tquad"]
        D = off + np.einsum("rpi,ij->rpj", Cun, x.reshape(k, m))
        tau, dtau = self.node_fn(D[0].T, D[1].T, D[2].T)
        tau = np.asarray(tau)  # (m, nodes)
        Wr = np.repeat(W, m)
        r = tau.T.ravel()  # (node, joint)
        f = float(np.sum(Wr * r * r))
        if not jac:
            return f, None, None
        A = np.asarray(dtau).reshape(m, W.size, 3, m)  # [a, p, r, j] = ∂τ_a(p)/∂q^(r)_j
        J = np.einsum("aprj,rpi->paij", A, Cun[:3]).reshape(W.size * m, k * m)
        return f, 2 * J.T @ (Wr * r), 2 * J.T @ (Wr[:, None] * J)
