"""Recursive Newton–Euler in plain numpy, batched over N samples at once.

The dense check (:func:`casadi_interp.check.verify.check`) uses it for ~2000 samples per plan. It is
written independently of the CasADi graphs the NLP is built from
(:func:`casadi_interp.symbolic.dynamics.rnea_expr` is a 3-vector recursion on SX): here the
recursion is Featherstone's spatial-vector RNEA (Rigid Body Dynamics Algorithms, table 5.1),

    v_i = X_i v_λ + S_i q̇_i,   a_i = X_i a_λ + S_i q̈_i + v_i ×ₘ S_i q̇_i,   a_0 = −a_gravity
    f_i = I_i a_i + v_i ×_f I_i v_i,   τ_i = S_iᵀ f_i,   f_λ += X_iᵀ f_i,

in each link's frame turned so that its joint axis is z. There X_i is a constant 6×6 matrix
followed by a rotation about z (revolute) or a shift along z (prismatic), which is linear in
(cos q, sin q) or in q: so each joint costs one BLAS product of the constant X_i with v and a
over all samples, then a few length-N array operations that turn (shift) the product's rows by
cos q_i, sin q_i (q_i). The bias force v ×_f I v is a constant matrix times the 12 products
ω_a ω_b (a ≤ b) and ω_a u_b (a, b about different axes: the terms u_a u_b and ω_a u_a cancel),
so it joins the inertia and the child's X_childᵀ f_child in one more product per joint. A
single state is the batch of one.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

from .._util import evict_lru

__all__ = ["inverse_dynamics", "inverse_dynamics_cols"]

# Spatial vectors are (6, …) arrays in the row order (ωz, ωx, vx, ωy, vy, vz): a rotation about
# z mixes the x rows 1:3 with the y rows 3:5 (contiguous blocks), a shift along z the linear
# rows 2 and 4 with the angular ones 3 and 1.
_ORDER = np.array([2, 0, 3, 1, 4, 5])  # row r holds component _ORDER[r] of (ω; v)
_P = np.eye(6)[_ORDER]
#: the bias products v_r v_s (rows r, s) that v ×_f I v has: the six ω_a ω_b and the six ω_a u_b
#: about different axes (u_a u_b and ω_a u_a have no part), in the order _rnea makes them
_PAIRS = ((0, 0), (1, 0), (2, 0), (3, 0), (4, 0), (3, 1), (4, 1), (5, 1), (1, 1), (2, 3), (3, 3),
          (5, 3))  # fmt: skip

_CACHE: OrderedDict[str, tuple] = OrderedDict()
_CACHE_SIZE = 16
#: per (robot fingerprint, N): spare work buffers of :func:`inverse_dynamics_cols` (a call
#: takes one set and puts it back, so concurrent calls never share one); reusing them spares
#: the allocator's fresh pages (some MB per dense check, otherwise about a third of its time)
_BUFFERS: OrderedDict[tuple[str, int], list] = OrderedDict()
_BUFFER_KEYS = 4


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -x[2], x[1]], [x[2], 0.0, -x[0]], [-x[1], x[0], 0.0]])


def _z_to(axis: np.ndarray) -> np.ndarray:
    """A rotation C whose third column is the unit ``axis`` (C = I for the z axis)."""
    a = np.asarray(axis, float)
    if np.array_equal(a, [0.0, 0.0, 1.0]):
        return np.eye(3)
    e = np.eye(3)[int(np.argmin(np.abs(a)))]
    u = np.cross(a, e)
    u /= np.linalg.norm(u)
    return np.column_stack([u, np.cross(a, u), a])


def _cross_force(v: np.ndarray) -> np.ndarray:
    """v ×_f as a 6×6 matrix on (n; f), for v = (ω; u)."""
    w, u = _skew(v[:3]), _skew(v[3:])
    return np.block([[w, u], [np.zeros((3, 3)), w]])


def _constants(robot) -> tuple:
    """(per joint (revolute?, X, H, its number k of bias products), (joint 0's X times the
    base acceleration, whether q_0 turns it)), in the row order above and the axis-aligned
    link frames; cached per robot fingerprint.

    X (6, 6): the constant part of the joint's transform (then turned about, or shifted along,
    z by q); H = [G | X_childᵀ]: G (6, 6 + k) = [I | bias coefficients of ω_a ω_b (a ≤ b) | of
    ω_a u_b about different axes] (k = 12; joint 0: k = 1, ω_z² alone) and the child's X (none
    for the last joint), on the rows [a; products; the child's force turned back about
    (shifted along) z]."""
    key = robot.fingerprint
    hit = _CACHE.get(key)
    if hit is not None:
        try:
            _CACHE.move_to_end(key)
        except KeyError:  # evicted by another thread meanwhile
            pass
        return hit
    joints = []
    C_parent = np.eye(3)
    eye = np.eye(6)
    for joint, link in zip(robot.joints, robot.links):
        C = _z_to(joint.axis)
        E = (C_parent.T @ joint.origin[:3, :3] @ C).T  # parent' → child' coordinates
        r = C_parent.T @ joint.origin[:3, 3]  # child origin in parent' coordinates
        X = _P @ np.block([[E, np.zeros((3, 3))], [-E @ _skew(r), E]]) @ _P.T
        c, m = C.T @ link.com, link.mass
        cx = _skew(c)
        Ic = C.T @ link.inertia @ C
        inertia = _P @ np.block([[Ic + m * cx @ cx.T, m * cx], [m * cx.T, m * np.eye(3)]]) @ _P.T
        bias = np.empty((6, 6, 6))  # (v ×_f I v)_k = Σ_ab bias[k, a, b] v_a v_b
        for a in range(6):
            bias[:, a, :] = _P @ _cross_force(_P.T @ eye[a]) @ _P.T @ inertia
        # ω_a u_a has no part in v ×_f I v (n: m (ω (u·c) − u (ω·c)), f: m ω × u), nor has
        # u_a u_b: their coefficients (zero to round-off) are left out
        bb = [bias[:, r, t] + bias[:, t, r] if r != t else bias[:, r, r] for r, t in _PAIRS]
        G = np.column_stack([inertia, *bb])
        joints.append((joint.kind == "revolute", X, G))
        C_parent = C
    a0 = np.zeros(6)
    a0[3:] = -(robot.base[:3, :3].T @ robot.gravity)  # gravity as an upward base acceleration
    rows = joints[0][1] @ (_P @ a0)  # joint 0's X on the base acceleration
    turned = bool(np.any(rows[1:5]) if joints[0][0] else rows[1] or rows[3])  # xy (ω_xy) rows
    # the force of joint i and the child's X_{i+1}ᵀ f_{i+1} in one product: H_i = [G_i | X_{i+1}ᵀ]
    # on the rows [a; products; the child's force]; joint 0 (v = S q̇) has one product, ω_z²
    fused = []
    for i, (revolute, X, G) in enumerate(joints):
        cols = G if i else G[:, :7]  # inertia, then ω_z ω_z first among the products
        H = np.hstack([cols, joints[i + 1][1].T]) if i + 1 < len(joints) else cols
        X, H = np.ascontiguousarray(X), np.ascontiguousarray(H)
        for x in (X, H):
            x.setflags(write=False)
        fused.append((revolute, X, H, cols.shape[1] - 6))
    rows.setflags(write=False)
    out = (tuple(fused), (rows, turned))
    _CACHE[key] = out
    evict_lru(_CACHE, _CACHE_SIZE)
    return out


def _cos_sin(q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(cos q, sin q) by the half angle, t = tan(q/2): cos = 2/(1 + t²) − 1, sin = t·2/(1 + t²),
    within 4e-16 of np.cos / np.sin at every angle (t is finite for every finite q), and ~6×
    cheaper than both where numpy's float64 tan is SIMD-vectorised and its cos and sin are
    not (numpy 2.4 on AMD EPYC: 0.03 against 0.18 ms for 6 × 2,005 angles)."""
    t = np.tan(0.5 * q)
    d = t * t
    d += 1.0
    np.divide(2.0, d, out=d)
    s = t
    s *= d
    d -= 1.0
    return d, s


def inverse_dynamics_cols(robot, q, qd, qdd) -> np.ndarray:
    """τ (m, N) for joint positions, velocities and accelerations of shape (m, N) (one column
    per sample: the layout of the dense check)."""
    q, qd, qdd = (np.asarray(x, float) for x in (q, qd, qdd))
    m, N = q.shape
    joints, (base_rows, turned) = _constants(robot)
    key = (robot.fingerprint, N)
    pool = _BUFFERS.get(key)
    if pool is None:
        pool = _BUFFERS[key] = []
        evict_lru(_BUFFERS, _BUFFER_KEYS)
    try:
        bufs = pool.pop()
    except IndexError:  # none spare: this call's own
        bufs = [np.empty((H.shape[1], 2 * N)) for _, _, H, _ in joints]
    try:
        return _rnea(joints, base_rows, turned, q, qd, qdd, bufs)
    finally:
        pool.append(bufs)


def _rnea(joints, rows, turned, q, qd, qdd, Zs) -> np.ndarray:
    """:func:`inverse_dynamics_cols` in the buffers Zs: per joint (6 + k + 6, 2N), the rows
    [W = (v | a) (v in the first N columns); the k bias products; the child's force turned back
    (the last N columns)], so that the next joint's input W and this joint's
    [a; products; child] are views."""
    m, N = q.shape
    c, s = _cos_sin(q)
    rates = np.concatenate((qd, qdd), axis=1)  # (q̇ | q̈): what S adds to (v | a)
    t1, t2 = np.empty((2, 2, N)), np.empty((2, 2, N))
    for i, (revolute, X, _, _) in enumerate(joints):
        Z = Zs[i]
        W = Z[0:6]
        v, a = W[:, :N], W[:, N:]
        z = 0 if revolute else 5  # the row of S_i
        if i == 0:  # the base is at rest: v = S q̇, a = X a0 (turned) + S q̈, no v ×ₘ S q̇
            v[:] = 0.0
            a[:] = rows[:, None]
            if revolute and turned:  # Rz(q)ᵀ: (x, y) → (c x + s y, c y − s x)
                for ix, iy in ((1, 3), (2, 4)):
                    np.multiply(rows[ix], c[0], out=a[ix])
                    a[ix] += rows[iy] * s[0]
                    np.multiply(rows[iy], c[0], out=a[iy])
                    a[iy] -= rows[ix] * s[0]
            elif turned:  # shifted along z: u_xy += q (ω_y, −ω_x)
                a[2] += rows[3] * q[0]
                a[4] -= rows[1] * q[0]
            v[z] = qd[0]
            a[z] += qdd[0]
            if revolute:  # v = S q̇ alone: of the bias products only ω_z² is not zero
                np.multiply(qd[0], qd[0], out=Z[6, N:])
            else:
                Z[6, N:] = 0.0
            continue
        np.matmul(X, Zs[i - 1][0:6], out=W)  # v and a alike
        if revolute:  # Rz(q)ᵀ on the (x, y) rows of ω and u: (c x + s y, c y − s x)
            x, y = W[1:3].reshape(2, 2, N), W[3:5].reshape(2, 2, N)
            np.multiply(y, s[i], out=t1)
            np.multiply(x, s[i], out=t2)
            x *= c[i]
            x += t1
            y *= c[i]
            y -= t2
        else:  # shifted by q along z: u_xy += q (ω_y, −ω_x)
            W[2].reshape(2, N)[:] += W[3].reshape(2, N) * q[i]
            W[4].reshape(2, N)[:] -= W[1].reshape(2, N) * q[i]
        W[z] += rates[i]
        # a += v ×ₘ S q̇: ω × ẑ and v × ẑ (revolute), ω × ẑ on the linear part (prismatic)
        if revolute:  # (x, y) += q̇ (y, −x) for ω and u
            np.multiply(v[3:5], qd[i], out=t1[0])
            a[1:3] += t1[0]
            np.multiply(v[1:3], qd[i], out=t1[0])
            a[3:5] -= t1[0]
        else:
            a[2] += qd[i] * v[3]
            a[4] -= qd[i] * v[1]
        P = Z[6:18, N:]  # the products of _PAIRS
        np.multiply(v[0:5], v[0], out=P[0:5])
        np.multiply(v[3:6], v[1], out=P[5:8])
        np.multiply(v[1], v[1], out=P[8])
        np.multiply(v[2:4], v[3], out=P[9:11])
        np.multiply(v[5], v[3], out=P[11])
    tau = np.empty((m, N))
    for i in reversed(range(m)):
        revolute, _, H, _ = joints[i]
        # f_i = G [a; products] + X_{i+1}ᵀ (the child's force turned back), made in the
        # parent's rows for f_i turned back (joint 0: its own)
        f = Zs[i - 1][6 + joints[i - 1][3] :, N:] if i else np.empty((6, N))
        np.matmul(H, Zs[i][:, N:], out=f)
        tau[i] = f[0] if revolute else f[5]  # Sᵀ f: the moment about / the force along z
        if i == 0:
            break
        if revolute:  # Rz(q): (x, y) → (c x − s y, s x + c y), in place
            x, y, tx, ty = f[1:3], f[3:5], t1[0], t2[0]
            np.multiply(y, s[i], out=tx)
            np.multiply(x, s[i], out=ty)
            x *= c[i]
            x -= tx
            y *= c[i]
            y += ty
        else:  # shifted back along z: n_xy += q (−f_y, f_x)
            f[1] -= q[i] * f[4]
            f[3] += q[i] * f[2]
    return tau


def inverse_dynamics(robot, q, qd, qdd) -> np.ndarray:
    """τ (N, m) for joint positions, velocities and accelerations q, qd, qdd of shape (N, m)
    (or (m,): one sample, returned as (1, m))."""
    q, qd, qdd = (np.ascontiguousarray(np.atleast_2d(np.asarray(x, float)).T)
                  for x in (q, qd, qdd))  # (m, N), contiguous rows  # fmt: skip
    return inverse_dynamics_cols(robot, q, qd, qdd).T
