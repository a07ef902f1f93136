"""Base acceleration limits: how much (v, omega) may change in one control period.

With (v0, omega0) the base's current reduced velocity (``conf.nu``: the controller keeps the
configuration's v at its last command) and dt [s] the period:

    |v - v0| <= a_max dt,        |omega - omega0| <= alpha_max dt

(``a_max`` [m/s^2], ``alpha_max`` [rad/s^2] from the base's :class:`~wbc.robot.DiffDriveLimits`).
"""

from __future__ import annotations

import numpy as np

from wbc.configuration import Configuration
from wbc.kinematics import ReducedCoordinates
from wbc.robot import Robot
from wbc.wholebody.limits.limit import Limit, check_scale

__all__ = ["BaseAccelerationLimit"]


class BaseAccelerationLimit(Limit):
    """Bounds on the change of (v, omega) per period (module docstring).

    Args:
        robot: A robot with a differential-drive base.
        scale: Fraction of the limits used, in (0, 1].
    """

    def __init__(self, robot: Robot, scale: float = 1.0):
        base = robot.mobile_base()
        scale = check_scale("BaseAccelerationLimit", scale)
        lim = base.limits
        self.acc_max = scale * np.array([lim.a_max, lim.alpha_max])
        G = np.zeros((4, ReducedCoordinates.of(robot).n))
        G[[0, 1], [0, 1]] = 1.0
        G[[2, 3], [0, 1]] = -1.0
        G.setflags(write=False)
        self._G = G
        self._rows = ("accel_max[base_v]", "accel_max[base_omega]",
                      "accel_min[base_v]", "accel_min[base_omega]")

    @property
    def rows(self) -> tuple[str, ...]:
        """Upper bounds on (v, omega), then lower bounds."""
        return self._rows

    def inequalities(self, conf: Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``+-(v, omega) <= +-(v0, omega0) + acc_max dt``."""
        nu0 = conf.nu[:2]
        step = self.acc_max * dt
        return self._G, np.concatenate((nu0 + step, step - nu0))
