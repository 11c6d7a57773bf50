"""Inverse dynamics τ = M q̈ + C q̇ + G (paper eq. 11): the IRB-120 oracle, structural properties
of rigid-body dynamics, a textbook closed form, and Pinocchio on random DH robots."""

from __future__ import annotations

import math

import numpy as np
import pytest

import casadi_interp as ci

from .oracles import pin_dh

ROBOTS = ["irb120", "rand4-std", "rand4-mod-prismatic", "rand5-std-base-tool"]


@pytest.fixture(params=ROBOTS)
def robot(request, irb120, make_random_robot) -> ci.Robot:
    return {
        "irb120": lambda: irb120,
        "rand4-std": lambda: make_random_robot(41),
        "rand4-mod-prismatic": lambda: make_random_robot(42, convention="modified", prismatic=(1,)),
        "rand5-std-base-tool": lambda: make_random_robot(43, n=5, base_tool=True),
    }[request.param]()


def states(robot: ci.Robot, seed: int, count: int = 8):
    rng = np.random.default_rng(seed)
    return [tuple(rng.uniform(-2, 2, robot.dof) for _ in range(3)) for _ in range(count)]


def close(a, b, atol=1e-10, rtol=1e-12, msg=""):
    np.testing.assert_allclose(a, b, atol=atol, rtol=rtol, err_msg=msg)


# ---- the IRB-120 oracle -----------------------------------------------------------------------


def _check_reference(reference, field, compute):
    assert len(reference["samples"]) == 50
    for s in reference["samples"]:
        q, qd, qdd = (np.array(s[k]) for k in ("q", "qd", "qdd"))
        close(compute(q, qd, qdd), np.array(s[field]), atol=1e-9, rtol=0, msg=f"#{s['index']}")


def test_inverse_dynamics_matches_reference_tau(irb120, reference):
    _check_reference(reference, "tau", irb120.inverse_dynamics)


def test_mass_matrix_matches_reference_M(irb120, reference):
    _check_reference(reference, "M", lambda q, qd, qdd: irb120.mass_matrix(q))


def test_gravity_torque_matches_reference_G(irb120, reference):
    _check_reference(reference, "G", lambda q, qd, qdd: irb120.gravity_torque(q))


def test_coriolis_matrix_times_qd_matches_reference_c(irb120, reference):
    _check_reference(reference, "c", lambda q, qd, qdd: irb120.coriolis_matrix(q, qd) @ qd)


# ---- structural properties (IRB-120 and random DH robots) -------------------------------------


def test_tau_is_affine_in_qdd_with_slope_M(robot):
    """τ(q, q̇, q̈) = M(q) q̈ + τ(q, q̇, 0): RNEA against the Euler–Lagrange M."""
    for q, qd, qdd in states(robot, 1):
        tau0 = robot.inverse_dynamics(q, qd, np.zeros(robot.dof))
        close(robot.inverse_dynamics(q, qd, qdd), robot.mass_matrix(q) @ qdd + tau0)


def test_mass_matrix_is_symmetric_positive_definite(robot):
    for q, _, _ in states(robot, 2):
        M = robot.mass_matrix(q)
        assert M.shape == (robot.dof, robot.dof)
        close(M, M.T, atol=1e-14)
        assert np.linalg.eigvalsh(M).min() > 0


def test_rnea_equals_euler_lagrange_form(robot):
    """RNEA τ == M q̈ + C q̇ + G to 1e-10."""
    for q, qd, qdd in states(robot, 3):
        el = robot.mass_matrix(q) @ qdd + robot.coriolis_matrix(q, qd) @ qd
        close(robot.inverse_dynamics(q, qd, qdd), el + robot.gravity_torque(q))


def test_symbolic_lagrange_dynamics_equals_rnea(robot):
    f = robot.symbolic["lagrange_dynamics"]
    for q, qd, qdd in states(robot, 4):
        close(np.asarray(f(q, qd, qdd)).ravel(), robot.inverse_dynamics(q, qd, qdd))


def test_mdot_minus_2c_is_skew_symmetric(robot):
    """N = Ṁ − 2C with Ṁ = dM/dt along q̇ by central differences: N + Nᵀ = 0."""
    h = 1e-5
    for q, qd, _ in states(robot, 5):
        Mdot = (robot.mass_matrix(q + h * qd) - robot.mass_matrix(q - h * qd)) / (2 * h)
        N = Mdot - 2 * robot.coriolis_matrix(q, qd)
        scale = max(1.0, np.abs(Mdot).max())
        close(N + N.T, np.zeros_like(N), atol=1e-7 * scale, rtol=0)
        assert np.abs(N).max() > 1e-6 * scale  # the test is not vacuous: N itself is not 0


def test_gravity_torque_is_tau_at_rest(robot):
    """G(q) == τ(q, 0, 0)."""
    z = np.zeros(robot.dof)
    for q, _, _ in states(robot, 6):
        close(robot.gravity_torque(q), robot.inverse_dynamics(q, z, z))


def test_gravity_torque_is_curl_free(robot):
    """G = ∂V/∂q is a gradient field, so its Jacobian (central differences of τ(q, 0, 0),
    i.e. RNEA, not the Lagrange G) is symmetric."""
    z = np.zeros(robot.dof)
    h = 1e-6
    for q, _, _ in states(robot, 7, count=4):
        cols = [
            (robot.inverse_dynamics(q + h * e, z, z) - robot.inverse_dynamics(q - h * e, z, z))
            / (2 * h)
            for e in np.eye(robot.dof)
        ]
        Jg = np.column_stack(cols)
        scale = max(1.0, np.abs(Jg).max())
        close(Jg, Jg.T, atol=1e-6 * scale, rtol=0)


def test_zero_gravity_robot_has_zero_gravity_torque(make_random_robot):
    robot = make_random_robot(44, gravity=(0.0, 0.0, 0.0))
    for q, _, _ in states(robot, 8, count=4):
        close(robot.gravity_torque(q), np.zeros(robot.dof), atol=1e-14)


def test_massless_arm_needs_no_torque(make_dh_rows):
    rows = [dict(r, mass=0.0, inertia=np.zeros((3, 3))) for r in make_dh_rows(45)]
    robot = ci.robot_from_dh("ghost", rows)
    for q, qd, qdd in states(robot, 9, count=4):
        close(robot.inverse_dynamics(q, qd, qdd), np.zeros(4), atol=1e-14)


# ---- planar two-link arm: Spong's closed form ------------------------------------------------


def spong_two_link(q, qd, qdd, m1, m2, l1, lc1, lc2, I1, I2, g):
    """Spong, Hutchinson & Vidyasagar, Robot Modeling and Control, §7.4.2 (planar elbow arm,
    gravity along −y, COM at lc_i on link i, I_i about the COM's z axis)."""
    q1, q2 = q
    c2, s2 = math.cos(q2), math.sin(q2)
    d11 = m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I1 + I2
    d12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
    d22 = m2 * lc2**2 + I2
    h = -m2 * l1 * lc2 * s2
    phi1 = (m1 * lc1 + m2 * l1) * g * math.cos(q1) + m2 * lc2 * g * math.cos(q1 + q2)
    phi2 = m2 * lc2 * g * math.cos(q1 + q2)
    tau1 = d11 * qdd[0] + d12 * qdd[1] + h * qd[1] ** 2 + 2 * h * qd[0] * qd[1] + phi1
    tau2 = d12 * qdd[0] + d22 * qdd[1] - h * qd[0] ** 2 + phi2
    M = np.array([[d11, d12], [d12, d22]])
    return np.array([tau1, tau2]), M, np.array([phi1, phi2])


@pytest.mark.parametrize("vertical_via", ["gravity_minus_y", "base_rotated_gravity_minus_z"])
def test_planar_two_link_matches_spong_closed_form(vertical_via):
    m1, m2, l1, l2, lc1, lc2, I1, I2, g = 1.3, 0.9, 0.55, 0.4, 0.3, 0.17, 0.021, 0.013, 9.81
    # standard DH: frame {i} sits at the distal end of link i, x along the link
    rows = [
        dict(d=0, a=l1, alpha=0, mass=m1, com=[lc1 - l1, 0, 0], inertia=np.diag([0.4, 0.5, I1])),
        dict(d=0, a=l2, alpha=0, mass=m2, com=[lc2 - l2, 0, 0], inertia=np.diag([0.3, 0.2, I2])),
    ]
    if vertical_via == "gravity_minus_y":
        robot = ci.robot_from_dh("elbow", rows, gravity=(0.0, -g, 0.0))
    else:  # base = Rx(+90°): the arm's +y axis points up along the world's +z
        base = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
        robot = ci.robot_from_dh("elbow", rows, gravity=(0.0, 0.0, -g), base=base)
    rng = np.random.default_rng(10)
    for _ in range(10):
        q, qd, qdd = (rng.uniform(-3, 3, 2) for _ in range(3))
        tau, M, G = spong_two_link(q, qd, qdd, m1, m2, l1, lc1, lc2, I1, I2, g)
        close(robot.inverse_dynamics(q, qd, qdd), tau, atol=1e-12)
        close(robot.mass_matrix(q), M, atol=1e-12)
        close(robot.gravity_torque(q), G, atol=1e-12)


def test_single_pendulum_closed_form():
    """One revolute joint, point mass m at distance l: τ = m l² q̈ + m g l cos q (gravity −y)."""
    m, l, g = 2.0, 0.7, 9.81
    robot = ci.robot_from_dh("pend", [dict(d=0, a=l, alpha=0, mass=m)], gravity=(0, -g, 0))
    for q, qd, qdd in np.random.default_rng(11).uniform(-3, 3, (6, 3)):
        tau = robot.inverse_dynamics([q], [qd], [qdd])
        assert tau.shape == (1,)
        assert tau[0] == pytest.approx(m * l * l * qdd + m * g * l * math.cos(q), abs=1e-12)


# ---- Pinocchio on random DH robots ------------------------------------------------------------


@pytest.mark.parametrize(
    "seed, convention, prismatic",
    [(51, "standard", ()), (52, "modified", ()), (53, "standard", (0, 2)), (54, "modified", (3,))],
)
def test_random_robot_matches_pinocchio(make_dh_rows, make_transform, seed, convention, prismatic):
    pin = pytest.importorskip("pinocchio")
    rows = make_dh_rows(seed, n=5, prismatic=prismatic)
    base, tool = make_transform(seed), make_transform(seed + 1)
    gravity = np.random.default_rng(seed).normal(size=3) * 5
    robot = ci.robot_from_dh("r", rows, convention, gravity=gravity, base=base, tool=tool)
    model, fid = pin_dh(rows, convention, base, tool, gravity)
    data = model.createData()
    for q, qd, qdd in states(robot, seed):
        pin.framesForwardKinematics(model, data, q)
        close(robot.fk(q), data.oMf[fid].homogeneous, atol=1e-12)
        J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
        close(robot.jacobian(q), J, atol=1e-12)
        close(robot.inverse_dynamics(q, qd, qdd), pin.rnea(model, data, q, qd, qdd))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        close(robot.mass_matrix(q), M)
        G = pin.computeGeneralizedGravity(model, data, q)
        close(robot.gravity_torque(q), G)
        c = pin.nonLinearEffects(model, data, q, qd) - G
        close(robot.coriolis_matrix(q, qd) @ qd, c)
