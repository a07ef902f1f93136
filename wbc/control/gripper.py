"""The parallel gripper: the robot's own command (a position and a maximum effort) and the grasp.

Command semantics follow control_msgs/GripperCommand as Fetch uses it: ``position`` is the gap
between the finger pads [m] (0 closed, 0.1 open), ``max_effort`` the largest force each finger
may push with [N] (at most the hardware's 60 N). Each finger runs a PD position loop, saturated
at ``max_effort``, toward a setpoint r_i that moves to half the commanded gap at v_max, 99 % of
the finger's velocity limit (the URDF's 0.05 m/s on Fetch), as the servo of a real gripper does:

    r_i <- r_i + clip(gap/2 - r_i, -v_max dt, v_max dt),  r_i in [q_i - e, q_i + e],
    F_i = clip(kp (r_i - q_i) - kd q_i_dot, -max_effort, max_effort),   e = max_effort / kp.

The band e keeps a finger that an object stops from winding its setpoint up: it pushes with the
saturated force (reached e / v_max = 0.4 s after it stopped, with kp = 3000 N/m) and moves off
at once when the command turns. kp is no stiffer so that encoder noise (``faults.joint_noise``,
1 mm) moves the squeeze by a few newtons, not tens; kd makes the loop overdamped (no speed
overshoot past v_max). A new commanded position restarts the setpoint at the fingers' measured
positions.

A finger pressed against an object pushes with the saturated force F; whether friction then
holds the object is :func:`wbc.grasp.grasp_check`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc.errors import InvalidInputError
from wbc.grasp import pad_gap
from wbc.robot import Robot
from wbc.state import State


@dataclass(frozen=True)
class GripperCommand:
    """Gap between the pads [m] and the maximum effort per finger [N]."""

    position: float
    max_effort: float


class GripperController:
    """PD position control of both fingers toward a setpoint moving at most at the fingers'
    velocity limit, the effort saturated at the command's limit (the module docstring).

    Args:
        robot: The robot; its ``gripper`` spec names the finger joints.
        kp: Position gain [N/m].
        kd: Velocity gain [N s/m].
    """

    def __init__(self, robot: Robot, kp: float = 3000.0, kd: float = 40.0):
        if robot.gripper is None:
            raise InvalidInputError(f"robot {robot.name!r} has no gripper")
        if kp <= 0 or kd < 0:
            raise InvalidInputError(f"gripper gains: expected kp > 0 and kd >= 0, got "
                                    f"kp={kp}, kd={kd}")
        self.robot = robot
        self.kp, self.kd = kp, kd
        self.idx_q = np.array([robot.joint_q(f).start for f in robot.gripper.fingers])
        self.idx_v = np.array([robot.joint_v(f).start for f in robot.gripper.fingers])
        lo, hi = robot.position_limits
        self.max_gap = 2.0 * float(np.min(hi[self.idx_q]))
        self.limit = robot.gripper.max_effort  # [N] per finger, from robot.yaml
        # [m/s] per finger: the setpoint runs at 99 % of the velocity limit, the margin the PD
        # loop's tracking needs to keep the fingers within it while the arm moves the gripper
        self.speed = 0.99 * robot.velocity_limit[self.idx_v]
        self.cmd = GripperCommand(self.max_gap, self.limit)
        self.last_force = np.zeros(len(self.idx_v))  # [N] per finger, + opens
        self._setpoint: np.ndarray | None = None  # [m] per finger; None: restart at q
        self._t_setpoint = 0.0  # [s] when the setpoint was last moved

    def set_command(self, position: float, max_effort: float) -> None:
        """Command a pad gap [m] (clipped to what the fingers allow) and an effort limit [N]."""
        if not (np.isfinite(position) and np.isfinite(max_effort) and max_effort > 0):
            raise InvalidInputError(f"gripper command: expected a finite position and a "
                                    f"positive max_effort, got {position}, {max_effort}")
        position = float(np.clip(position, 0.0, self.max_gap))
        if position != self.cmd.position:
            self._setpoint = None
        self.cmd = GripperCommand(position, float(min(max_effort, self.limit)))

    def open(self, max_effort: float | None = None) -> None:
        """Command the widest gap with ``max_effort`` [N] per finger (default: the limit)."""
        self.set_command(self.max_gap, max_effort or self.limit)

    def close(self, max_effort: float) -> None:
        """Command a zero gap: the fingers squeeze what they meet with ``max_effort`` [N]."""
        self.set_command(0.0, max_effort)

    def reset(self) -> None:
        """Forget the last finger forces [N] and the setpoint (it restarts at the fingers)."""
        self.last_force[:] = 0.0
        self._setpoint = None

    def command(self, t: float, state: State) -> np.ndarray:
        """Finger forces as a full-model effort vector [N]."""
        tau = np.zeros(self.robot.nv)
        self.add_command(t, state, tau)
        return tau

    def add_command(self, t: float, state: State, tau: np.ndarray) -> None:
        """Add the finger forces of :meth:`command` to ``tau`` (nv,) in place."""
        q = state.q[self.idx_q]
        qd = state.v[self.idx_v]
        if self._setpoint is None:
            self._setpoint = q.copy()
        else:
            step = self.speed * max(t - self._t_setpoint, 0.0)
            self._setpoint += np.clip(0.5 * self.cmd.position - self._setpoint, -step, step)
        self._t_setpoint = t
        band = self.cmd.max_effort / self.kp
        np.clip(self._setpoint, q - band, q + band, out=self._setpoint)
        force = self.kp * (self._setpoint - q) - self.kd * qd
        force = np.clip(force, -self.cmd.max_effort, self.cmd.max_effort)
        self.last_force = force
        tau[self.idx_v] += force

    @property
    def close_time(self) -> float:
        """[s] from fully open to closed (at the setpoint's speed), then to the full squeeze
        (the setpoint running the band max_effort / kp into a stalled finger)."""
        return (0.5 * self.max_gap + self.limit / self.kp) / float(np.min(self.speed))

    def settled(self, state: State, speed_tol: float = 1e-3) -> bool:
        """Whether the command has finished, as control_msgs/GripperCommand reports it: every
        finger stopped (|q_dot| < ``speed_tol`` [m/s]) either at the commanded position
        (``reached_goal``) or pushing with the commanded effort (``stalled``)."""
        if self._setpoint is None:
            return False
        qd = state.v[self.idx_v]
        at_goal = np.abs(self._setpoint - 0.5 * self.cmd.position) < 1e-9
        stalled = np.abs(self.last_force) >= 0.99 * self.cmd.max_effort
        return bool(np.all((np.abs(qd) < speed_tol) & (at_goal | stalled)))

    def gap(self, q: np.ndarray) -> float:
        """Current gap between the pads [m] (:func:`wbc.grasp.pad_gap`)."""
        return pad_gap(self.robot, q)

    def squeeze_force(self) -> float:
        """Force [N] with which the pads press inward (0 when opening), the smaller finger's."""
        return float(max(0.0, -np.max(self.last_force)))
