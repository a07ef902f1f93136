"""Tip-over limit: the zero-moment point stays inside the support polygon, with a margin.

The ZMP condition is linear in the reduced accelerations (:func:`wbc.wholebody.zmp.zmp_rows`:
``G_a nu_dot <= h_a``, the polygon shrunk by ``margin``). At velocity level the acceleration of
a tick is ``nu_dot = (nu - nu0) / dt`` with nu0 the configuration's velocity (the last
command), so ``(G_a / dt) nu <= h_a + G_a nu0 / dt``; the torque-level QP imposes every limit at
the next tick, ``nu = nu0 + dt nu_dot``, which gives back ``G_a nu_dot <= h_a`` exactly.
"""

from __future__ import annotations

import numpy as np

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.robot import Robot
from wbc.wholebody.limits.limit import Limit
from wbc.wholebody.zmp import SupportPolygon, zmp_rows

__all__ = ["ZMPLimit"]


class ZMPLimit(Limit):
    """Keep the ZMP ``margin`` [m] inside ``robot.base.support_polygon`` (module docstring).

    Args:
        robot: A robot whose base states its support polygon.
        margin: Distance kept from every edge [m], >= 0.
    """

    def __init__(self, robot: Robot, margin: float = 0.02):
        if robot.base is None or not robot.base.support_polygon:
            raise InvalidInputError(f"ZMPLimit: robot {robot.name!r} states no "
                                    "base.support_polygon in its robot.yaml")
        if not (np.isfinite(margin) and margin >= 0):
            raise InvalidInputError(f"ZMPLimit.margin: expected a number >= 0 [m], got "
                                    f"{margin!r}")
        self.polygon = SupportPolygon(robot.base.support_polygon)
        self.polygon.offsets = self.polygon.offsets - float(margin)
        self.margin = float(margin)
        self._data = robot.model.createData()
        self._rows = tuple(f"zmp[edge {i}]" for i in range(len(self.polygon.offsets)))

    @property
    def rows(self) -> tuple[str, ...]:
        """One row per edge of the support polygon."""
        return self._rows

    def inequalities(self, conf: Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(G_a / dt, h_a + G_a nu0 / dt)``."""
        G_a, h_a = zmp_rows(conf, self.polygon, self._data)
        return G_a / dt, h_a + G_a @ conf.nu / dt
