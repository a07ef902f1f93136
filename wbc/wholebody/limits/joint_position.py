"""Joint position limits as velocity dampers.

A joint at q with limits (l, u) and a safety margin d_s may move toward a limit only as fast as
the remaining distance allows (Faverjon & Tournassoud 1987; Kanoun et al. 2011):

    nu_i <=  gain (u - d_s - q_i),       -nu_i <= gain (q_i - l - d_s)        [rad/s | m/s]

so the distance to a limit decays at most exponentially (rate ``gain`` [1/s]) and the limit is
approached but never crossed. G holds +-1 in the joint's column of nu (``dq_i/dt = nu_i``). A
joint already inside the margin must leave it: h is then negative, bounded below by
``-min(recovery_speed, velocity_limit / 2)`` so the limit stays compatible with the joint's
velocity limit (with room to spare: a bound equal to it would leave a single feasible point).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.kinematics import ReducedCoordinates
from wbc.robot import Robot
from wbc.wholebody._joints import JointReader, bounded_joints
from wbc.wholebody.limits.limit import Limit

__all__ = ["JointPositionLimit"]


class JointPositionLimit(Limit):
    """Velocity dampers on every bounded joint (module docstring).

    Args:
        robot: The robot.
        joints: Candidate joints (default every non-base joint of nu); joints without finite
            limits are left out.
        gain: Damper rate [1/s], > 0.
        margin: Safety distance d_s from each limit [rad | m], >= 0.
        recovery_speed: Largest speed asked of a joint inside its margin [rad/s | m/s], > 0
            (at most half the joint's velocity limit).
    """

    def __init__(self, robot: Robot, joints: Sequence[str] | None = None, gain: float = 5.0,
                 margin: float = 0.01, recovery_speed: float = 0.1):
        for name, value, ok in (("gain", gain, gain > 0), ("margin", margin, margin >= 0),
                                ("recovery_speed", recovery_speed, recovery_speed > 0)):
            if not (np.isfinite(value) and ok):
                raise InvalidInputError(f"JointPositionLimit.{name}: got {value!r}")
        self.joints, cols, self._lo, self._hi = bounded_joints(robot, joints)
        self._reader = JointReader(robot, self.joints)
        vmax = np.array([robot.velocity_limit[robot.joint_v(j).start] for j in self.joints])
        recovery = np.minimum(float(recovery_speed), 0.5 * vmax)
        self._floor = -np.concatenate((recovery, recovery))
        self.gain, self.margin = float(gain), float(margin)
        self.recovery_speed = float(recovery_speed)
        n = len(self.joints)
        G = np.zeros((2 * n, ReducedCoordinates.of(robot).n))
        G[np.arange(n), cols] = 1.0
        G[n + np.arange(n), cols] = -1.0
        G.setflags(write=False)
        self._G = G
        self._rows = tuple([f"q_max[{j}]" for j in self.joints]
                           + [f"q_min[{j}]" for j in self.joints])

    @property
    def rows(self) -> tuple[str, ...]:
        """``q_max[joint]`` rows, then ``q_min[joint]`` rows."""
        return self._rows

    def inequalities(self, conf: Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``G nu <= h`` with ``h = max(gain (distance - margin), -recovery)``."""
        q = self._reader.positions(conf.q)
        h = self.gain * (np.concatenate((self._hi - q, q - self._lo)) - self.margin)
        return self._G, np.maximum(h, self._floor)
