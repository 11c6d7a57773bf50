"""The tests' independent references, in one home: the elementary homogeneous transforms (rx, rz,
tr), plain-numpy DH forward kinematics (any DH table; the IRB-120 reference table), Pinocchio
models (the IRB-120 by hand from the reference JSON, any DH table, a URDF chain reduced to the
robot's joints, with a payload), SciPy's quintic. The witnessed random targets (the witness
rule) and the elementary transforms have one home each in ``benchmarks/`` (``random_targets.py``,
``transforms.py``), re-exported here for the tests.

Pinocchio is imported inside the builders: it is an optional test-only dependency, and the
tests that need it skip without it (``pytest.importorskip``)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from scipy.interpolate import BPoly

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
if str(BENCH) not in sys.path:
    sys.path.insert(0, str(BENCH))

from random_targets import witnessed_targets  # noqa: E402
from transforms import rx, rz, tr  # noqa: E402

DATA = Path(__file__).resolve().parent / "data"  # every test input lives in the repository
REFERENCE = DATA / "irb120_reference.json"
UR5 = DATA / "ur5.urdf"

__all__ = ["DATA", "REFERENCE", "UR5", "PinIRB120", "dh_rows", "numpy_dh_fk", "numpy_fk",
           "pin_dh", "pin_q", "pin_reduced", "pin_urdf_rnea", "pin_v", "pin_with_payload",
           "quintic_bpoly", "rx", "rz", "tr", "witnessed_targets"]  # fmt: skip


def dh_rows() -> list[dict]:
    return json.loads(REFERENCE.read_text())["links"]


def _dh(theta, d, a, alpha) -> np.ndarray:
    ct, st, ca_, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [
            [ct, -st * ca_, st * sa, a * ct],
            [st, ct * ca_, -ct * sa, a * st],
            [0, sa, ca_, d],
            [0, 0, 0, 1.0],
        ]  # fmt: skip
    )


def numpy_dh_fk(rows, q, convention="standard", base=None, tool=None) -> np.ndarray:
    """T = base · A_1(q_1) ⋯ A_n(q_n) · tool, each A_i written out from its definition."""
    T = np.eye(4) if base is None else np.asarray(base, float)
    for r, qi in zip(rows, q):
        prismatic = r.get("kind", "revolute") == "prismatic"
        theta = r.get("offset", 0.0) + (0.0 if prismatic else qi)
        d = r["d"] + (qi if prismatic else 0.0)
        if convention == "standard":
            A = rz(theta) @ tr(z=d) @ tr(x=r["a"]) @ rx(r["alpha"])
        else:
            A = rx(r["alpha"]) @ tr(x=r["a"]) @ rz(theta) @ tr(z=d)
        T = T @ A
    return T @ (np.eye(4) if tool is None else np.asarray(tool, float))


def numpy_fk(q) -> np.ndarray:
    """Standard DH, A_i = Rz(θ) Tz(d) Tx(a) Rx(α), written out independently of the library."""
    T = np.eye(4)
    for qi, row in zip(q, dh_rows()):
        T = T @ _dh(qi + row["offset"], row["d"], row["a"], row["alpha"])
    return T


class PinIRB120:
    """Pinocchio model of the IRB-120 from the DH table (torques and flange twist oracle)."""

    def __init__(self):
        import pinocchio as pin

        self.pin = pin
        model = pin.Model()
        parent, placement = 0, pin.SE3.Identity()
        for i, row in enumerate(dh_rows()):
            jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"j{i + 1}")
            post = pin.SE3(_dh(0.0, row["d"], row["a"], row["alpha"]))
            inertia = pin.Inertia(row["mass"], np.array(row["com"]), np.array(row["inertia"]))
            model.appendBodyToJoint(jid, post.act(inertia), pin.SE3.Identity())
            parent, placement = jid, post
        self.flange = model.addFrame(
            pin.Frame("flange", parent, 0, placement, pin.FrameType.OP_FRAME)
        )
        model.gravity.linear = np.array([0.0, 0.0, -9.81])
        self.model, self.data = model, model.createData()

    def rnea(self, q, qd, qdd) -> np.ndarray:
        return self.pin.rnea(self.model, self.data, q, qd, qdd).copy()

    def pose_twist(self, q, qd):
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, q, qd)
        pin.updateFramePlacements(self.model, self.data)
        T = self.data.oMf[self.flange].homogeneous.copy()
        v = pin.getFrameVelocity(self.model, self.data, self.flange, pin.LOCAL_WORLD_ALIGNED)
        return T, np.r_[v.linear, v.angular]


# ---- Pinocchio models -------------------------------------------------------------------------


def pin_dh(rows, convention, base, tool, gravity):
    """A Pinocchio model of the DH table: joint i's frame before its motion is the previous
    DH 'post' transform times Rz(offset)·Tz(d) (standard) or the whole Craig row (modified);
    each link's inertia is placed at its DH frame {i} and transformed by Pinocchio itself.
    Returns (model, flange frame id)."""
    import pinocchio as pin

    model = pin.Model()
    parent, post_prev = 0, base
    for i, r in enumerate(rows):
        offset = r.get("offset", 0.0)
        if convention == "standard":
            pre, post = rz(offset) @ tr(z=r["d"]), tr(x=r["a"]) @ rx(r["alpha"])
        else:
            pre = rx(r["alpha"]) @ tr(x=r["a"]) @ rz(offset) @ tr(z=r["d"])
            post = np.eye(4)
        jm = pin.JointModelPZ() if r.get("kind") == "prismatic" else pin.JointModelRZ()
        jid = model.addJoint(parent, jm, pin.SE3(post_prev @ pre), f"j{i + 1}")
        inertia = pin.Inertia(r["mass"], np.array(r["com"]), np.array(r["inertia"]))
        model.appendBodyToJoint(jid, inertia, pin.SE3(post))
        parent, post_prev = jid, post
    fid = model.addFrame(pin.Frame("flange", parent, pin.SE3(post_prev @ tool), pin.OP_FRAME))
    model.gravity = pin.Motion(np.r_[gravity, 0.0, 0.0, 0.0])
    return model, fid


def pin_q(model, robot, q: np.ndarray) -> np.ndarray:
    """Our angles/positions → Pinocchio's configuration (cos/sin for continuous joints)."""
    import pinocchio as pin

    qp = pin.neutral(model)
    for i, name in enumerate(robot.joint_names):
        jm = model.joints[model.getJointId(name)]
        if jm.nq == 2 and jm.nv == 1:
            qp[jm.idx_q : jm.idx_q + 2] = np.cos(q[i]), np.sin(q[i])
        else:
            qp[jm.idx_q] = q[i]
    return qp


def pin_v(model, robot, v: np.ndarray) -> np.ndarray:
    """Our joint velocities (or accelerations) → Pinocchio's tangent vector."""
    out = np.zeros(model.nv)
    for i, name in enumerate(robot.joint_names):
        out[model.joints[model.getJointId(name)].idx_v] = v[i]
    return out


def pin_reduced(path: Path, robot):
    """Pinocchio's model of the URDF ``path`` with every joint off the robot's chain locked at
    zero."""
    import pinocchio as pin

    full = pin.buildModelFromUrdf(str(path))
    keep = set(robot.joint_names)
    lock = [i for i in range(1, full.njoints) if full.names[i] not in keep]
    model = pin.buildReducedModel(full, lock, pin.neutral(full)) if lock else full
    assert model.nv == robot.dof
    assert [model.names[i] for i in range(1, model.njoints)] == list(robot.joint_names)
    return model


def pin_with_payload(path: Path, robot, mass, com, inertia, frame="tool0", base="base_link"):
    """Pinocchio's URDF chain with a payload appended to the last joint at ``frame``, gravity
    given in ``base`` axes: (model, data)."""
    import pinocchio as pin

    model = pin_reduced(path, robot)
    f = model.frames[model.getFrameId(frame)]
    jid = model.getJointId(robot.joint_names[-1])
    assert f.parentJoint == jid
    model.appendBodyToJoint(jid, pin.Inertia(mass, np.asarray(com), np.asarray(inertia)),
                            f.placement)  # fmt: skip
    data = model.createData()
    fb = model.getFrameId(base)
    pin.framesForwardKinematics(model, data, pin.neutral(model))
    model.gravity.linear = data.oMf[fb].rotation @ robot.gravity
    return model, data


def pin_urdf_rnea(path: Path):
    """τ(q, q̇, q̈) of Pinocchio's model of the whole URDF ``path``."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    return lambda q, qd, qdd: pin.rnea(model, data, q, qd, qdd).copy()


# ---- trajectories -----------------------------------------------------------------------------


def quintic_bpoly(q0, q1, v1, T, t):
    """The quintic from rest at q0 to (q1, v1, q̈ = 0) at T by SciPy's Bernstein construction
    (independent of random_targets' monomial coefficients): q, q̇, q̈ at times t."""
    zero = np.zeros_like(q0)
    poly = BPoly.from_derivatives([0.0, T], [np.stack([q0, zero, zero]), np.stack([q1, v1, zero])])
    return poly(t), poly.derivative(1)(t), poly.derivative(2)(t)
