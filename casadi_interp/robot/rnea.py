"""Recursive Newton–Euler in plain numpy, batched over N samples at once.

The dense check (:func:`casadi_interp.check.verify.check`) uses it for ~2000 samples per plan. It is
written independently of the CasADi graphs the NLP is built from
(:func:`casadi_interp.symbolic.dynamics.rnea_expr` is a 3-vector recursion on SX): here the
recursion is Featherstone's spatial-vector RNEA (Rigid Body Dynamics Algorithms, table 5.1),

    v_i = X_i v_λ + S_i q̇_i,   a_i = X_i a_λ + S_i q̈_i + v_i ×ₘ S_i q̇_i,   a_0 = −a_gravity
    f_i = I_i a_i + v_i ×_f I_i v_i,   τ_i = S_iᵀ f_i,   f_λ += X_iᵀ f_i,

in each link's frame turned so that its joint axis is z. There X_i is a constant 6×6 matrix
followed by a rotation about z (revolute) or a shift along z (prismatic), which is linear in
(cos q, sin q) or in q: so each joint costs one BLAS product of constant stacked matrices over
all samples, then a few length-N array operations that scale the product's rows by cos q_i,
sin q_i or q_i. The bias force v ×_f I v is a constant matrix times the 18 products ω_a ω_b and
ω_a u_b (the terms u_a u_b cancel), so it joins the inertia in one more product. A single state
is the batch of one.
"""

from __future__ import annotations

from collections import OrderedDict

import numpy as np

__all__ = ["inverse_dynamics", "inverse_dynamics_cols"]

# Spatial vectors are (6, …) arrays in the row order (ωz, ωx, ωy, vx, vy, vz): ω is rows 0:3,
# the linear part rows 3:6, a rotation about z mixes the pairs (x, y) of rows 1:5 only and a
# shift along z rows 3:5 only.
_ORDER = np.array([2, 0, 1, 3, 4, 5])  # row r holds component _ORDER[r] of (ω; v)
_P = np.eye(6)[_ORDER]
_J = np.array([[0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1], [0, 0, -1, 0]], float)  # (y, −x)
_W, _U = np.arange(3), np.arange(3, 6)  # rows of ω and of the linear part

_CACHE: OrderedDict[str, tuple] = OrderedDict()
_CACHE_SIZE = 16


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
    """(per joint (revolute?, forward F, force G, backward B), (joint 0's F times the base
    acceleration, whether q_0 turns it, the column of ω_z² in G)), in the row order above and
    the axis-aligned link frames; cached per robot fingerprint.

    F (10 or 8, 6): [J X_xy; X] (revolute: the xy rows scaled by cos, sin) or [K X; X]
    (prismatic, scaled by q); G (6, 24): [I | bias coefficients of ω_a ω_b | of ω_a u_b];
    B (6, 10 or 8): X_iᵀ with the rotation about (shift along) z, on the rows
    [c f_xy; s f_xy; f_z] or [f; q f_vy; q f_vx]."""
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
        ww = bias[:, _W[:, None], _W[None, :]].reshape(6, 9)
        wu = (bias[:, _W[:, None], _U[None, :]] + bias[:, _U[None, :], _W[:, None]]).reshape(6, 9)
        G = np.ascontiguousarray(np.hstack([inertia, ww, wu]))
        XT = X.T
        if joint.kind == "revolute":  # Rz(q)ᵀ: (x, y) → c (x, y) + s (y, −x), rows 1:5
            F = np.vstack([_J @ X[1:5], X])
            B = np.hstack([XT[:, 1:5], -XT[:, 1:5] @ _J, XT[:, 0:1], XT[:, 5:6]])
        else:  # shifted by q along z: v_xy += q (ω_y, −ω_x); back: n_xy += q (−f_y, f_x)
            K = np.zeros((2, 6))
            K[0, 2], K[1, 1] = 1.0, -1.0
            F = np.vstack([K @ X, X])
            B = np.hstack([XT, -XT[:, 1:2], XT[:, 2:3]])
        joints.append((joint.kind == "revolute", F, G, B))
        C_parent = C
    a0 = np.zeros(6)
    a0[3:] = -(robot.base[:3, :3].T @ robot.gravity)  # gravity as an upward base acceleration
    rows = joints[0][1] @ (_P @ a0)  # joint 0's F on the base acceleration
    turned = joints[0][0] and bool(np.any(rows[0:4]) or np.any(rows[5:9]))
    zz = 6  # the column of ω_z ω_z in G
    out = (tuple(joints), (rows, turned, zz))
    _CACHE[key] = out
    while len(_CACHE) > _CACHE_SIZE:
        try:
            _CACHE.popitem(last=False)
        except KeyError:  # emptied by another thread meanwhile
            break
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
    joints, (base_rows, turned, zz) = _constants(robot)
    c, s = _cos_sin(q)
    # per joint one buffer Z (p + 24, 2N): rows [the p rows scaled by sin q or q; W = (v | a)
    # (6 rows, v in the first N columns); the 18 bias products (last N columns)], so that
    # the next joint's input W and this joint's [a; products] are views
    tmp = np.empty((4, 2, N))
    forces = []
    Z = None
    for i, (revolute, F, G, _) in enumerate(joints):
        p = 4 if revolute else 2
        z = 0 if revolute else 5  # the row of S_i
        Zn = np.empty((p + 24, 2 * N))
        W = Zn[p : p + 6]
        v, a = W[:, :N], W[:, N:]
        if i == 0:  # the base is at rest: v = S q̇, a = X a0 (turned) + S q̈, no v ×ₘ S q̇
            v[:] = 0.0
            a[:] = base_rows[p:, None]
            if revolute and turned:
                np.multiply.outer(base_rows[p + 1 : p + 5], c[0], out=a[1:5])
                a[1:5] += np.multiply.outer(base_rows[0:4], s[0])
            elif not revolute:
                a[3:5] += np.multiply.outer(base_rows[0:2], q[0])
            v[z] = qd[0]
            a[z] += qdd[0]
            # v = S q̇ alone: of the bias products only ω_z² (revolute) is not zero
            f = G[:, 0:6] @ a
            if revolute:
                f += np.multiply.outer(G[:, zz], qd[0] * qd[0])
            forces.append(f)
            Z = Zn
            continue
        assert Z is not None  # set by joint 0's branch
        pp = Z.shape[0] - 24
        np.matmul(F, Z[pp : pp + 6], out=Zn[: p + 6])
        if revolute:  # (x, y) rows of v and a alike: c · X W + s · J X W
            xy = W[1:5].reshape(4, 2, N)
            xy *= c[i]
            np.multiply(Zn[0:4].reshape(4, 2, N), s[i], out=tmp)
            xy += tmp
        else:
            W[3:5].reshape(2, 2, N)[:] += Zn[0:2].reshape(2, 2, N) * q[i]
        v[z] += qd[i]
        a[z] += qdd[i]
        # a += v ×ₘ S q̇: ω × ẑ and v × ẑ (revolute), ω × ẑ on the linear part (prismatic)
        if revolute:
            a[1:5:2] += qd[i] * v[2:5:2]
            a[2:5:2] -= qd[i] * v[1:5:2]
        else:
            a[3] += qd[i] * v[2]
            a[4] -= qd[i] * v[1]
        products = Zn[p + 6 :, N:].reshape(2, 3, 3, N)
        np.multiply(v[0:3, None], v[None, 0:3], out=products[0])
        np.multiply(v[0:3, None], v[None, 3:6], out=products[1])
        forces.append(G @ Zn[p:, N:])  # G [a; products]
        Z = Zn
    tau = np.empty((m, N))
    back = np.empty((10, N))
    for i in reversed(range(m)):
        revolute, _, _, B = joints[i]
        f = forces[i]
        tau[i] = f[0] if revolute else f[5]  # Sᵀ f: the moment about / the force along z
        if i == 0:
            break
        if revolute:
            np.multiply(f[1:5], c[i], out=back[0:4])
            np.multiply(f[1:5], s[i], out=back[4:8])
            back[8] = f[0]
            back[9] = f[5]
            forces[i - 1] += B @ back
        else:
            back[0:6] = f
            np.multiply(f[4], q[i], out=back[6])
            np.multiply(f[3], q[i], out=back[7])
            forces[i - 1] += B @ back[:8]
    return tau


def inverse_dynamics(robot, q, qd, qdd) -> np.ndarray:
    """τ (N, m) for joint positions, velocities and accelerations q, qd, qdd of shape (N, m)
    (or (m,): one sample, returned as (1, m))."""
    q, qd, qdd = (np.ascontiguousarray(np.atleast_2d(np.asarray(x, float)).T)
                  for x in (q, qd, qdd))  # (m, N), contiguous rows  # fmt: skip
    return inverse_dynamics_cols(robot, q, qd, qdd).T
