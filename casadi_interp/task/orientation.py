"""A target's orientation from the one form it is given in: a matrix, URDF roll-pitch-yaw,
Euler angles of any sequence or a unit quaternion (w, x, y, z)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .._util import as_rotation, check_angles, finite_vec3
from ..errors import TargetError
from ..rotation import euler_to_matrix, quat_to_matrix, rpy_to_matrix

EULER_SEQS = ("XYZ", "XZY", "YXZ", "YZX", "ZXY", "ZYX", "xyz", "xzy", "yxz", "yzx", "zxy", "zyx")


def _vec3(value: Any, what: str) -> np.ndarray:
    return finite_vec3(value, what, TargetError)


def orientation_matrix(orientation: Any, rpy: Any = None, euler: Any = None,
                       euler_seq: str = "XYZ", quat: Any = None,
                       axis: Any = None) -> np.ndarray | None:  # fmt: skip
    """The rotation matrix (3x3, checked and orthonormal) of the one form given, None when
    none is (``axis``: a tool-axis goal, which gives no matrix but counts as the one form);
    rpy: R = Rz(yaw) Ry(pitch) Rx(roll); euler with euler_seq (upper case intrinsic, e.g.
    "XYZ": R = Rx(a) Ry(b) Rz(c); lower case extrinsic); quat normalised."""
    given = [k for k, v in (("orientation", orientation), ("rpy", rpy), ("euler", euler),
                            ("quat", quat), ("axis", axis)) if v is not None]  # fmt: skip
    if len(given) > 1:
        raise TargetError(f"give the orientation once (one of orientation, rpy, euler, quat,"
                          f" axis); got {given}")  # fmt: skip
    R: Any
    if rpy is not None:
        check_angles(_vec3(rpy, "rpy"), "rpy")
        R = rpy_to_matrix(_vec3(rpy, "rpy"))
    elif euler is not None:
        if euler_seq not in EULER_SEQS:
            raise TargetError(f"euler_seq: {euler_seq!r} is not valid; valid: {EULER_SEQS}")
        check_angles(_vec3(euler, "euler"), "euler")
        R = euler_to_matrix(euler_seq, _vec3(euler, "euler"))
    elif quat is not None:
        qa = np.asarray(quat, dtype=float)
        if qa.shape != (4,) or not np.all(np.isfinite(qa)):
            raise TargetError(f"quat: expected 4 finite numbers (w, x, y, z), got {quat!r}")
        nq = np.linalg.norm(qa)
        if nq < 1e-9:
            raise TargetError(f"quat: {qa.tolist()} has zero norm; need a unit quaternion")
        R = quat_to_matrix(qa / nq)
    else:
        R = orientation
    return None if R is None else as_rotation(R, "orientation", TargetError)
