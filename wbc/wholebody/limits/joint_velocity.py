"""Joint and base velocity limits: ``|nu_i| <= scale nu_max_i``.

For the joints nu_max is the URDF's velocity limit [rad/s | m/s]; for the base, the forward
speed and yaw rate limits of its :class:`~wbc.robot.DiffDriveLimits` (``v_max`` [m/s],
``omega_max`` [rad/s]).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.configuration import Configuration
from wbc.kinematics import ReducedCoordinates
from wbc.robot import Robot
from wbc.wholebody._joints import joint_columns
from wbc.wholebody.limits.limit import Limit, check_scale

__all__ = ["VelocityLimit"]


class VelocityLimit(Limit):
    """Bounds on the entries of nu (module docstring).

    Args:
        robot: The robot.
        joints: Joints to bound (default every non-base joint of nu); the base's v and omega are
            bounded too when the robot has a base.
        scale: Fraction of each limit used, in (0, 1].
    """

    def __init__(self, robot: Robot, joints: Sequence[str] | None = None, scale: float = 1.0):
        scale = check_scale("VelocityLimit", scale)
        names, joint_cols = joint_columns(robot, joints)
        vmax = [robot.velocity_limit[robot.joint_v(j).start] for j in names]
        labels = list(names)
        cols = list(joint_cols)
        if robot.base is not None:
            lim = robot.base.limits
            labels = ["base_v", "base_omega", *labels]
            cols = [0, 1, *cols]
            vmax = [lim.v_max, lim.omega_max, *vmax]
        self.entries = tuple(labels)
        self.nu_max = scale * np.array(vmax, dtype=float)
        n = len(labels)
        G = np.zeros((2 * n, ReducedCoordinates.of(robot).n))
        G[np.arange(n), cols] = 1.0
        G[n + np.arange(n), cols] = -1.0
        G.setflags(write=False)
        self._G = G
        self._h = np.r_[self.nu_max, self.nu_max]
        self._h.setflags(write=False)
        self._rows = tuple([f"nu_max[{e}]" for e in labels] + [f"nu_min[{e}]" for e in labels])

    @property
    def rows(self) -> tuple[str, ...]:
        """``nu_max[entry]`` rows, then ``nu_min[entry]`` rows."""
        return self._rows

    def inequalities(self, conf: Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Constant ``(G, h)``: ``+-nu_i <= nu_max_i``."""
        return self._G, self._h
