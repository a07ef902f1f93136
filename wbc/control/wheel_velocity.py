"""The wheel velocity loop of a differential drive: wheel joint rates -> wheel torques.

Every call (1 kHz on the robot) a PI on each wheel's rate error,
``tau_w = Kp (w_ref - w) + Ki int(w_ref - w) dt`` [N m], with conditional-integration
anti-windup, saturated at the wheels' effort limit. Its reference, the wheel joint rates
``[right, left]`` [rad/s], comes from a base tracker's twist or a whole-body QP's (v, omega).
A wheel-slip fault (:mod:`wbc.sim.faults`) sets :attr:`WheelVelocityPI.delivery`, the fraction
of each commanded rate the loop actually tracks, whichever controller commands the wheels.
"""

from __future__ import annotations

import numba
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
        # [kp, ki, tau_max right, tau_max left, integral right, integral left] (one kernel
        # argument)
        self._buf = np.zeros(6)
        self._buf[0], self._buf[1] = float(kp), float(ki)
        self._buf[2:4] = np.array(robot.effort_limit, dtype=float)[self.idx_v]
        self.delivery = (1.0, 1.0)
        self.reset()

    def reset(self) -> None:
        """Zero the integrators."""
        self._buf[4:6] = 0.0
        self._t_prev: float | None = None

    def command(self, t: float, v: np.ndarray, w_ref: tuple[float, float]) -> np.ndarray:
        """Wheel torques (nv,) [N m] toward the joint rates ``delivery * w_ref``, ``w_ref =
        (right, left)`` [rad/s] the commanded rates."""
        tau = np.zeros(v.shape[0])
        self.add_command(t, v, w_ref, tau)
        return tau

    def add_command(self, t: float, v: np.ndarray, w_ref: tuple[float, float],
                    tau: np.ndarray) -> None:
        """Add the wheel torques of :meth:`command` to ``tau`` (nv,) in place."""
        dt = 0.0 if self._t_prev is None else t - self._t_prev
        self._t_prev = t
        d_r, d_l = self.delivery
        _pi_kernel(v, tau, self.idx_v, self._buf, dt, w_ref[0] * d_r, w_ref[1] * d_l)


@numba.njit(cache=True)
def _pi_kernel(v, tau, idx, buf, dt, w_right, w_left):
    """Both wheels' PI updates with conditional-integration anti-windup, added to ``tau``."""
    kp, ki = buf[0], buf[1]
    for k in range(2):
        i = idx[k]
        err = (w_right if k == 0 else w_left) - v[i]
        lim = buf[2 + k]
        if dt > 0.0:
            trial = kp * err + ki * (buf[4 + k] + dt * err)
            if not ((trial > lim and err > 0.0) or (trial < -lim and err < 0.0)):
                buf[4 + k] += dt * err
        u = kp * err + ki * buf[4 + k]
        tau[i] += lim if u > lim else (-lim if u < -lim else u)
