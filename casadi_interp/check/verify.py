"""Dense verification of a trajectory against its limits and target (the exact polynomial,
sampled far finer than the NLP's constraint points)."""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from .._util import evict_lru
from ..robot import rnea
from ..task.goal import goal_errors
from ..task.target import JointTarget
from ..tolerances import LIMIT_ATOL, LIMIT_RTOL, TARGET_TOL
from .paths import PathViolation, path_check
from .workspace import dense_check

if TYPE_CHECKING:
    from ..collision.checker import CollisionViolation


@dataclass(frozen=True)
class Violation:
    """The worst excess of one limit by one joint: value at time t against the limit."""

    joint: str
    joint_index: int
    quantity: str
    time: float
    value: float
    limit: float

    @property
    def ratio(self) -> float:
        return abs(self.value) / abs(self.limit) if self.limit else np.inf

    def __str__(self) -> str:
        return (
            f"joint {self.joint_index + 1} ({self.joint}) {self.quantity} {self.value:.6g}"
            f" beyond limit {self.limit:.6g} at t = {self.time:.4f} s"
        )

    def to_dict(self) -> dict:
        return {k: getattr(self, k) for k in self.__dataclass_fields__}


@dataclass(frozen=True)
class Check:
    violations: tuple[Violation | CollisionViolation | PathViolation, ...]  # limits,
    # then collisions, then path constraints
    position_error: float
    rotation_error: float
    twist_error: float
    max_ratio: dict  # quantity -> largest |value| / limit over the dense grid
    n_samples: int
    waypoint_errors: tuple = ()  # (time [s], GoalErrors) per via-point
    clearance: dict = field(default_factory=dict)  # group -> minimum distance [m]
    #: path constraint -> quantity -> {"value", "limit", "time"}: its worst on the grid
    paths: dict = field(default_factory=dict)

    @property
    def target_reached(self) -> bool:
        worst = max([self.position_error, self.rotation_error, self.twist_error]
                    + [e.worst for _, e in self.waypoint_errors])  # fmt: skip
        return worst <= TARGET_TOL

    @property
    def ok(self) -> bool:
        return self.target_reached and not self.violations


_FK_CACHE: OrderedDict[str, tuple] = OrderedDict()
_LIMIT_CACHE: OrderedDict[tuple[str, int], tuple] = OrderedDict()
_CACHE_SIZE = 16


def _cached(cache: OrderedDict, key, make):
    """cache[key], made on a miss; least recently used evicted beyond _CACHE_SIZE (a race
    between threads can only make an entry twice, never fail)."""
    hit = cache.get(key)
    if hit is None:
        hit = cache[key] = make()
        evict_lru(cache, _CACHE_SIZE)
    else:
        try:
            cache.move_to_end(key)
        except KeyError:  # evicted by another thread meanwhile
            pass
    return hit


def _fk_constants(robot) -> tuple:
    """(revolute? (dof,), O0, O1, O2 (dof, 4, 4), axes (dof, 3), all revolute?) with
    origin_i · motion_i(q) =
    O0 + sin q · O1 + (1 − cos q) · O2 (Rodrigues, revolute) or O0 + q · O1 (prismatic)."""
    m = robot.dof
    O0, O1, O2 = (np.zeros((m, 4, 4)) for _ in range(3))
    for i, joint in enumerate(robot.joints):
        a, Ro = joint.axis, joint.origin[:3, :3]
        O0[i] = joint.origin
        if joint.kind == "revolute":
            K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
            O1[i, :3, :3], O2[i, :3, :3] = Ro @ K, Ro @ K @ K
        else:
            O1[i, :3, 3] = Ro @ a
    revolute = np.array([j.kind == "revolute" for j in robot.joints])
    axes = np.array([j.axis for j in robot.joints], float)
    for x in (revolute, O0, O1, O2, axes):
        x.setflags(write=False)
    return revolute, O0, O1, O2, axes, bool(revolute.all())


def flange_pose_twist(robot, q: np.ndarray, qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Flange pose (4, 4) and twist [v; ω] (6,) at one state by numpy FK, T = base · Π_i
    (origin_i · motion_i(q_i)) · tool, and the geometric Jacobian's columns [z × (p − o); z]
    (revolute) or [z; 0] (prismatic): no CasADi graph involved."""
    # every: revolute joints alone (no prismatic rows to pick)
    revolute, O0, O1, O2, axes, every = _cached(_FK_CACHE, robot.fingerprint,
                                                lambda: _fk_constants(robot))  # fmt: skip
    q = np.asarray(q, float)
    k1 = (np.sin(q) if every else np.where(revolute, np.sin(q), q))[:, None, None]
    k2 = (1.0 - np.cos(q) if every else np.where(revolute, 1.0 - np.cos(q), 0.0))[:, None, None]
    A = k1 * O1
    A += O0
    A += k2 * O2  # origin_i · motion_i(q_i), (dof, 4, 4)
    Ts = np.empty_like(A)  # base · Π_{j ≤ i} A_j
    T = robot.base
    for i in range(robot.dof):
        T = np.matmul(T, A[i], out=Ts[i])
    z = (Ts[:, :3, :3] @ axes[:, :, None])[:, :, 0]  # joint axes in the base frame
    o = Ts[:, :3, 3]
    T = T @ robot.tool
    r = T[:3, 3] - o
    lin = np.empty_like(z)  # z × r (revolute) or z (prismatic)
    lin[:, 0] = z[:, 1] * r[:, 2] - z[:, 2] * r[:, 1]
    lin[:, 1] = z[:, 2] * r[:, 0] - z[:, 0] * r[:, 2]
    lin[:, 2] = z[:, 0] * r[:, 1] - z[:, 1] * r[:, 0]
    qd = np.asarray(qd, float)
    if not every:
        lin = np.where(revolute[:, None], lin, z)
    return T, np.concatenate([qd @ lin, (qd * revolute) @ z])


def _limit_rows(robot, order: int) -> tuple:
    """The checked quantities (name, derivative row; -1: the torque) of a chain of ``order``
    and, as (quantities, dof) arrays, their limits (lo, hi), the limits with the slack
    (LIMIT_RTOL relative, LIMIT_ATOL absolute), and the centre and half-width the ratios are
    taken against (position: the range's; else 0 and the limit); quantities whose limits are
    all infinite are left out. Cached per robot and order."""
    lim = robot.limits
    table = [("position", 0, lim.q_min, lim.q_max), ("velocity", 1, -lim.v_max, lim.v_max),
             ("acceleration", 2, -lim.a_max, lim.a_max), ("jerk", 3, -lim.j_max, lim.j_max),
             ("torque", -1, -lim.tau_max, lim.tau_max)]  # fmt: skip
    keep = [row for row in table
            if row[1] <= order and (np.isfinite(row[2]).any() or np.isfinite(row[3]).any())]
    lo = np.array([row[2] for row in keep], float).reshape(-1, robot.dof)
    hi = np.array([row[3] for row in keep], float).reshape(-1, robot.dof)
    position = np.array([row[0] == "position" for row in keep], bool)[:, None]
    with np.errstate(invalid="ignore"):  # inf − inf where a position range is unbounded
        mid = np.where(position, 0.5 * (lo + hi), 0.0)
        half = np.where(position, 0.5 * (hi - lo), hi)
    slack = (lo - LIMIT_RTOL * np.abs(lo) - LIMIT_ATOL, hi + LIMIT_RTOL * np.abs(hi) + LIMIT_ATOL)
    # the ratios' centre and divisor where the half-width is finite (else 0 and 1: no inf − inf
    # and no 0/0 to silence), the ratio 0 where it is not
    finite = np.isfinite(half)
    mid_f = np.where(finite, mid, 0.0)
    half_f = np.where(finite & (half > 0), half, 1.0)
    for x in (lo, hi, mid, half, *slack, finite, mid_f, half_f):
        x.setflags(write=False)
    ratio = (mid_f, half_f, None if finite.all() else finite)
    return [(name, d) for name, d, _, _ in keep], lo, hi, slack, ratio


def limit_violations(robot, t: np.ndarray, D: np.ndarray, tau: np.ndarray | None
                     ) -> tuple[list[Violation], dict[str, float]]:  # fmt: skip
    """(violations, max_ratio) of the samples D (order+1, dof, N) at times t and torques tau
    (dof, N; None when no τ_max is finite): per joint and quantity the worst excess beyond the
    limit plus its slack (LIMIT_RTOL relative, LIMIT_ATOL absolute), and per quantity the
    largest |value| / limit (position: |q − mid| / half-range). Only a row's extremes decide
    (one max and one min over all samples of every derivative and of the torques), so only a
    row that breaks a limit is searched for its worst sample."""
    order = D.shape[0] - 1
    names, lo, hi, (slack_lo, slack_hi), (mid, half, finite) = _cached(
        _LIMIT_CACHE, (robot.fingerprint, order), lambda: _limit_rows(robot, order))
    if not names:
        return [], {}
    rows = [d for _, d in names]
    top = max(rows) + 1  # the derivatives checked (the control row n often is not)
    ext = np.empty((2, len(rows), D.shape[1]))  # each quantity's max and min, (quantities, dof)
    vmax, vmin = ext
    if rows[:top] == list(range(top)):  # every derivative up to the checked one: in place
        np.max(D[:top], axis=2, out=vmax[:top])
        np.min(D[:top], axis=2, out=vmin[:top])
    else:  # some derivative left out (no finite limit): their rows picked
        ds, picked = zip(*[(qi, D[d]) for qi, d in enumerate(rows) if d >= 0])
        vmax[list(ds)], vmin[list(ds)] = np.max(picked, axis=2), np.min(picked, axis=2)
    if rows[-1] == -1:
        assert tau is not None  # a torque row exists only where τ_max is finite
        np.max(tau, axis=1, out=vmax[-1])
        np.min(tau, axis=1, out=vmin[-1])
    worst = vmax - mid
    np.maximum(worst, mid - vmin, out=worst)
    worst /= half
    if finite is not None:
        worst[~finite] = 0.0
    ratios = dict(zip((name for name, _ in names), worst.max(axis=1).tolist()))
    out = []
    for qi, j in zip(*np.nonzero((vmax > slack_hi) | (vmin < slack_lo))):
        vals = D[rows[qi], j] if rows[qi] >= 0 or tau is None else tau[j]
        over = np.maximum(vals - slack_hi[qi, j], slack_lo[qi, j] - vals)
        i = int(np.argmax(over))
        v = float(vals[i])
        limit = float(hi[qi, j] if v > hi[qi, j] else lo[qi, j])
        out.append(Violation(robot.joint_names[j], int(j), names[qi][0], float(t[i]), v, limit))
    return out, ratios


def goal_errors_np(robot, target, q: np.ndarray, qd: np.ndarray):
    """:func:`~casadi_interp.task.goal.goal_errors` on the numpy FK and twist."""
    if isinstance(target, JointTarget):
        return goal_errors(robot, target, q, qd)
    T, tw = flange_pose_twist(robot, q, qd)
    return goal_errors(robot, target, q, qd, pose=T, flange_twist=tw)


def goals_only(traj, robot, target, ratios: dict[str, float], n_samples: int, *,
               via: tuple = ()) -> Check:  # fmt: skip
    """The Check of ``traj`` whose limits another implementation of this check found held on
    the same dense grid (the compiled C planner's, with its own Newton–Euler: ``ratios`` per
    quantity, ``n_samples``); the goal at T and at every via-point by the numpy FK here, as
    :func:`check` does. For a task without workspace or path constraints."""
    n = traj.order
    names = _cached(_LIMIT_CACHE, (robot.fingerprint, n), lambda: _limit_rows(robot, n))[0]
    end = traj.sample(traj.duration)[0]  # order 1: row 1 is u = q̇
    e, wp = _goal_part(traj, robot, target, via, end[0], end[1])
    return Check(violations=(), position_error=e.position, rotation_error=e.rotation,
                 twist_error=e.twist, max_ratio={nm: float(ratios[nm]) for nm, _ in names},
                 n_samples=int(n_samples), waypoint_errors=wp)  # fmt: skip


def _goal_part(traj, robot, target, via, q_end, qd_end) -> tuple:
    """(the goal's errors at T from the end state (q_end, qd_end), ((time, errors) per
    via-point) from ``traj`` at its times), by the numpy FK."""
    e = goal_errors_np(robot, target, q_end, qd_end)
    wp = []
    for w in via:
        Sw = traj.sample(w.time)[0]
        wp.append((w.time, goal_errors_np(robot, w.target, Sw[0], Sw[1])))
    return e, tuple(wp)


def check(traj, robot, target, points_per_interval: int = 50, rate: float = 1000.0, *,
          via: tuple = (), collision=None, paths=None) -> Check:  # fmt: skip
    """Sample ``traj`` at ≥ ``points_per_interval`` points per interval and at ≥ ``rate`` Hz:
    every limit, the workspace (``collision``: a task.CollisionSpec, exact distances), the
    path constraints (``paths``: a task.path_rows.PathSpec; :mod:`.paths`), the goal at T and
    every waypoint's goal at its time (numpy FK, within their tolerances).

    Everything is numpy, independent of the CasADi graphs the NLP is built from, and batched
    over the samples: the exact polynomial by one product per derivative
    (:meth:`~casadi_interp.motion.trajectory.Trajectory.dense_samples`), the torques by the batched
    spatial RNEA (:func:`~casadi_interp.robot.rnea.inverse_dynamics_cols`), the limits from
    each joint's extremes."""
    n = traj.order
    # (top+1, dof, N): q … the jerk (the checked derivatives; the control row of an order-4
    # chain is not)
    t, D = traj.dense_samples(points_per_interval, rate, top=min(n, 3))
    qdd = D[2] if n >= 2 else np.zeros_like(D[0])
    names = _cached(_LIMIT_CACHE, (robot.fingerprint, n), lambda: _limit_rows(robot, n))[0]
    torque = any(d == -1 for _, d in names)  # no finite τ_max: no torques to compute
    tau = rnea.inverse_dynamics_cols(robot, D[0], D[1], qdd) if torque else None
    out: list = []
    hits, ratios = limit_violations(robot, t, D, tau)
    out.extend(hits)
    clear: dict = {}
    if collision is not None:
        hits, clear = dense_check(robot, collision, t, D[0].T)
        out.extend(hits)
    worst: dict = {}
    if paths is not None:
        path_hits, worst = path_check(robot, paths, target, tuple(via), traj.duration, t, D)
        out.extend(path_hits)
    # order 1: row 1 is u = q̇
    e, wp = _goal_part(traj, robot, target, via, D[0, :, -1], D[1, :, -1])
    return Check(
        violations=tuple(out),
        position_error=e.position,
        rotation_error=e.rotation,
        twist_error=e.twist,
        max_ratio=ratios,
        n_samples=len(t),
        waypoint_errors=wp,
        clearance=clear,
        paths=worst,
    )
