"""Shared fixtures for the robot-model tests: the built-in IRB-120, its reference oracle, and
factories for random DH robots (all randomness through np.random.default_rng(seed)); a quick
IRB-120 plan and a hand-made result for the figures' tests."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import casadi_interp as ci

REFERENCE = Path(__file__).resolve().parent / "data" / "irb120_reference.json"


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random 3x3 rotation (QR of a Gaussian matrix, sign-fixed, det +1)."""
    Q, R = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.diag(R))
    if np.linalg.det(Q) < 0:
        Q[:, 0] = -Q[:, 0]
    return Q


def random_transform(rng: np.random.Generator, scale: float = 0.3) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = random_rotation(rng)
    T[:3, 3] = rng.uniform(-scale, scale, 3)
    return T


def random_body_inertia(rng: np.random.Generator, mass: float) -> np.ndarray:
    """Tensor of a solid box of random size in a random orientation: SPD and physical."""
    x, y, z = rng.uniform(0.02, 0.3, 3)
    principal = mass / 12 * np.array([y * y + z * z, x * x + z * z, x * x + y * y])
    R = random_rotation(rng)
    return R @ np.diag(principal) @ R.T


def random_dh_rows(seed: int, n: int = 4, prismatic: tuple[int, ...] = ()) -> list[dict]:
    """DH rows (SI units, any convention) with random geometry, masses and SPD inertias."""
    rng = np.random.default_rng(seed)
    rows = []
    for i in range(n):
        mass = float(rng.uniform(0.3, 3.0))
        rows.append(
            dict(
                d=float(rng.uniform(-0.4, 0.4)),
                a=float(rng.uniform(-0.4, 0.4)),
                alpha=float(rng.uniform(-math.pi, math.pi)),
                offset=float(rng.uniform(-math.pi, math.pi)),
                kind="prismatic" if i in prismatic else "revolute",
                q_min=-math.pi,
                q_max=math.pi,
                v_max=float(rng.uniform(1.0, 5.0)),
                tau_max=float(rng.uniform(5.0, 50.0)),
                mass=mass,
                com=rng.uniform(-0.2, 0.2, 3).tolist(),
                inertia=random_body_inertia(rng, mass).tolist(),
            )
        )
    return rows


@pytest.fixture(scope="session")
def reference() -> dict:
    """The independent IRB-120 oracle (Pinocchio / RTB / numpy, see reference/README.md)."""
    return json.loads(REFERENCE.read_text())


@pytest.fixture(scope="session")
def irb120() -> ci.Robot:
    return ci.load_robot("irb120")


@pytest.fixture
def make_random_robot():
    """Factory: make(seed, n=4, convention="standard", prismatic=(), base_tool=False)."""

    def make(seed, n=4, convention="standard", prismatic=(), base_tool=False, gravity=None):
        rng = np.random.default_rng(seed + 1000)
        extra = {}
        if base_tool:
            extra = dict(base=random_transform(rng), tool=random_transform(rng))
        g = rng.normal(size=3) * 4 if gravity is None else gravity
        rows = random_dh_rows(seed, n, prismatic)
        return ci.robot_from_dh(f"rand{seed}", rows, convention=convention, gravity=g, **extra)

    return make


@pytest.fixture
def make_states():
    """Factory: make(robot, count, seed) → list of (q, qd, qdd) uniformly in [-2, 2]."""

    def make(robot, count=10, seed=0):
        rng = np.random.default_rng(seed)
        n = robot.dof
        return [tuple(rng.uniform(-2, 2, n) for _ in range(3)) for _ in range(count)]

    return make


@pytest.fixture
def make_dh_rows():
    """Factory: make(seed, n=4, prismatic=()) → list of random DH row dicts (SI units)."""
    return random_dh_rows


@pytest.fixture
def make_transform():
    """Factory: make(seed) → a random rigid transform (4, 4)."""
    return lambda seed: random_transform(np.random.default_rng(seed))


@pytest.fixture(scope="session")
def planned_irb120():
    """A quick IRB-120 plan, drawn by the figures' tests (test_plots_*.py): a pose and twist
    reached by q* = (0.3, 0.2, -0.2, 0.1, 0.3, 0.2)."""
    robot = ci.load_robot("irb120")
    q = np.array([0.3, 0.2, -0.2, 0.1, 0.3, 0.2])
    tw = robot.twist(q, 0.1 * q)
    target = ci.Target.from_pose(robot.fk(q), tw[:3], tw[3:])
    return ci.plan(robot, target, 2.0)


def handmade_result(make_random_robot, order=2, intervals=3, seed=3, attempts=None):
    """A PlanResult built by hand (no solver): a 3-joint robot with a prismatic joint."""
    robot = make_random_robot(seed, n=3, prismatic=(1,))
    rng = np.random.default_rng(seed)
    start = np.zeros((order, 3))
    start[0] = [0.1, 0.05, -0.1]
    traj = ci.Trajectory(1.5, start, rng.normal(size=(intervals, 3)), robot=robot)
    T = robot.fk(traj.position(1.5)[0])
    target = ci.Target.from_pose(T)
    if attempts is None:
        attempts = (ci.AttemptRecord("reach", "Solve_Succeeded", True, 3,
                                     loss_history=(1.0, 1e-3, 0.0, 1e-20),
                                     objective_history=(2.0, 1.5, 1.2, 1.1),
                                     violation_history=(0.5, 1e-3, 1e-9, 0.0)),)  # fmt: skip
    return ci.PlanResult(
        success=True, status="solved", violations=(), loss=1e-20, iterations=3,
        solve_time=0.01, build_time=0.1, loss_history=np.array([1.0, 1e-3, 0.0, 1e-20]),
        controls=traj.controls, trajectory=traj, target=target, robot=robot,
        attempts=attempts, winner=attempts[-1].name if attempts else "",
    )  # fmt: skip
