"""The parallel gripper: the robot's own command (a position and a maximum effort) and the grasp.

Command semantics follow control_msgs/GripperCommand as Fetch uses it: ``position`` is the gap
between the finger pads [m] (0 closed, 0.1 open), ``max_effort`` the largest force each finger
may push with [N] (at most the hardware's 60 N). Each finger runs a PD position loop toward half
the gap, saturated at ``max_effort``:

    F_i = clip(kp (gap/2 - q_i) - kd q_i_dot, -max_effort, max_effort).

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
    """PD position control of both fingers with the effort saturated at the command's limit.

    Args:
        robot: The robot; its ``gripper`` spec names the finger joints.
        kp: Position gain [N/m].
        kd: Velocity gain [N s/m].
    """

    def __init__(self, robot: Robot, kp: float = 3000.0, kd: float = 20.0):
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
        self.cmd = GripperCommand(self.max_gap, self.limit)
        self.last_force = np.zeros(len(self.idx_v))  # [N] per finger, + opens

    def set_command(self, position: float, max_effort: float) -> None:
        """Command a pad gap [m] (clipped to what the fingers allow) and an effort limit [N]."""
        if not (np.isfinite(position) and np.isfinite(max_effort) and max_effort > 0):
            raise InvalidInputError(f"gripper command: expected a finite position and a "
                                    f"positive max_effort, got {position}, {max_effort}")
        self.cmd = GripperCommand(float(np.clip(position, 0.0, self.max_gap)),
                                  float(min(max_effort, self.limit)))

    def open(self, max_effort: float | None = None) -> None:
        """Command the widest gap with ``max_effort`` [N] per finger (default: the limit)."""
        self.set_command(self.max_gap, max_effort or self.limit)

    def close(self, max_effort: float) -> None:
        """Command a zero gap: the fingers squeeze what they meet with ``max_effort`` [N]."""
        self.set_command(0.0, max_effort)

    def reset(self) -> None:
        """Forget the last finger forces [N]."""
        self.last_force[:] = 0.0

    def command(self, t: float, state: State) -> np.ndarray:
        """Finger forces as a full-model effort vector [N]."""
        tau = np.zeros(self.robot.nv)
        self.add_command(t, state, tau)
        return tau

    def add_command(self, t: float, state: State, tau: np.ndarray) -> None:
        """Add the finger forces of :meth:`command` to ``tau`` (nv,) in place."""
        q = state.q[self.idx_q]
        qd = state.v[self.idx_v]
        force = self.kp * (0.5 * self.cmd.position - q) - self.kd * qd
        force = np.clip(force, -self.cmd.max_effort, self.cmd.max_effort)
        self.last_force = force
        tau[self.idx_v] += force

    def gap(self, q: np.ndarray) -> float:
        """Current gap between the pads [m] (:func:`wbc.grasp.pad_gap`)."""
        return pad_gap(self.robot, q)

    def squeeze_force(self) -> float:
        """Force [N] with which the pads press inward (0 when opening), the smaller finger's."""
        return float(max(0.0, -np.max(self.last_force)))
