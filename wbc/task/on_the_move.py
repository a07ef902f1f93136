"""A pick on the move: the base rolls past the shelf while the gripper takes the object.

``pick: {object: NAME, on_the_move: {speed: v, past: d}}`` (whole-body control only). The base
starts at rest beside the shelf's open face, heading along it, before the object; the states
(:mod:`wbc.task.pick_place`) are

    raise_torso -> pre_grasp (at rest: the gripper at the pre-grasp pose shifted back along the
    heading, :func:`lead` ahead of base_link) -> pass (:func:`plan_pass`) -> approach -> grasp ->
    lift -> retreat -> finish_pass (the arm holds its pose relative to the base, which stops at
    the pass's end) -> stow (at rest)

:func:`plan_pass` sets, from time t [s]:

* the base: a straight drive along its heading at ``v`` [m/s] to ``d`` [m] past the object
  (:func:`wbc.planning.base_path.plan_base_trajectory` with ``v_max = v``), followed by the
  whole-body controller's base task (``control.whole_body.base_position_weight`` > 0) while the
  gripper has a task-space path, by its base tracking otherwise;
* the gripper: a world line from where it is to the pre-grasp pose, ramped at the same speed v
  (:class:`~wbc.planning.cartesian.GripperPath`, ``timing="ramp"``, ramp ``RAMP``): it rides
  along with the base and comes to rest at the pre-grasp while the base rolls on; the approach,
  the grasp (the gripper held still in the world while the fingers close), the lift and the
  retreat follow while the base keeps rolling under the arm.

The lead: while the gripper is at the shelf (the approach, the grasp, the lift and the retreat,
``window`` [s]) the base rolls ``v window`` on under it; the gripper also falls ``v RAMP`` behind
the base on its way to the pre-grasp (``v RAMP / 2`` as it speeds up, as much again as it slows
to rest; the base is at speed within v / a_max). The gripper waits ahead of base_link by

    lead = x_s + v (RAMP + window),

x_s the arm's first joint (shoulder pan) ahead of base_link: the object is then ``v window``
ahead of the shoulder when the approach starts and beside it when the retreat ends. Fetch's pan
turns at most 92 deg, so the arm reaches along the shelf far ahead of the shoulder but hardly
behind it. At a speed whose lead is beyond the arm's reach the pre-grasp pose before the pass
has no IK solution, and the pick fails there, before anything moves.

Frames: world (REP-103); the pass's heading ``h = (cos yaw, sin yaw)`` of the base at the start.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pinocchio as pin

from wbc.planning.base_path import plan_base_trajectory
from wbc.planning.cartesian import GripperPath, Segment

__all__ = ["RAMP", "lead", "plan_pass", "side_pose"]

CLEAR = 0.10  # [m] the gripper back from the pre-grasp along its approach axis before the pass
RAMP = 1.0  # [s] of the gripper's speed ramps on its way to the pre-grasp


def _heading(ctx) -> np.ndarray:
    yaw = float(ctx.base_pose()[2])
    return np.array([np.cos(yaw), np.sin(yaw), 0.0])


def lead(ctx, speed: float, window: float) -> float:
    """[m] ahead of base_link along the heading where the gripper waits before a pass at
    ``speed`` [m/s] that keeps it ``window`` [s] at the shelf (module docstring)."""
    shoulder = ctx.T_world(ctx.robot.groups["arm"].joints[0]).translation
    x_s = float(_heading(ctx) @ (shoulder - np.r_[ctx.base_pose()[:2], 0.0]))
    return x_s + speed * (RAMP + window)


def _short_run_up(ctx, T_world_pre: pin.SE3, speed: float, lead_m: float) -> str | None:
    """Why the pre-grasp is too little ahead of the base for a pass, or None."""
    ahead = float(_heading(ctx) @ (T_world_pre.translation - np.r_[ctx.base_pose()[:2], 0.0]))
    if ahead > lead_m:
        return None
    return (f"the pre-grasp is {ahead:.2f} m ahead of the base: a pick on the move at "
            f"{speed:.2f} m/s needs it more than {lead_m:.2f} m ahead along the base's heading")


def side_pose(ctx, T_world_pre: pin.SE3, speed: float, lead_m: float) -> pin.SE3 | str:
    """The pre-grasp pose moved back along the base's heading to ``lead_m`` [m] ahead of
    base_link (:func:`lead` at ``speed`` [m/s]) and ``CLEAR`` back along its approach axis
    (clear of the shelves it rides past): where the gripper waits, relative to the base, before
    the pass; or why there is none (the object not that far ahead)."""
    why = _short_run_up(ctx, T_world_pre, speed, lead_m)
    if why is not None:
        return why
    h = _heading(ctx)
    p = T_world_pre.translation
    back = float(h @ (p - np.r_[ctx.base_pose()[:2], 0.0])) - lead_m
    p_side = p - back * h - CLEAR * T_world_pre.rotation[:, 0]
    return pin.SE3(T_world_pre.rotation, p_side)


def plan_pass(ctx, t: float, T_world_pre: pin.SE3, speed: float, past: float, lead_m: float,
              settle: float = 0.0) -> GripperPath | str:
    """The base's pass and the gripper's way to the pre-grasp (module docstring), set in
    ``ctx.base_ref`` and ``ctx.ee_ref`` from time t [s] once the whole-body QP's rollout
    follows them collision free to ``settle`` [s] past the gripper path's end
    (:meth:`~wbc.task.context.TaskContext.check_whole_body`; the base held where it is if
    not); returns the gripper path, or why not. ``lead_m``: :func:`lead`.
    """
    why = _short_run_up(ctx, T_world_pre, speed, lead_m)
    if why is not None:
        return why
    h = _heading(ctx)
    start = np.array(ctx.base_pose())
    p_pre = T_world_pre.translation
    ahead = float(h @ (p_pre - np.r_[start[:2], 0.0]))
    goal = start.copy()
    goal[:2] += (ahead + past) * h[:2]
    grid = ctx.grid_inflated()
    for name, pose in (("start", start), ("end", goal)):
        if not grid.contains_world(pose[:2]) or not grid.is_free_world(pose[:2]):
            return (f"the pass's {name} ({pose[0]:.2f}, {pose[1]:.2f}) is blocked or outside the "
                    f"map once inflated by {ctx.inflation:.2f} m")
    line = np.linspace(start[:2], goal[:2], max(2, int(np.ceil((ahead + past) / 0.05)) + 1))
    if not all(grid.is_free_world(p) for p in line):
        return "the pass's straight line along the shelf is blocked"
    base = ctx.robot.mobile_base()
    limits = replace(base.limits, v_max=min(speed, base.limits.v_max))
    traj = plan_base_trajectory(grid, start, goal, line, limits, t0=t,
                                axle_offset=base.axle_offset)
    T_now = ctx.T_world(ctx.robot.end_effector)
    path = GripperPath(pin.SE3(T_world_pre.rotation, T_now.translation),
                       [Segment(end=tuple(p_pre))], speed=speed, ramp=RAMP, t0=t, timing="ramp")
    ctx.base_ref.set(traj)  # the rollout's base follows it
    why = ctx.check_whole_body(t, path.t_end + settle, "pass to the pre-grasp", path)
    if why is not None:
        ctx.base_ref.hold(start)
        return why
    ctx.base_plans.append(traj)
    ctx.ee_ref.set(path)
    ctx.note(t, f"pass: the base drives {ahead + past:.2f} m at {limits.v_max:.2f} m/s "
                f"({traj.duration:.1f} s), the gripper reaches the pre-grasp in "
                f"{path.duration:.1f} s")
    return path
