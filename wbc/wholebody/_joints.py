"""Joint bookkeeping shared by the tasks and limits: names -> columns of nu, bounded joints."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.errors import UnknownNameError
from wbc.kinematics import ReducedCoordinates
from wbc.robot import Robot

BASE_ENTRIES = ("base_v", "base_omega")


def joint_columns(robot: Robot, joints: Sequence[str] | None) -> tuple[tuple[str, ...], np.ndarray]:
    """The named joints (default: every joint in nu but the base) and their columns of nu.

    Raises:
        UnknownNameError: A joint that is not an entry of nu.
    """
    names = ReducedCoordinates.of(robot).names
    movable = [n for n in names if n not in BASE_ENTRIES]
    joints = tuple(movable if joints is None else joints)
    for j in joints:
        if j not in movable:
            raise UnknownNameError("joint", j, movable)
    return joints, np.array([names.index(j) for j in joints], dtype=np.int64)


def bounded_joints(robot: Robot, joints: Sequence[str] | None
                   ) -> tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]:
    """The joints among ``joints`` with finite position limits.

    Returns:
        ``(names, columns of nu, lower, upper)`` [rad | m].
    """
    names, cols = joint_columns(robot, joints)
    lo, hi = robot.position_limits
    iq = np.array([robot.joint_q(j).start for j in names], dtype=np.int64)
    keep = np.isfinite(lo[iq]) & np.isfinite(hi[iq])
    kept = tuple(n for n, k in zip(names, keep, strict=True) if k)
    return (kept, cols[keep], lo[iq][keep].copy(),
            hi[iq][keep].copy())
