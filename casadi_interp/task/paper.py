"""The paper's goal: its Table IV target and its pose angles (errata item 4)."""

from __future__ import annotations

import numpy as np

from .target import Target


def paper_target() -> Target:
    """Table IV of the paper, with the Euler convention of the errata (item 4):
    R = Rx(0.0382) Ry(−0.3131) Rz(−1.9557)."""
    return Target(
        position=np.array([-0.0813, 0.2866, 0.1322]),
        euler=(0.0382, -0.3131, -1.9557),
        euler_seq="XYZ",
        linear_velocity=[-0.1532, 0.1648, 0.1582],
        angular_velocity=[0.1769, 0.0309, 0.0487],
    )


def paper_euler(R, atan2=np.arctan2, sqrt=np.sqrt):
    """The paper's pose angles (roll, pitch, yaw) of R = Rx(roll) Ry(pitch) Rz(yaw), errata
    item 4. Pass casadi's atan2/sqrt to build a graph."""
    roll = atan2(-R[1, 2], R[2, 2])
    pitch = atan2(R[0, 2], sqrt(R[1, 2] ** 2 + R[2, 2] ** 2))
    yaw = atan2(-R[0, 1], R[0, 0])
    return roll, pitch, yaw
