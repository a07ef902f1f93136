"""The parallel grasp: where an object must be to be grasped, and whether friction holds it.

Frames: ``gripper_link`` (the end effector) has x along the fingers (the approach direction),
y along the closing axis (the pads move along +-y), z completing a right-handed frame. The pads'
inner faces sit at y = +-(finger_pad_offset + q_finger), so the gap between them is
``2 finger_pad_offset + q_right + q_left`` [m].

Friction (quasi-static). Two pads squeezing with force F [N] each hold an object of mass m [kg]
against gravity while

    2 mu F >= margin * m (g + a_up),

mu the pad-object Coulomb coefficient and a_up the gripper's upward acceleration [m/s^2].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.robot import Robot
from wbc.world import GRAVITY, WorldObject

__all__ = ["GRASP_REGION", "GraspCheck", "grasp_check", "gripper_links", "pad_gap",
           "palm_front"]

# An object counts as between the pads when its centre, in the gripper frame, has |x| <= 0.035 m
# (along the pads), |z| <= 0.02 m, and its half width + |y| fits in half the gap + 0.02 m.
GRASP_REGION = (0.035, 0.02, 0.02)  # [m]


def palm_front(robot: Robot) -> float:
    """[m] along the end effector frame's x (the approach axis) where its link's collision
    shapes end: the palm, which an object between the pads must not reach. The largest x of
    their local bounding boxes' corners in the end effector frame (negative: behind it)."""
    model = robot.model
    ee = model.frames[model.getFrameId(robot.end_effector)]
    link = model.frames[ee.parentFrame].name
    _, collision = robot.geometry
    front = -np.inf
    for g in collision.geometryObjects:
        if (g.parentJoint != ee.parentJoint
                or model.frames[g.parentFrame].name not in (link, robot.end_effector)):
            continue
        g.geometry.computeLocalAABB()
        box = g.geometry.aabb_local
        lo, hi = np.asarray(box.min_), np.asarray(box.max_)
        corners = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                            for i in (0, 1) for j in (0, 1) for k in (0, 1)])
        T_ee_geometry = ee.placement.actInv(g.placement)  # both relative to the same joint
        front = max(front, float(np.max(corners @ T_ee_geometry.rotation.T[:, 0]
                                        + T_ee_geometry.translation[0])))
    if not np.isfinite(front):
        raise ValueError(f"robot {robot.name!r}: no collision shape on {link!r}")
    return front


def gripper_links(robot: Robot) -> set[str]:
    """The end effector's link and frame, and the links its fingers move: the parts that touch
    what the gripper grasps."""
    model = robot.model
    ee = model.frames[model.getFrameId(robot.end_effector)]
    links = {model.frames[ee.parentFrame].name, robot.end_effector}
    ee_joint = ee.parentJoint
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint != 0:
            j = frame.parentJoint
            if j == ee_joint or model.parents[j] == ee_joint:
                links.add(frame.name)
    return links


def pad_gap(robot: Robot, q: np.ndarray) -> float:
    """Gap between the pads' inner faces [m] at configuration q."""
    spec = robot.gripper
    if spec is None:
        return 0.0
    return float(2.0 * spec.finger_pad_offset
                 + sum(q[robot.joint_q(f).start] for f in spec.fingers))


@dataclass(frozen=True)
class GraspCheck:
    """Whether a grasp holds, and why.

    Attributes:
        holds: True when friction carries the weight with the margin.
        friction_force: 2 mu F [N].
        required_force: margin * m (g + a_up) [N].
        reason: Empty when it holds; otherwise a sentence naming the object and the forces.
    """

    holds: bool
    friction_force: float
    required_force: float
    reason: str


def grasp_check(obj: WorldObject, squeeze_force: float, a_up: float = 0.0,
                margin: float = 1.5) -> GraspCheck:
    """Friction of two pads against the object's weight: 2 mu F >= margin m (g + a_up).

    Args:
        obj: The grasped object (its mass [kg] and friction coefficient).
        squeeze_force: Force each pad presses with [N].
        a_up: Upward acceleration of the gripper [m/s^2] (negative values count as 0).
        margin: Safety factor on the weight.
    """
    friction = 2.0 * obj.friction * squeeze_force
    required = margin * obj.mass * (GRAVITY + max(0.0, a_up))
    holds = friction >= required
    reason = ("" if holds else
              f"object {obj.name!r} slipped: friction 2*mu*F = 2*{obj.friction:g}*"
              f"{squeeze_force:.1f} N = {friction:.1f} N < {margin:g} x weight = "
              f"{required:.1f} N")
    return GraspCheck(holds, friction, required, reason)
