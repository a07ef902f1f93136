"""Joint-range centring: keep joints away from their limits, in the middle of their ranges.

For each joint with finite limits (l, u): ``e_i = (q_i - (l + u)/2) / ((u - l)/2)``, the joint's
position in its range normalised to [-1, 1] (0 in the middle, +-1 at a limit), and
``de_i/dt = nu_i / ((u - l)/2)``. A low weight makes it a secondary objective that uses the
redundancy of a mobile manipulator: where two postures reach the same pose, the one nearer the
middle of every range wins (unlike a posture task it has no preferred configuration of its own).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.configuration import Configuration
from wbc.kinematics import ReducedCoordinates
from wbc.robot import Robot
from wbc.wholebody._joints import JointReader, bounded_joints
from wbc.wholebody.tasks.task import Task

__all__ = ["JointCenteringTask"]


class JointCenteringTask(Task):
    """Pull the bounded joints toward the middle of their ranges (module docstring).

    Args:
        robot: The robot.
        joints: Candidate joints (default every non-base joint of nu); those without finite
            limits (continuous joints) are left out.
        weight: Cost weight [cost] (e is dimensionless).
        gain: Feedback gain [1/s].

    Attributes:
        joints: The bounded joints, in the order of the error.
    """

    def __init__(self, robot: Robot, joints: Sequence[str] | None = None, weight: float = 1e-3,
                 gain: float = 1.0):
        super().__init__(gain, weight)
        self.joints, cols, lo, hi = bounded_joints(robot, joints)
        self._mid = 0.5 * (lo + hi)
        self._half = 0.5 * (hi - lo)
        self._reader = JointReader(robot, self.joints)
        self._J = np.zeros((len(self.joints), ReducedCoordinates.of(robot).n))
        self._J[np.arange(len(self.joints)), cols] = 1.0 / self._half
        self._J.setflags(write=False)

    def error(self, conf: Configuration) -> np.ndarray:
        """``(q - mid) / half_range`` (n,), dimensionless."""
        return (self._reader.positions(conf.q) - self._mid) / self._half

    def jacobian(self, conf: Configuration) -> np.ndarray:
        """``diag(1 / half_range)`` on the joints' columns (n, n_nu), constant."""
        return self._J
