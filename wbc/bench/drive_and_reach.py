"""The drive-and-reach reference path: Fetch's gripper along a shelf face, beyond the arm's reach.

Frames: ``world`` (REP-103: x forward, y left, z up), ``base_link`` (the planar base),
``gripper_link`` (the end effector). ``T_a_b`` is the pose of frame b in frame a.

The path (a :class:`wbc.planning.cartesian.GripperPath`, ``timing="ramp"``):

* the robot starts at :data:`START_POSITIONS` with its base at the world origin, heading +x; the
  gripper is then at ``T_world_start`` (0.90 m ahead of the base, 0.94 m high, pointing ahead);
* leg 1: the gripper moves 3 m straight ahead (+x, the base's heading) at constant height and
  orientation, which no arm reach covers: the base must drive;
* leg 2: it then moves 1 m sideways to the base's starting heading (+y): a differential drive
  cannot slide, so the base must turn.

Each leg starts and ends at rest, its speed ramped up to the cruise speed V (0.2 m/s) along the
quintic smoothstep over T_r = 1 s and back down (a leg of length L lasts L / V + T_r): position,
velocity and acceleration are continuous everywhere, the peak acceleration is
1.875 V / T_r = 0.375 m/s^2. The orientation is constant. The benchmark samples it at
:data:`RATE_HZ` (``path.times(RATE_HZ)``).

Example:
    >>> robot = load_robot("fetch")
    >>> q0 = start_configuration(robot)
    >>> path = drive_and_reach_path(robot, q0)
    >>> T_world_gripper, twist = path.pose(3.0), path.twist(3.0)
"""

from __future__ import annotations

import numpy as np

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.planning.cartesian import GripperPath, Segment
from wbc.robot import Robot

__all__ = ["GRIPPER_FRAME", "RATE_HZ", "START_POSITIONS", "axle_point",
           "drive_and_reach_path", "start_configuration"]

#: The end-effector frame the path is for.
GRIPPER_FRAME = "gripper_link"
#: Start configuration [rad | m] (base at the origin, heading +x): torso half-way up, elbow bent,
#: wrist levelled so the gripper points ahead, fingers open. Joints not named stay at neutral.
START_POSITIONS = {
    "torso_lift_joint": 0.20,
    "shoulder_pan_joint": 0.0,
    "shoulder_lift_joint": -0.70,
    "upperarm_roll_joint": 0.0,
    "elbow_flex_joint": 1.70,
    "forearm_roll_joint": 0.0,
    "wrist_flex_joint": -1.00,
    "wrist_roll_joint": 0.0,
    "r_gripper_finger_joint": 0.05,
    "l_gripper_finger_joint": 0.05,
}
SPEED = 0.2        # [m/s] cruise speed of the gripper
RAMP_TIME = 1.0    # [s] of each quintic speed ramp
RATE_HZ = 200.0    # [Hz] control rate of the benchmark
LEG_AHEAD = 3.0    # [m] along the base's starting heading
LEG_SIDEWAYS = 1.0  # [m] to its left


def start_configuration(robot: Robot) -> np.ndarray:
    """The q of :data:`START_POSITIONS` with the base at the origin heading +x (joints not named
    at the robot's neutral)."""
    return robot.configuration(START_POSITIONS)


def drive_and_reach_path(robot: Robot, q0: np.ndarray | None = None, *, speed: float = SPEED,
                         ramp_time: float = RAMP_TIME) -> GripperPath:
    """The drive-and-reach path from configuration q0 (default :func:`start_configuration`):
    3 m along the base's heading, then 1 m to its left, starting at the gripper's pose at q0."""
    q0 = start_configuration(robot) if q0 is None else q0
    conf = Configuration(robot, q0)
    _, _, yaw = conf.base_pose()
    ahead = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    T_world_start = conf.frame_placement(GRIPPER_FRAME)
    p1 = T_world_start.translation + LEG_AHEAD * ahead
    p2 = p1 + LEG_SIDEWAYS * left
    return GripperPath(T_world_start, [Segment(end=tuple(p1)), Segment(end=tuple(p2))],
                       speed=speed, ramp=ramp_time, timing="ramp")


def axle_point(robot: Robot) -> np.ndarray:
    """``p_base_axle``: the midpoint of the two wheel joints' origins in base_link [m], the point
    whose sideways velocity a rolling differential drive keeps at zero."""
    if robot.base is None:
        raise InvalidInputError(f"robot {robot.name!r} has no differential-drive base")
    m = robot.model
    # The wheel joints hang from the planar base, so their placements in the parent are in
    # base_link's frame.
    pts = [m.jointPlacements[m.getJointId(w)].translation
           for w in (robot.base.right_wheel, robot.base.left_wheel)]
    return 0.5 * (pts[0] + pts[1])
