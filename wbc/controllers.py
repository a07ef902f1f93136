"""The whole robot's controller for a scenario: arm, base and gripper, one ``command`` per tick.

The arm controller (``control.arm``: computed torque or PID) tracks the torso + arm + head
joints' reference; the base tracker (``control.base``: Kanayama or PID) turns the base reference
into wheel torques; the gripper runs its position + max-effort loop. They act on disjoint joints,
so their efforts add (:func:`wbc.control.compose.compose`). A whole-body QP controller replaces
this composite through the same ``command(t, state) -> tau`` method.
"""

from __future__ import annotations

from wbc.control.base_tracking import BaseTracker
from wbc.control.compose import compose
from wbc.control.computed_torque import ComputedTorque
from wbc.control.gripper import GripperController
from wbc.control.pid import JointPID
from wbc.robot import Robot
from wbc.scenario import ControlSpec


def build_controller(robot: Robot, control: ControlSpec, arm_ref, base_ref,
                     gripper: GripperController | None):
    """Compose the scenario's controllers.

    Args:
        robot: The robot.
        control: The scenario's ``control`` section (laws, rate, gain overrides).
        arm_ref: Reference of the torso + arm + head joints, ``sample(t) -> (q, v, a)``.
        base_ref: Base reference, ``sample(t) -> (x, y, yaw, v, omega)``.
        gripper: The gripper controller (None for a robot without a gripper).
    """
    gains = control.gains
    joints = tuple(arm_ref.joint_names)
    if control.arm == "computed_torque":
        ct = dict(gains.get("computed_torque", {}))
        arm = ComputedTorque(robot, joints, arm_ref, kp=ct.get("kp"), kd=ct.get("kd"),
                             rate_hz=control.rate_hz)
    else:
        pid = {**robot.gains.get("pid", {}), **gains.get("pid", {})}
        arm = JointPID(robot, joints, arm_ref, gains=pid, rate_hz=control.rate_hz)
    base = BaseTracker(robot, base_ref, law=control.base, gains=gains.get("base"),
                       wheel_gains=gains.get("wheel_velocity"), rate_hz=control.rate_hz)
    controller = compose(*(c for c in (arm, base, gripper) if c is not None))
    controller.arm, controller.base, controller.gripper = arm, base, gripper
    return controller
