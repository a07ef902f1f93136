"""A pick's or a place's base placement (``base_placement: auto``) inside the task.

The step's plan_base asks :func:`wbc.planning.placement.place_base` for the base pose and the
torso + arm configuration together, for the step's target gripper pose and the straight motions
around it (frames as in :mod:`wbc.task.targets`, lengths from the robot's ``manipulation``):

* pick: the grasp ``T_world_grasp``; before it the pre-grasp (``pre_grasp_distance`` back along
  the approach axis x), after it the lift (``lift_height`` up) and the retreat
  (``retreat_distance`` back from the lifted pose);
* place: the release pose above the zone, free to turn about the vertical (the approach is
  horizontal from wherever the base stands); before it the pre-place (``pre_grasp_distance``
  back), after it the retreat (``place_retreat_distance`` back).

The answer is kept in ``ctx.placement``; the step's raise_torso then raises or lowers the torso
to the placement's (with the arm too when only that avoids a collision, :func:`posture`), and
the pre-grasp or pre-place IK starts from the placement's arm (:func:`arm_seed`).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.planning.placement import Placement, place_base
from wbc.task.context import TaskContext

__all__ = ["arm_seed", "pick_placement", "place_placement", "posture"]


def _along(dx: float, dz: float = 0.0) -> pin.SE3:
    """A pose in the target's frame: dx [m] along its x (the approach), dz [m] along its z."""
    return pin.SE3(np.eye(3), np.array([dx, 0.0, dz]))


def pick_placement(ctx: TaskContext, T_world_grasp: pin.SE3) -> np.ndarray:
    """The base pose (x [m], y [m], yaw [rad]) from which the robot grasps at
    ``T_world_grasp``, lifts and retreats; the placement is kept in ``ctx.placement``."""
    m = ctx.manipulation
    return _plan(ctx, T_world_grasp, before=(_along(-m.pre_grasp_distance),),
                 after=(_along(0.0, m.lift_height),
                        _along(-m.retreat_distance, m.lift_height)), yaw_free=False)


def place_placement(ctx: TaskContext, T_world_place: pin.SE3) -> np.ndarray:
    """The base pose from which the robot releases at ``T_world_place`` (any approach about
    the vertical) and backs away; the placement is kept in ``ctx.placement``."""
    m = ctx.manipulation
    return _plan(ctx, T_world_place, before=(_along(-m.pre_grasp_distance),),
                 after=(_along(-m.place_retreat_distance),), yaw_free=True,
                 q_leave=ctx.robot.pose("tuck", ctx.state.q))  # the place ends tucked


def _plan(ctx: TaskContext, T_world_target: pin.SE3, before, after, yaw_free: bool,
          q_leave: np.ndarray | None = None) -> np.ndarray:
    ctx.sync_collision()  # the grasp and the objects' poses as the task believes them
    placement: Placement = place_base(
        ctx.robot, T_world_target, ctx.grid_inflated(), ctx.collision, before=before,
        after=after, yaw_free=yaw_free, q_rest=ctx.state.q, q_leave=q_leave,
        p_world_from=ctx.base_pose()[:2], seed=int(ctx.rng.integers(2**31)))
    ctx.placement = placement
    x, y, yaw = placement.pose
    s = placement.score
    ctx.note(ctx.state.t, f"base placement ({x:.2f}, {y:.2f}, {yaw:.2f} rad), torso "
                          f"{placement.torso:.3f} m: joint margin {s.joint_margin:.3f}, "
                          f"manipulability {s.manipulability:.3f}, clearance "
                          f"{s.clearance_m:.2f} m ({placement.candidates} candidates"
                          f"{'' if placement.direct else '; no direct motion there and back'})")
    return np.array(placement.pose)


def posture(ctx: TaskContext, torso_only: bool = False) -> dict[str, float]:
    """The step's raise_torso goal, by joint name: the torso lift of the placement when the
    direct motion there is collision free (``Placement.direct``: the torso first, then the arm
    by the step's IK) or ``torso_only``, else the torso and the arm at the placement's first
    pose of the path (the motion check plans that around what blocks it)."""
    placement = _placement(ctx)
    q = placement.q_path[0]
    arm = ctx.robot.groups["arm"].joints
    both = not (placement.direct or torso_only)
    joints = [j for j in ctx.arm_joints if j == ctx.torso_joint or (both and j in arm)]
    return {j: ctx.robot.get_joint(q, j) for j in joints}


def arm_seed(ctx: TaskContext) -> np.ndarray:
    """The arm chain at the placement's first pose of the path: the IK seed of the step's
    pre-grasp or pre-place pose (the answer the placement checked, for where the base really
    stands)."""
    q = _placement(ctx).q_path[0]
    return np.array([ctx.robot.get_joint(q, j) for j in ctx.robot.groups["arm"].joints])


def _placement(ctx: TaskContext) -> Placement:
    if ctx.placement is None:
        raise ValueError("no base placement planned for this step")
    return ctx.placement
