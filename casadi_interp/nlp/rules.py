"""The NLP's rules, stated once for every engine.

Every lowering of the problem — the symbolic one (:mod:`casadi_interp.nlp.problem`, solved by
Ipopt, sqpmethod and SLSQP), the dense SQP's numeric rows (:mod:`casadi_interp.solvers.sqp`)
and the generated C planner's data — takes from here:

- where the limits are enforced: the constraint points (``cp`` per interval and every knot);
- each limit family of eq. (13): which derivative, its scale, its bounds with the margin
  (position: 10 % of the margin times half the range; the others: ``1 − margin`` of the scaled
  limit), and the first-interval rule (a start at, or within the margin of, a limit stays
  plannable: on the first interval the start's own value is allowed);
- the torque family (τ/τ_max, the same margin and first-interval rule);
- the distance rows' bound (the clearance plus 1 mm + 10 % of it: the exact distance dips
  between constraint points; the dense check uses the clearance itself);
- the path constraints' margin at the constraint points (:data:`PATH_MARGIN`);
- the smoothness objective: which derivative (or the torque), integrated exactly by
  Gauss–Legendre with n + 1 nodes per interval.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: stage 1 (eq. 12 at the knots): this many seeded perturbed guesses, each
#: STAGE1_SCALE · N(0, 1) per control (:func:`perturbed_guess`), until one ends with a loss
#: at most STAGE1_STALLED: solved (the paper reports 6.27e-12), or near enough that stage 2
#: starts from it, where the next guesses mostly land on the same branch (of 21 trial-0
#: ends in (1e-12, 1e-4] on UR5/Panda/IRB-120 targets a later trial solved 2), so they are
#: not run (70 plans per robot: SQP iterations UR5 1744 -> 1550, Panda 2134 -> 1980,
#: IRB-120 2336 -> 1397, every plan still made). A best loss above STAGE1_STALLED is a local
#: minimum whose end state is no goal. The generated C planner is written with the same.
STAGE1_TRIALS = 3
STAGE1_SCALE = 0.1
STAGE1_STALLED = 1e-4
#: stage 1's step bound: no Gauss–Newton step moves a revolute joint's position at T by more
#: than STAGE1_STEP [rad] (a prismatic joint's by STAGE1_STEP / 2π of its range): the step's
#: first trial length is cut to that (:func:`stage1_step`; ``sqp_core.Options.step_max``).
#: Uncut, the first steps from a start far from the goal (the UR5's stretched q = 0 is
#: singular) jumped 3-4 rad, onto branches the velocity limits then held in a local minimum
STAGE1_STEP = 1.0
#: the seeds of the perturbed guesses: GUESS_SEED + trial
GUESS_SEED = 1000
#: the ridge on the steered guess's quadratic (planning.seed.steer_controls; the C planner's
#: steer): its KKT system stays solvable where a derivative's weight vanishes
STEER_REG = 1e-12


def perturbed_guess(trial: int, n: int, scale: float = STAGE1_SCALE) -> np.ndarray:
    """The ``trial``-th perturbed guess (n,): scale · N(0, 1), seeded GUESS_SEED + trial."""
    return scale * np.random.default_rng(GUESS_SEED + trial).standard_normal(n)


def stage1_step(robot) -> np.ndarray:
    """(m,) the largest change of each joint's q(T) per stage-1 step (:data:`STAGE1_STEP`)."""
    span = robot.limits.q_max - robot.limits.q_min
    prismatic = np.where(np.isfinite(span), STAGE1_STEP / (2 * np.pi) * span, np.inf)
    return np.array([STAGE1_STEP if j.kind == "revolute" else float(p)
                     for j, p in zip(robot.joints, prismatic)])  # fmt: skip


#: the derivative the smoothness objective integrates, by name (jounce: the control, n)
SMOOTHNESS_ORDER = {"acceleration": 2, "jerk": 3, "jounce": None}


def smoothness_order(spec) -> int | None:
    """r of S(U) = Σ_i ∫ |q^(r)|² dt: jerk 3, acceleration 2, jounce n (capped at n); None
    for "torque" (S = Σ_i ∫ |τ/τ_max|² dt, at the same nodes)."""
    if spec.smoothness == "torque":
        return None
    r = SMOOTHNESS_ORDER[spec.smoothness]
    return spec.order if r is None else min(r, spec.order)


@lru_cache(maxsize=16)
def quadrature(npts: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on [0, 1] (exact for degree ≤ 2·npts − 1); computed
    once per npts, read-only."""
    x, w = np.polynomial.legendre.leggauss(npts)
    nodes, weights = 0.5 * (x + 1), 0.5 * w
    nodes.flags.writeable = weights.flags.writeable = False
    return nodes, weights


def point_fractions(spec) -> list[float]:
    """The constraint points of one interval as fractions of it, the knot (1.0) last."""
    c = spec.constraint_points
    return [(j + 1) / (c + 1) for j in range(c + 1)]


def point_times(spec) -> np.ndarray:
    """Every constraint point as a fraction of T, in time order (interval-major)."""
    k = spec.intervals
    return np.array([(i + f) / k for i in range(k) for f in point_fractions(spec)])


def first_interval(times, intervals: int) -> np.ndarray:
    """Which constraint points (times as fractions of T) lie on the first interval."""
    return np.asarray(times, float) <= 1.0 / intervals + 1e-12


@dataclass(frozen=True)
class Family:
    """One limit family of eq. (13): lo ≤ q^(order)_j / scale_j ≤ hi at every constraint
    point, for the joints in ``joints`` (those with a finite scale and a finite bound);
    ``order`` None is the torque family (τ / scale)."""

    name: str
    order: int | None
    scale: np.ndarray  # (m,)
    lo: np.ndarray  # (m,) with the margin
    hi: np.ndarray  # (m,)

    @property
    def joints(self) -> np.ndarray:
        finite = np.isfinite(self.lo) | np.isfinite(self.hi)
        return np.flatnonzero(np.isfinite(self.scale) & finite)

    def bounds(self, times, intervals: int, start=None,
               joints=None) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
        """(lo, hi), each (points, len(joints)): the bounds at every constraint point, on the
        first interval never tighter than ``start`` (the start's own value of this family,
        (m,), unscaled; None: no relaxation); ``joints`` default :attr:`joints`."""
        J = self.joints if joints is None else np.asarray(joints)
        P = len(times)
        lo, hi = np.tile(self.lo[J], (P, 1)), np.tile(self.hi[J], (P, 1))
        if start is not None:
            self.relax(lo, hi, start, first_interval(times, intervals), J)
        return lo, hi

    def relax(self, lo, hi, start, first, joints) -> None:
        """The first-interval rule in place on the bounds (lo, hi) of :meth:`bounds`: on the
        rows ``first`` never tighter than ``start`` (unscaled, (m,)) on the ``joints``."""
        x0 = np.asarray(start, float)[joints] / self.scale[joints]
        if self.order is None:  # torque: a symmetric bound
            hi[first] = np.maximum(hi[first], np.abs(x0))
            lo[first] = -hi[first]
        else:
            lo[first] = np.minimum(lo[first], x0)
            hi[first] = np.maximum(hi[first], x0)


def limit_families(limits, spec) -> list[Family]:
    """The joint-limit families that are linear in U (position, velocity, and acceleration /
    jerk where some joint has a finite one and the chain has that derivative), margin applied."""
    mg, n, m = float(spec.margin), spec.order, limits.q_max.size
    half = 0.5 * (limits.q_max - limits.q_min)
    shrink = mg * 0.1 * np.where(np.isfinite(half), half, 0.0)  # inf·0 warns: no inf inside
    one = np.full(m, 1.0 - mg)
    out = [Family("position", 0, np.ones(m), limits.q_min + shrink, limits.q_max - shrink),
           Family("velocity", 1, np.asarray(limits.v_max, float), -one, one)]  # fmt: skip
    for r, name, lim in ((2, "acceleration", limits.a_max), (3, "jerk", limits.j_max)):
        lim = np.broadcast_to(np.asarray(lim, float), (m,))
        if np.any(np.isfinite(lim)) and n >= r:
            out.append(Family(name, r, lim, -one, one))
    return out


def torque_family(limits, spec) -> Family:
    """|τ_j / τ_max,j| ≤ 1 − margin for the joints with a finite τ_max."""
    one = np.where(np.isfinite(limits.tau_max), 1.0 - float(spec.margin), np.inf)
    return Family("torque", None, torque_scale(limits), -one, one)


def torque_scale(limits) -> np.ndarray:
    """τ_max where finite, else 1: what the torque rows divide by."""
    tmax = np.asarray(limits.tau_max, float)
    return np.where(np.isfinite(tmax), tmax, 1.0)


def distance_bound(clearance: float) -> float:
    """The distance rows' lower bound at the constraint points for a ``clearance`` [m]."""
    return clearance + 0.001 + 0.1 * clearance


#: the path constraints' margin at the constraint points: each bound tightened by this
#: fraction (a box's faces by min(it · half-width, 1 mm)), as the distances have theirs: the
#: exact motion moves between the points; the dense check uses the bounds themselves
PATH_MARGIN = 0.1


#: the rows q^(r)(T) = 0 of end "smooth": r = 2 … n − 1
def smooth_end_orders(spec) -> range:
    return range(2, spec.order)


def limit_bounds(limits, spec, X0: np.ndarray | None,
                 tau0: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of the limit rows at every constraint point, joint-major (joint, point): each
    linear family, then the torque; with the start state X0 (order, dof) and its torque tau0
    the first-interval rule relaxes them (None: a start inside every limit)."""
    pt = point_times(spec)
    lo, hi = [], []
    for fam in limit_families(limits, spec):
        r = int(fam.order)  # type: ignore[arg-type]  # the linear families have one
        start = X0[r] if X0 is not None and r < spec.order else None
        a, b = fam.bounds(pt, spec.intervals, start)
        lo.append(a.T.ravel())
        hi.append(b.T.ravel())
    a, b = torque_family(limits, spec).bounds(pt, spec.intervals, tau0)
    return np.concatenate(lo + [a.T.ravel()]), np.concatenate(hi + [b.T.ravel()])
