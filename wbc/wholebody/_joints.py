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


class JointReader:
    """Positions of named joints from and into q by index arithmetic (every control tick).

    A revolute or prismatic joint is ``q[i]``; a continuous one (nq = 2, (cos, sin)) is
    ``atan2(q[i + 1], q[i])`` in (-pi, pi], written back as ``(cos, sin)``.
    """

    def __init__(self, robot: Robot, joints: Sequence[str]):
        self.joints = tuple(joints)
        self._iq = np.array([robot.joint_q(j).start for j in self.joints], dtype=np.int64)
        self._cont = np.array([robot.is_continuous(j) for j in self.joints], dtype=bool)
        self._ic = self._iq[self._cont]
        self._rev = ~self._cont
        self._ir = self._iq[self._rev]
        self._i_cont = np.flatnonzero(self._cont)
        self._i_rev = np.flatnonzero(self._rev)

    def positions(self, q: np.ndarray) -> np.ndarray:
        """The joints' positions (n,) [rad | m]."""
        out = q[self._iq].astype(float)
        if self._ic.size:
            out[self._i_cont] = np.arctan2(q[self._ic + 1], q[self._ic])
        return out

    def write(self, q: np.ndarray, positions: np.ndarray) -> None:
        """Write the joints' positions (n,) [rad | m] into q in place (as ``Robot.set_joint``)."""
        q[self._ir] = positions[self._i_rev]
        if self._ic.size:
            angles = positions[self._i_cont]
            q[self._ic] = np.cos(angles)
            q[self._ic + 1] = np.sin(angles)
