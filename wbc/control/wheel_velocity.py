"""The wheel velocity loop of a differential drive: wheel joint rates -> wheel torques.

Every call (1 kHz on the robot) a PI on each wheel's rate error,
``tau_w = Kp (w_ref - w) + Ki int(w_ref - w) dt`` [N m], with conditional-integration
anti-windup, saturated at the wheels' effort limit. Its reference, the wheel joint rates
``[right, left]`` [rad/s], comes from a base tracker's twist or a whole-body QP's (v, omega).
A wheel-slip fault (:mod:`wbc.sim.faults`) sets :attr:`WheelVelocityPI.delivery`, the fraction
of each commanded rate the loop actually tracks, whichever controller commands the wheels.
"""

from __future__ import annotations

import numpy as np

from wbc.errors import InvalidInputError
from wbc.robot import Robot

__all__ = ["WheelVelocityPI"]


class WheelVelocityPI:
    """PI loops on the two wheel joints' rates (module docstring).

    Args:
        robot: A robot with a differential-drive base.
        kp: Proportional gain [N m s/rad].
        ki: Integral gain [N m/rad].

    Attributes:
        idx_v: The wheels' v indices ``[right, left]``.
        delivery: ``(right, left)`` fraction of the commanded rates the loops track (a wheel
            slip fault lowers it; 1 = no loss).
    """

    def __init__(self, robot: Robot, kp: float, ki: float):
        if robot.base is None:
            raise InvalidInputError(f"robot {robot.name!r} has no differential-drive base")
        self.idx_v = np.array([robot.joint_v(robot.base.right_wheel).start,
                               robot.joint_v(robot.base.left_wheel).start], dtype=np.int64)
        self._idx = [int(i) for i in self.idx_v]
        self._tau_max = [float(x) for x in np.array(robot.effort_limit)[self.idx_v]]
        self._kp, self._ki = float(kp), float(ki)
        self.delivery = (1.0, 1.0)
        self.reset()

    def reset(self) -> None:
        """Zero the integrators."""
        self._integral = [0.0, 0.0]
        self._t_prev: float | None = None

    def command(self, t: float, v: np.ndarray, w_ref: tuple[float, float]) -> np.ndarray:
        """Wheel torques (nv,) [N m] toward the joint rates ``delivery * w_ref``, ``w_ref =
        (right, left)`` [rad/s] the commanded rates."""
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        tau = np.zeros(v.shape[0])
        for k in (0, 1):
            i = self._idx[k]
            tau[i] = _pi_step(w_ref[k] * self.delivery[k] - v[i], self._integral, k, dt,
                              self._kp, self._ki, self._tau_max[k])
        return tau


def _pi_step(err: float, integral: list, k: int, dt: float, kp: float, ki: float,
             lim: float) -> float:
    """One PI update with conditional-integration anti-windup; returns the saturated output."""
    if dt > 0.0:
        trial = kp * err + ki * (integral[k] + dt * err)
        if not ((trial > lim and err > 0.0) or (trial < -lim and err < 0.0)):
            integral[k] += dt * err
    u = kp * err + ki * integral[k]
    return lim if u > lim else (-lim if u < -lim else u)
