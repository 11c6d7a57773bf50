"""What a goal constrains: rows (CasADi) and errors (numpy) for every kind of target.

A goal is met at one time t (the final T, or a via-point's time) by the state (q, q̇) there:

    full      p(q) = p*,  ½ vee(R*ᵀR(q) − R(q)ᵀR*) = 0,  tr(R*ᵀR) ≥ −½    (6 on q)
    position  p(q) = p*                                                     (3 on q)
    axis      p(q) = p*,  e₁·z = e₂·z = 0,  a·z ≥ 0,  z = R(q) t            (5 on q)
    joint     q = q*                                                        (dof on q)
  twist rows (on q̇): v = v*, ω = ω* where given; for "axis" only e₁·ω, e₂·ω (the rate about
  a is free); for "joint" q̇ = q̇* where given. e₁, e₂ complete a to an orthonormal basis.
  Tolerances turn the equalities into the largest box inside the ball / cone, rows scaled to
  [−1, 1]: |p − p*|ᵢ ≤ tol/√3; full: |vee(R*ᵀR)|ᵢ ≤ sin(tol)/√3 (|vee| = sin θ), with
  tr(R*ᵀR) ≥ 1 (θ ≤ 90°); axis: |eₖ·z| ≤ sin(tol)/√2 with a·z ≥ 0. A box is conservative (a
  point in it is in the ball / cone) and its rows are as near linear as the exact ones, so the
  SQP (no constraint curvature) converges on them as fast; the dense check tests the true
  ball and angle.

:class:`GoalSpec` is the structure (hashable: it shapes the NLP); :func:`goal_params` packs the
numbers of one goal into a parameter vector of :meth:`GoalSpec.n_params` entries.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .._util import readonly
from ..errors import TargetError
from .paper import paper_euler
from .target import JointTarget, Target

#: layout of the parameter vector of one goal: p, R (row-major), v, ω, a, e₁, e₂, tolerances
_P, _R, _V, _W, _A, _E1, _E2, _TOL = (slice(0, 3), slice(3, 12), slice(12, 15), slice(15, 18),
                                      slice(18, 21), slice(21, 24), slice(24, 27),
                                      slice(27, 29))  # fmt: skip
_BASE = 29


@dataclass(frozen=True)
class GoalSpec:
    """The structure of one goal: its kind, which twist parts it fixes, which tolerances."""

    kind: str  # "full" | "position" | "axis" | "joint"
    dof: int
    tool_axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    linear: bool = True  # v constrained
    angular: bool = True  # ω constrained (axis: its two components across the axis)
    joint_velocity: bool = False  # q̇ constrained (joint goals)
    position_tol: bool = False
    orientation_tol: bool = False

    @property
    def n_params(self) -> int:
        return _BASE + 2 * self.dof

    @property
    def is_full(self) -> bool:
        """The paper's goal: a full pose and twist, exact."""
        return (self.kind == "full" and self.linear and self.angular
                and not (self.position_tol or self.orientation_tol))  # fmt: skip

    def counts(self) -> tuple[int, int]:
        """(rows on q, rows on q̇): equalities and active-at-solution ball/cone rows."""
        pose = {"full": 6, "position": 3, "axis": 5, "joint": self.dof}[self.kind]
        if self.kind == "joint":
            return pose, self.dof if self.joint_velocity else 0
        tw = 3 * self.linear + (2 if self.kind == "axis" else 3) * self.angular
        return pose, tw

    def rows(self, robot, q, qd, gp) -> tuple[ca.SX, np.ndarray, np.ndarray, list]:
        """(rows, lower, upper, labels (name, component)) of this goal at the state (q, q̇),
        parameters gp."""
        out, lo, hi, lab = [], [], [], []

        def add(expr, lower, upper, label, first=0):
            n = expr.numel()
            out.append(ca.reshape(expr, n, 1))
            lo.extend([lower] * n)
            hi.extend([upper] * n)
            lab.extend([(label, first + i) for i in range(n)])

        if self.kind == "joint":
            add(q - gp[_BASE:_BASE + self.dof], 0.0, 0.0, "joint position")
            if self.joint_velocity:
                add(qd - gp[_BASE + self.dof:_BASE + 2 * self.dof], 0.0, 0.0, "joint velocity")
            return ca.vertcat(*out), np.array(lo), np.array(hi), lab
        T, tw = robot.symbolic.fk_twist(q, qd)
        R, p = T[:3, :3], T[:3, 3]
        dp = p - gp[_P]
        if self.position_tol:
            add(dp / (gp[_TOL][0] / np.sqrt(3)), -1.0, 1.0, "position within tolerance")
        else:
            add(dp, 0.0, 0.0, "position")
        if self.kind == "full":
            Rt = ca.reshape(gp[_R], 3, 3).T
            Re = ca.mtimes(Rt.T, R)
            vee = 0.5 * ca.vertcat(Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1])
            if self.orientation_tol:
                add(vee / (ca.sin(ca.fmin(gp[_TOL][1], np.pi / 2)) / np.sqrt(3)), -1.0, 1.0,
                    "orientation within tolerance")  # fmt: skip
                add(ca.trace(Re), 1.0, np.inf, "orientation branch")
            else:
                add(vee, 0.0, 0.0, "orientation")
        elif self.kind == "axis":
            z = ca.mtimes(R, ca.DM(self.tool_axis))
            if self.orientation_tol:
                perp = ca.vertcat(ca.dot(gp[_E1], z), ca.dot(gp[_E2], z))
                add(perp / (ca.sin(ca.fmin(gp[_TOL][1], np.pi / 2)) / np.sqrt(2)), -1.0, 1.0,
                    "axis within tolerance")  # fmt: skip
                add(ca.dot(gp[_A], z), 0.0, np.inf, "axis branch")
            else:
                add(ca.vertcat(ca.dot(gp[_E1], z), ca.dot(gp[_E2], z)), 0.0, 0.0, "axis")
        if self.linear:
            add(tw[:3] - gp[_V], 0.0, 0.0, "twist")
        if self.angular:
            dw = tw[3:] - gp[_W]
            if self.kind == "axis":
                add(ca.vertcat(ca.dot(gp[_E1], dw), ca.dot(gp[_E2], dw)), 0.0, 0.0,
                    "angular velocity across the axis")  # fmt: skip
            else:
                add(dw, 0.0, 0.0, "twist", 3)
        if self.kind == "full" and not self.orientation_tol:
            add(ca.trace(Re), -0.5, np.inf, "orientation branch")
        elif self.kind == "axis" and not self.orientation_tol:
            add(ca.dot(gp[_A], z), 0.0, np.inf, "axis branch")
        return ca.vertcat(*out), np.array(lo), np.array(hi), lab

    def residual(self, robot, q, qd, gp) -> ca.SX:
        """The least-squares residual of stage 1: for the paper's goal eq. (12) itself (its
        Euler angles, each difference taken modulo 2π to (−π, π] as atan2(sin, cos): the
        residual every engine's Gauss–Newton sees is the loss the planner judges; raw, a
        difference near ±2π sent it a turn the long way, into the velocity limits: 7 of 30
        tight Panda plans were won by the IK fallback, none with this and the step bound
        rules.STAGE1_STEP); otherwise the equality rows (tolerances taken as exact)."""
        if self.is_full:
            T, tw = robot.symbolic.fk_twist(q, qd)
            Rt = ca.reshape(gp[_R], 3, 3).T
            d = (ca.vertcat(*paper_euler(T[:3, :3], ca.atan2, ca.sqrt))
                 - ca.vertcat(*paper_euler(Rt, ca.atan2, ca.sqrt)))  # fmt: skip
            return ca.vertcat(T[:3, 3] - gp[_P], ca.atan2(ca.sin(d), ca.cos(d)),
                              tw - ca.vertcat(gp[_V], gp[_W]))  # fmt: skip
        exact = GoalSpec(self.kind, self.dof, self.tool_axis, self.linear, self.angular,
                         self.joint_velocity)  # fmt: skip
        rows, lo, hi, lab = exact.rows(robot, q, qd, gp)
        if self.kind not in ("axis", "full"):
            return rows[np.flatnonzero(lo == hi).tolist()]
        # the rotation rows vanish at a flipped goal too — e₁·z = e₂·z = 0 at the reversed axis
        # z = −a (where stage 1 ended on half the off-axis tools of a 5-joint arm), vee(R*ᵀR)
        # at a half turn from R* (where it ended on most tolerance and free-twist goals) — so
        # the residual compares z − a, or (R − R*)/√2 (≈ the rotation angle when small)
        name = "axis" if self.kind == "axis" else "orientation"
        keep = [int(i) for i in np.flatnonzero(lo == hi) if lab[i][0] != name]
        R = robot.symbolic.fk_twist(q, qd)[0][:3, :3]
        if self.kind == "axis":
            return ca.vertcat(rows[keep], ca.mtimes(R, ca.DM(self.tool_axis)) - gp[_A])
        Rt = ca.reshape(gp[_R], 3, 3).T
        return ca.vertcat(rows[keep], ca.vec(R - Rt) / np.sqrt(2))


def goal_spec(target: Target | JointTarget, dof: int) -> GoalSpec:
    """The structure of ``target`` for a robot of ``dof`` joints."""
    if isinstance(target, JointTarget):
        if target.q.shape != (dof,):
            raise TargetError(f"JointTarget.q: expected {dof} values (one per joint), got"
                              f" {target.q.shape[0]}")  # fmt: skip
        return GoalSpec("joint", dof, joint_velocity=target.qd is not None)
    ax = target.tool_axis  # a unit 3-vector after Target.__post_init__
    return GoalSpec(target.kind, dof, (float(ax[0]), float(ax[1]), float(ax[2])),
                    target.linear_velocity is not None, target.angular_velocity is not None,
                    False, target.position_tolerance > 0,
                    target.orientation_tolerance > 0)  # fmt: skip


def _basis(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors completing the unit ``a`` to an orthonormal basis."""
    x, y, z = (float(v) for v in a)
    i = int(np.argmin(np.abs(a)))  # a x (the unit vector of a's smallest component)
    e1 = np.array([(0.0, z, -y), (-z, 0.0, x), (y, -x, 0.0)][i])
    e1 /= np.linalg.norm(e1)
    e2 = np.array([y * e1[2] - z * e1[1], z * e1[0] - x * e1[2], x * e1[1] - y * e1[0]])
    return e1, e2  # (np.cross: ~50 us a call, a tenth of a compiled plan's Python)


#: the basis of the default axis (z), the one most targets have (an axis= target's is made)
_Z_BASIS = tuple(readonly(e) for e in _basis(np.array([0.0, 0.0, 1.0])))


_EYE9 = readonly(np.eye(3).ravel())  # a goal's rotation where it gives none


def goal_params(target: Target | JointTarget, dof: int) -> np.ndarray:
    """The numbers of ``target`` in the layout :meth:`GoalSpec.rows` reads."""
    gp = np.zeros(_BASE + 2 * dof)
    gp[_R] = _EYE9
    if isinstance(target, JointTarget):
        gp[_BASE:_BASE + dof] = target.q
        if target.qd is not None:
            gp[_BASE + dof:] = target.qd
        return gp
    gp[_P] = target.position
    if target.orientation is not None:
        gp[_R] = target.orientation.ravel()
    if target.linear_velocity is not None:
        gp[_V] = target.linear_velocity
    if target.angular_velocity is not None:
        gp[_W] = target.angular_velocity
    if target.axis is None:
        gp[_A] = 0.0, 0.0, 1.0
        gp[_E1], gp[_E2] = _Z_BASIS
    else:
        gp[_A] = target.axis
        gp[_E1], gp[_E2] = _basis(np.asarray(target.axis, float))
    gp[_TOL] = target.position_tolerance, target.orientation_tolerance
    return gp


def check_counts(spec: GoalSpec, dof: int, what: str) -> None:
    """Refuse, before solving, a goal with more rows on q or on q̇ than the robot has joints."""
    pose, tw = spec.counts()
    if spec.kind == "joint":
        return
    if pose > dof:
        # only the goals that fit this many joints: axis= (5 rows), the position (3), q
        fits = [w for rows, w in ((5, "axis= (5 constraints)"),
                                  (3, "the position only (3 constraints)")) if rows <= dof
                and rows < pose]  # fmt: skip
        free = "give " + " or ".join(fits) if fits else (
            f"even the position alone needs 3 joints: give a joint target"
            f" (JointTarget(q), {dof} values)")  # fmt: skip
        raise TargetError(f"{what}: a {spec.kind} target fixes {pose} pose components but the"
                          f" robot has {dof} joints; free some: {free}")  # fmt: skip
    if tw > dof:
        raise TargetError(f"{what}: the target fixes {tw} twist components but the robot has"
                          f" {dof} joints; set angular_velocity=None and/or"
                          " linear_velocity=None (free)")  # fmt: skip


@dataclass(frozen=True)
class GoalErrors:
    position: float  # [m] beyond the tolerance
    rotation: float  # full: |R − R*|_F; axis: |z − a|; beyond the tolerance (as an angle)
    twist: float  # norm of the constrained twist components' errors

    @property
    def worst(self) -> float:
        return max(self.position, self.rotation, self.twist)


def _norm(v: np.ndarray) -> float:
    """``float(np.linalg.norm(v))`` of a float array, as numpy computes it (√ of the flat
    dot product), without its dispatch (~2 us a call, four a goal check)."""
    x = np.asarray(v)
    if x.dtype != np.float64:  # anything else: numpy's own
        return float(np.linalg.norm(x))
    x = x.ravel(order="K")
    return math.sqrt(x.dot(x))


def goal_errors(robot, target: Target | JointTarget, q: np.ndarray, qd: np.ndarray, *,
                pose: np.ndarray | None = None,
                flange_twist: np.ndarray | None = None) -> GoalErrors:  # fmt: skip
    """How far the state (q, q̇) is from ``target``, from the numeric FK (independent of the
    NLP's rows); 0 within the tolerances. ``pose`` (4, 4) and ``flange_twist`` (6,) at (q, q̇), when
    given, stand for ``robot.fk`` and ``robot.twist`` (the dense check's own numpy FK)."""
    if isinstance(target, JointTarget):
        ev = 0.0 if target.qd is None else _norm(qd - target.qd)
        return GoalErrors(_norm(q - target.q), 0.0, ev)
    T = robot.fk(q) if pose is None else pose
    tw = robot.twist(q, qd) if flange_twist is None else flange_twist
    dp = _norm(T[:3, 3] - target.position)
    pos = max(0.0, dp - target.position_tolerance) if target.position_tolerance else dp
    rot = 0.0
    tol = target.orientation_tolerance
    R_goal = target.orientation
    if R_goal is not None:  # target.kind == "full"
        if tol:
            c = np.clip((np.trace(R_goal.T @ T[:3, :3]) - 1) / 2, -1, 1)
            rot = max(0.0, float(np.arccos(c)) - tol)
        else:
            rot = _norm(T[:3, :3] - R_goal)
    elif target.kind == "axis":
        z = T[:3, :3] @ target.tool_axis
        if tol:
            rot = max(0.0, float(np.arccos(np.clip(z @ target.axis, -1, 1))) - tol)
        else:
            rot = _norm(z - target.axis)
    errs = []
    if target.linear_velocity is not None:
        errs.append(tw[:3] - target.linear_velocity)
    if target.angular_velocity is not None:
        dw = tw[3:] - target.angular_velocity
        if target.kind == "axis":
            e1, e2 = _basis(target.axis)
            dw = np.array([e1 @ dw, e2 @ dw])
        errs.append(dw)
    twist = _norm(np.concatenate(errs)) if errs else 0.0
    return GoalErrors(pos, rot, twist)
