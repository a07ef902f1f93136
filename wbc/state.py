"""The one state type that flows through planners, controllers and the simulator."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class State:
    """Full-model state of the robot at time t.

    Attributes:
        t: Simulation time [s].
        q: Configuration of the full Pinocchio model (nq,), planar base first.
        v: Velocity (nv,), the base's part (v_x, v_y, omega) in the base frame.
    """

    t: float
    q: np.ndarray
    v: np.ndarray
