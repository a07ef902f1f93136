"""The whole robot's joint-space controller: arm, base and gripper, one ``command`` per tick.

The arm controller (computed torque or PID) tracks the reference of the robot's
``tracked_joints`` (torso, arm, head); the base tracker (Kanayama or PID) turns the base
reference into wheel torques; the gripper runs its position + max-effort loop. They act on
disjoint joints, so their efforts add (:class:`wbc.control.compose.Composite`). The whole-body
QP controller (``arm="whole_body"``, :mod:`wbc.wholebody.controller`) replaces the arm and base
parts through the same ``command(t, state) -> tau`` method.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.control.base_tracking import BaseTracker
from wbc.control.compose import Composite
from wbc.control.computed_torque import ComputedTorque
from wbc.control.gripper import GripperController
from wbc.control.pid import JointPID
from wbc.control.wheel_velocity import WheelVelocityPI
from wbc.errors import InvalidInputError
from wbc.robot import Robot
from wbc.state import State
from wbc.wholebody.controller import WholeBodyController
from wbc.wholebody.options import WholeBodyOptions

__all__ = ["ARM_LAWS", "RobotController", "build_controller"]

ARM_LAWS = ("computed_torque", "pid", "whole_body")


@dataclass
class RobotController:
    """The arm, base and gripper controllers of one robot, summed.

    Attributes:
        arm: The joint controller of the tracked joints (it carries the payload model), or
            the whole-body controller (tracked joints and wheels).
        base: The base tracker (None under the whole-body controller, which drives the wheels).
        gripper: The gripper controller, or None.
    """

    arm: ComputedTorque | JointPID | WholeBodyController
    base: BaseTracker | None
    gripper: GripperController | None
    _sum: Composite = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self._sum = Composite(*(c for c in (self.arm, self.base, self.gripper) if c is not None))

    @property
    def idx_v(self) -> np.ndarray:
        """The v indices the controllers drive."""
        return self._sum.idx_v

    def command(self, t: float, state: State) -> np.ndarray:
        """Effort (nv,) [N m | N]: the sum of the parts'."""
        return self._sum.command(t, state)

    @property
    def wheel_loop(self) -> WheelVelocityPI | None:
        """The wheel velocity loops, the base tracker's or the whole-body controller's (None
        for a robot without a base)."""
        if self.base is not None:
            return self.base.wheel_loop
        return self.arm.wheel_loop if isinstance(self.arm, WholeBodyController) else None

    @property
    def base_twist(self) -> tuple[float, float]:
        """The base twist (v [m/s], omega [rad/s]) the tracking law (or the whole-body QP)
        commands now (zero for a robot without a base)."""
        if self.base is not None:
            v, omega = self.base.twist_command
        elif isinstance(self.arm, WholeBodyController):
            v, omega = self.arm.base_twist
        else:
            v, omega = 0.0, 0.0
        return float(v), float(omega)

    def reset(self) -> None:
        """Reset every part's internal state (integrators, filters)."""
        self._sum.reset()

    def set_payload(self, frame: str, inertia: pin.Inertia, T_frame_payload: pin.SE3) -> None:
        """Tell the arm controller's model of a held object."""
        self.arm.set_payload(frame, inertia, T_frame_payload)

    def clear_payload(self) -> None:
        """The arm controller's model holds nothing."""
        self.arm.clear_payload()


def build_controller(robot: Robot, arm_ref, base_ref, gripper: GripperController | None, *,
                     arm: str = "computed_torque", base: str = "kanayama",
                     gains: Mapping[str, Any] | None = None,
                     rate_hz: float = 200.0,
                     whole_body: WholeBodyOptions | None = None,
                     ee_ref=None, collision=None) -> RobotController:
    """The robot's controllers over its references.

    Args:
        robot: The robot.
        arm_ref: Reference of the tracked joints, ``sample(t) -> (q, v, a)``.
        base_ref: Base reference, ``sample(t) -> (x, y, yaw, v, omega)``.
        gripper: The gripper controller (None for a robot without a gripper).
        arm: The arm law, one of :data:`ARM_LAWS`.
        base: The base law (see :class:`~wbc.control.base_tracking.BaseTracker`).
        gains: Overrides of the robot.yaml gains: ``computed_torque: {kp, kd, ki}``,
            ``pid: {joint: {kp, ki, kd}}``, ``base: {...}``, ``wheel_velocity: {kp, ki}``.
        rate_hz: The rate at which references stream to the controllers [Hz] (the
            whole-body QP's rate too).
        whole_body: Options of ``arm="whole_body"`` (:class:`WholeBodyOptions`).
        ee_ref: The gripper's task-space reference under ``arm="whole_body"`` (a
            :class:`~wbc.references.FrameReference`); ignored by the other laws.
        collision: The collision checker of the robot in its world, for the whole-body
            QP's distance dampers (``whole_body.collision_avoidance``); ignored by the other
            laws.

    Raises:
        InvalidInputError: An unknown law.
    """
    gains = dict(gains or {})
    joints = tuple(arm_ref.joint_names)
    arm_ctrl: ComputedTorque | JointPID
    if arm == "computed_torque":
        ct = dict(gains.get("computed_torque", {}))
        arm_ctrl = ComputedTorque(robot, joints, arm_ref, kp=ct.get("kp"), kd=ct.get("kd"),
                                  ki=ct.get("ki"), rate_hz=rate_hz)
    elif arm == "whole_body":
        options = dataclasses.replace(whole_body or WholeBodyOptions(), rate_hz=rate_hz)
        wb = WholeBodyController(robot, arm_ref, base_ref, options, gains=gains,
                                 collision=collision)
        wb.set_ee_reference(ee_ref)
        return RobotController(wb, None, gripper)
    elif arm == "pid":
        pid = {**robot.gains.get("pid", {}), **gains.get("pid", {})}
        arm_ctrl = JointPID(robot, joints, arm_ref, gains=pid, rate_hz=rate_hz)
    else:
        raise InvalidInputError(f"build_controller: unknown arm law {arm!r}; valid: "
                                f"{', '.join(ARM_LAWS)}")
    base_ctrl = BaseTracker(robot, base_ref, law=base, gains=gains.get("base"),
                            wheel_gains=gains.get("wheel_velocity"), rate_hz=rate_hz)
    return RobotController(arm_ctrl, base_ctrl, gripper)
