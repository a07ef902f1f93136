"""Task state ``gripper_path``: the gripper along lines and arcs, the whole body moving.

The step's segments are given in the base frame at the step's start, relative to the
gripper's position then (``line: [dx, dy, dz]`` [m], a displacement from the previous point;
``arc: {center: [dx, dy], angle: a}``, the centre relative to the previous point [m], the angle
[rad], counter-clockwise positive about the vertical). They become a
:class:`~wbc.planning.cartesian.GripperPath` at constant orientation and cruise ``speed``, handed
to the whole-body controller through ``ctx.ee_ref`` once the rollout of its QP follows them
collision free (:meth:`~wbc.task.context.TaskContext.check_whole_body`; else the task fails,
naming the blocking part); the state records the gripper's error
against it every control tick (``ctx.gripper_errors``) and ends ``settle`` seconds after the
path, holding the joints and the base where they are.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.planning.cartesian import GripperPath, Segment
from wbc.task.fsm import TaskState

__all__ = ["FollowGripperPath"]


class FollowGripperPath(TaskState):
    """Follow the step's gripper path (module docstring); event ``"done"`` at its end."""

    SETTLE = 0.5  # [s] after the path's end

    def __init__(self, name, transitions, segments, speed: float, ramp: float):
        super().__init__(name, transitions)
        self.segments, self.speed, self.ramp = list(segments), float(speed), float(ramp)
        self.path: GripperPath | None = None
        self.problem: str | None = None

    def enter(self, ctx, t: float) -> None:
        """Build the path from the gripper's pose now, check it by the whole-body QP's rollout
        and hand it to the controller (the collision model first brought up to date: the
        QP's distance dampers see the grasp and the objects where they are now)."""
        ctx.sync_collision()
        T0 = ctx.conf.frame_placement(ctx.robot.end_effector)
        yaw = float(ctx.conf.base_pose()[2])
        c, s = np.cos(yaw), np.sin(yaw)
        R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        p = np.array(T0.translation)
        segs = []
        for seg in self.segments:
            if "line" in seg:
                p = p + R @ np.asarray(seg["line"], dtype=float)
                segs.append(Segment(end=tuple(p)))
            else:
                dx, dy = seg["arc"]["center"]
                center = p + R @ np.array([dx, dy, 0.0])
                angle = float(seg["arc"]["angle"])
                segs.append(Segment(center=tuple(center), angle=angle))
                rel = p - center
                ca, sa = np.cos(angle), np.sin(angle)
                p = center + np.array([ca * rel[0] - sa * rel[1], sa * rel[0] + ca * rel[1],
                                       rel[2]])
        self.path = GripperPath(T0, segs, speed=self.speed, ramp=self.ramp, t0=t)
        self.problem = ctx.check_whole_body(t, self.path.t_end + self.SETTLE, "gripper path",
                                            self.path)
        if self.problem is not None:
            return
        ctx.ee_ref.set(self.path)
        ctx.note(t, f"gripper path: {len(segs)} segments, {self.path.duration:.1f} s")

    def update(self, ctx, t: float) -> str | None:
        """Record the gripper's error; ``"done"`` once the path has ended and settled (the task
        fails if the path's check failed)."""
        assert self.path is not None
        if self.problem is not None:
            return ctx.fail(f"{self.name}: {self.problem}")
        T = ctx.conf.frame_placement(ctx.robot.end_effector)
        e = pin.log6(self.path.sample(t)[0].actInv(T)).vector
        ctx.gripper_errors.append((t, float(np.linalg.norm(e[:3])),
                                   float(np.linalg.norm(e[3:]))))
        return "done" if t >= self.path.t_end + self.SETTLE else None

    def exit(self, ctx, t: float) -> None:
        """Hold the joints and the base where they are, then drop the task-space reference."""
        ctx.leave_task_space()
