"""Wheel speed limits of a differential drive: ``|v +- omega b/2| / r <= w_max``.

The wheel joints' rates are rows of the admissible-velocity map, ``w = S_wheels nu``
(:class:`wbc.kinematics.ReducedCoordinates`, which knows where the wheels touch the floor and
their joint signs), so ``G = [S_wheels; -S_wheels]`` and ``h = w_max`` (``wheel_speed_max`` of
the base's limits [rad/s]). Unlike separate bounds on v and omega, this couples them: a base
driving at full speed cannot also turn fast.
"""

from __future__ import annotations

import numpy as np

from wbc.configuration import Configuration
from wbc.kinematics import ReducedCoordinates
from wbc.robot import Robot
from wbc.wholebody.limits.limit import Limit, check_scale

__all__ = ["WheelSpeedLimit"]


class WheelSpeedLimit(Limit):
    """``|w_right|, |w_left| <= scale wheel_speed_max`` (module docstring).

    Args:
        robot: A robot with a differential-drive base.
        scale: Fraction of the limit used, in (0, 1].
    """

    def __init__(self, robot: Robot, scale: float = 1.0):
        base = robot.mobile_base()
        scale = check_scale("WheelSpeedLimit", scale)
        wheels = (base.right_wheel, base.left_wheel)
        S = ReducedCoordinates.of(robot).S
        S_w = S[[robot.joint_v(w).start for w in wheels]]
        self.wheels = wheels
        self.w_max = scale * base.limits.wheel_speed_max
        self._G = np.vstack([S_w, -S_w])
        self._G.setflags(write=False)
        self._h = np.full(4, self.w_max)
        self._h.setflags(write=False)
        self._rows = tuple([f"wheel_max[{w}]" for w in wheels]
                           + [f"wheel_min[{w}]" for w in wheels])

    @property
    def rows(self) -> tuple[str, ...]:
        """``wheel_max[joint]`` rows, then ``wheel_min[joint]``."""
        return self._rows

    def inequalities(self, conf: Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Constant ``(G, h)``: ``+-S_wheel nu <= w_max``."""
        return self._G, self._h
