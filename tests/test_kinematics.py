"""Forward kinematics, geometric Jacobian and twist (paper eq. 8) against independent references:
the IRB-120 oracle file, finite differences, plain-numpy DH products and hand-derived formulas."""

from __future__ import annotations

import math

import numpy as np
import pytest

import casadi_interp as ci

from .oracles import numpy_dh_fk, rx, tr

# ---- independent plain-numpy DH -------------------------------------------------------------


def vee(W: np.ndarray) -> np.ndarray:
    return np.array([W[2, 1], W[0, 2], W[1, 0]])


def fd_jacobian(robot: ci.Robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of FK: rows [dp/dq_i; vee(dR/dq_i · Rᵀ)]."""
    R0 = robot.fk(q)[:3, :3]
    J = np.zeros((6, robot.dof))
    for i in range(robot.dof):
        e = np.zeros(robot.dof)
        e[i] = h
        Tp, Tm = robot.fk(q + e), robot.fk(q - e)
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ R0.T
        assert np.allclose(W, -W.T, atol=1e-7), "dR/dq Rᵀ must be skew (FD sanity)"
        J[3:, i] = vee(W)
    return J


def standard_to_modified(rows, tool=None):
    """The same physical arm in modified (Craig) DH: row i takes α, a of row i − 1, the
    standard frame {i} is the modified frame {i} moved by P_i = Tx(a_i)·Rx(α_i), so COM and
    tensor are re-expressed, and the last P_n becomes part of the tool."""
    out, prev_a, prev_alpha = [], 0.0, 0.0
    for r in rows:
        P = tr(x=r["a"]) @ rx(r["alpha"])
        R = P[:3, :3]
        m = dict(r)
        m["a"], m["alpha"] = prev_a, prev_alpha
        m["com"] = (R @ np.asarray(r["com"]) + P[:3, 3]).tolist()
        m["inertia"] = (R @ np.asarray(r["inertia"]) @ R.T).tolist()
        out.append(m)
        prev_a, prev_alpha = r["a"], r["alpha"]
    last = tr(x=prev_a) @ rx(prev_alpha)
    return out, last @ (np.eye(4) if tool is None else tool)


def reference_rows(reference) -> list[dict]:
    """DH rows of the oracle file (independent of our TOML) as robot_from_dh mappings."""
    keys = ("d", "a", "alpha", "offset", "q_min", "q_max", "tau_max", "mass", "com", "inertia")
    return [{k: link[k] for k in keys} | {"v_max": link["qd_max"]} for link in reference["links"]]


def random_q(robot: ci.Robot, seed: int, count: int = 8):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-math.pi, math.pi, robot.dof) for _ in range(count)]


# ---- the IRB-120 oracle -----------------------------------------------------------------------


def test_fk_matches_reference_on_all_samples(irb120, reference):
    assert len(reference["samples"]) == 50
    for s in reference["samples"]:
        np.testing.assert_allclose(
            irb120.fk(s["q"]), np.array(s["T"]), rtol=0, atol=1e-9, err_msg=f"sample {s['index']}"
        )


def test_jacobian_matches_reference_on_all_samples(irb120, reference):
    for s in reference["samples"]:
        np.testing.assert_allclose(
            irb120.jacobian(s["q"]), np.array(s["J"]), rtol=0, atol=1e-9,
            err_msg=f"sample {s['index']}",
        )  # fmt: skip


def test_twist_matches_reference_on_all_samples(irb120, reference):
    for s in reference["samples"]:
        np.testing.assert_allclose(
            irb120.twist(s["q"], s["qd"]), np.array(s["twist"]), rtol=0, atol=1e-9,
            err_msg=f"sample {s['index']}",
        )  # fmt: skip


def test_irb120_home_pose_is_errata_item_1(irb120):
    """At q = 0 the flange is at (0.340, 0, 0.739) m with identity orientation (errata 1)."""
    T = irb120.fk(np.zeros(6))
    np.testing.assert_allclose(T[:3, 3], [0.340, 0.0, 0.739], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], np.eye(3), atol=1e-12)


def test_builtin_fk_equals_numpy_dh_product_of_reference_table(irb120, reference):
    rows = reference_rows(reference)
    for q in random_q(irb120, 3):
        np.testing.assert_allclose(irb120.fk(q), numpy_dh_fk(rows, q), atol=1e-12)


# ---- finite differences and numpy DH on random robots -----------------------------------------

ROBOT_KINDS = [
    pytest.param(dict(seed=1), id="std-revolute"),
    pytest.param(dict(seed=2, convention="modified"), id="mod-revolute"),
    pytest.param(dict(seed=3, prismatic=(1,), base_tool=True), id="std-prismatic-base-tool"),
    pytest.param(
        dict(seed=4, n=5, convention="modified", prismatic=(0, 3), base_tool=True),
        id="mod-prismatic-base-tool",
    ),
]


def test_irb120_jacobian_equals_central_differences_of_fk(irb120):
    for q in random_q(irb120, 11):
        np.testing.assert_allclose(irb120.jacobian(q), fd_jacobian(irb120, q), atol=1e-6)


@pytest.mark.parametrize("kw", ROBOT_KINDS)
def test_random_robot_jacobian_equals_central_differences_of_fk(make_random_robot, kw):
    robot = make_random_robot(**kw)
    for q in random_q(robot, 12):
        np.testing.assert_allclose(robot.jacobian(q), fd_jacobian(robot, q), atol=1e-6)


@pytest.mark.parametrize("convention", ["standard", "modified"])
@pytest.mark.parametrize("prismatic", [(), (0, 2)])
def test_random_robot_fk_equals_numpy_dh_product(
    make_dh_rows, make_transform, convention, prismatic
):
    rows = make_dh_rows(21, n=5, prismatic=prismatic)
    base, tool = make_transform(1), make_transform(2)
    robot = ci.robot_from_dh("r", rows, convention=convention, base=base, tool=tool)
    for q in random_q(robot, 13):
        np.testing.assert_allclose(
            robot.fk(q), numpy_dh_fk(rows, q, convention, base, tool), atol=1e-12
        )


@pytest.mark.parametrize("kw", ROBOT_KINDS)
def test_fk_is_a_rigid_transform(make_random_robot, kw):
    robot = make_random_robot(**kw)
    for q in random_q(robot, 14):
        T = robot.fk(q)
        assert T.shape == (4, 4)
        np.testing.assert_allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-12)
        assert np.linalg.det(T[:3, :3]) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_array_equal(T[3], [0, 0, 0, 1])


@pytest.mark.parametrize("kw", ROBOT_KINDS)
def test_twist_is_jacobian_times_qd_and_fk_twist_agrees(make_random_robot, kw):
    robot = make_random_robot(**kw)
    rng = np.random.default_rng(15)
    for q in random_q(robot, 15, count=5):
        qd = rng.uniform(-2, 2, robot.dof)
        tw = robot.twist(q, qd)
        assert tw.shape == (6,)
        np.testing.assert_allclose(tw, robot.jacobian(q) @ qd, atol=1e-12)
        T, tw2 = robot.symbolic["fk_twist"](q, qd)
        np.testing.assert_allclose(np.asarray(T), robot.fk(q), atol=1e-14)
        np.testing.assert_allclose(np.asarray(tw2).ravel(), tw, atol=1e-14)


def test_twist_linear_part_is_flange_velocity_by_finite_difference(irb120):
    """v = d/dt p(q + t q̇) at t = 0 (central difference), ω = vee(Ṙ Rᵀ)."""
    rng = np.random.default_rng(16)
    h = 1e-6
    for q in random_q(irb120, 16, count=5):
        qd = rng.uniform(-2, 2, 6)
        Tp, Tm = irb120.fk(q + h * qd), irb120.fk(q - h * qd)
        v = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        w = vee((Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ irb120.fk(q)[:3, :3].T)
        np.testing.assert_allclose(irb120.twist(q, qd), np.r_[v, w], atol=1e-6)


# ---- hand-derived small arms ------------------------------------------------------------------


def test_standard_planar_two_link_fk_and_jacobian_by_hand():
    a1, a2 = 0.7, 0.45
    robot = ci.robot_from_dh("planar", [dict(d=0.0, a=a1, alpha=0.0), dict(d=0.0, a=a2, alpha=0.0)])
    for q1, q2 in np.random.default_rng(17).uniform(-math.pi, math.pi, (8, 2)):
        c1, s1, c12, s12 = math.cos(q1), math.sin(q1), math.cos(q1 + q2), math.sin(q1 + q2)
        T = np.array(
            [
                [c12, -s12, 0, a1 * c1 + a2 * c12],
                [s12, c12, 0, a1 * s1 + a2 * s12],
                [0, 0, 1, 0],
                [0, 0, 0, 1],
            ]
        )
        J = np.array(
            [
                [-a1 * s1 - a2 * s12, -a2 * s12],
                [a1 * c1 + a2 * c12, a2 * c12],
                [0, 0],
                [0, 0],
                [0, 0],
                [1, 1],
            ]
        )
        np.testing.assert_allclose(robot.fk([q1, q2]), T, atol=1e-14)
        np.testing.assert_allclose(robot.jacobian([q1, q2]), J, atol=1e-14)


def test_modified_dh_two_link_fk_by_hand():
    """Craig DH, rows (α0 = 0, a0 = 0, d1 = h), (α1 = −90°, a1 = a, d2 = d), tool Tx(L):
    T = Rz(q1)Tz(h) · Rx(−90°)Tx(a)Rz(q2)Tz(d) · Tx(L), multiplied out by hand."""
    h, a, d, L = 0.3, 0.25, 0.12, 0.4
    rows = [dict(d=h, a=0.0, alpha=0.0), dict(d=d, a=a, alpha=-math.pi / 2)]
    robot = ci.robot_from_dh("craig2", rows, convention="modified", tool=tr(x=L))
    for q1, q2 in np.random.default_rng(18).uniform(-math.pi, math.pi, (8, 2)):
        c1, s1, c2, s2 = math.cos(q1), math.sin(q1), math.cos(q2), math.sin(q2)
        R = np.array([[c1 * c2, -c1 * s2, -s1], [s1 * c2, -s1 * s2, c1], [-s2, -c2, 0.0]])
        p = np.array([c1 * a - s1 * d, s1 * a + c1 * d, h]) + L * R[:, 0]
        T = robot.fk([q1, q2])
        np.testing.assert_allclose(T[:3, :3], R, atol=1e-14)
        np.testing.assert_allclose(T[:3, 3], p, atol=1e-14)
        # joint 1 turns about base z at the origin, joint 2 about the column-2 axis of R
        # through the point Rz(q1)·(a, d, h)
        p2 = np.array([c1 * a - s1 * d, s1 * a + c1 * d, h])
        z1, z2 = np.array([0, 0, 1.0]), R[:, 2]
        J = np.vstack(
            [np.column_stack([np.cross(z1, p), np.cross(z2, p - p2)]), np.column_stack([z1, z2])]
        )
        np.testing.assert_allclose(robot.jacobian([q1, q2]), J, atol=1e-14)


def test_planar_arm_standard_and_modified_descriptions_agree():
    """One planar arm two ways: standard frames sit at the link ends (COM shifted by −a_i),
    modified frames at the joints, the last link length goes into the tool."""
    a1, a2, lc1, lc2 = 0.6, 0.5, 0.25, 0.2
    inert = [np.diag([0.01, 0.02, 0.03]), np.diag([0.02, 0.01, 0.025])]
    std = ci.robot_from_dh(
        "std",
        [
            dict(d=0, a=a1, alpha=0, mass=1.5, com=[lc1 - a1, 0, 0], inertia=inert[0]),
            dict(d=0, a=a2, alpha=0, mass=0.8, com=[lc2 - a2, 0, 0], inertia=inert[1]),
        ],
        gravity=(0, -9.81, 0),
    )
    mod = ci.robot_from_dh(
        "mod",
        [
            dict(d=0, a=0, alpha=0, mass=1.5, com=[lc1, 0, 0], inertia=inert[0]),
            dict(d=0, a=a1, alpha=0, mass=0.8, com=[lc2, 0, 0], inertia=inert[1]),
        ],
        convention="modified",
        tool=tr(x=a2),
        gravity=(0, -9.81, 0),
    )
    rng = np.random.default_rng(19)
    for _ in range(6):
        q, qd, qdd = (rng.uniform(-2, 2, 2) for _ in range(3))
        np.testing.assert_allclose(std.fk(q), mod.fk(q), atol=1e-14)
        np.testing.assert_allclose(std.jacobian(q), mod.jacobian(q), atol=1e-14)
        np.testing.assert_allclose(
            std.inverse_dynamics(q, qd, qdd), mod.inverse_dynamics(q, qd, qdd), atol=1e-12
        )


@pytest.mark.parametrize("source", ["irb120", "random-with-prismatic"])
def test_standard_and_modified_dh_of_the_same_arm_agree(reference, make_dh_rows, source):
    """A standard table converted to Craig's form gives the same fk, J, τ and M."""
    if source == "irb120":
        rows, tool = reference_rows(reference), None
    else:
        rows, tool = make_dh_rows(31, n=5, prismatic=(2,)), tr(0.1, -0.05, 0.2) @ rx(0.3)
    mrows, mtool = standard_to_modified(rows, tool)
    std = ci.robot_from_dh("s", rows, tool=tool)
    mod = ci.robot_from_dh("m", mrows, convention="modified", tool=mtool)
    rng = np.random.default_rng(20)
    for _ in range(6):
        q, qd, qdd = (rng.uniform(-2, 2, std.dof) for _ in range(3))
        np.testing.assert_allclose(std.fk(q), mod.fk(q), atol=1e-13)
        np.testing.assert_allclose(std.jacobian(q), mod.jacobian(q), atol=1e-13)
        np.testing.assert_allclose(
            std.inverse_dynamics(q, qd, qdd), mod.inverse_dynamics(q, qd, qdd), atol=1e-11
        )
        np.testing.assert_allclose(std.mass_matrix(q), mod.mass_matrix(q), atol=1e-12)
