"""Base pose task: the mobile base at a planar pose (x, y, yaw), or only at a heading.

Error, in world axes: ``e = (x - x_t, y - y_t, wrap(yaw - yaw_t))`` [m, m, rad] of the base
frame (the root link, ``base_link``), and its Jacobian the rows (x, y, yaw rate) of that frame's
Jacobian in nu, ``J_base S``: the base moves only along its heading and turns, so the lateral
part of a position error cannot be reduced at once (the least-squares QP turns the base to it,
with the frame task's help). A moving target adds its world rates ``(x_dot, y_dot, yaw_dot)`` as
the feed-forward. ``position_weight=0`` leaves a heading task.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from wbc.angles import wrap_angle
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.robot import BASE_JOINT, Robot
from wbc.wholebody.tasks.task import Task

__all__ = ["BaseTask", "base_frame"]


def base_frame(robot: Robot) -> str:
    """Name of the body frame the planar base joint carries (the root link)."""
    if robot.base is None:
        raise InvalidInputError(f"robot {robot.name!r} has no mobile base")
    jid = robot.model.getJointId(BASE_JOINT)
    for f in robot.model.frames:
        if f.parentJoint == jid and f.type == pin.FrameType.BODY:
            return f.name
    raise InvalidInputError(f"robot {robot.name!r}: no body frame on the base joint")


class BaseTask(Task):
    """Drive the base to a planar pose (module docstring).

    Args:
        robot: A robot with a mobile base.
        position_weight: Weight of the x and y rows [cost]/[m].
        heading_weight: Weight of the yaw row [cost]/[rad].
        gain: Feedback gain [1/s].

    Attributes:
        target: ``(x [m], y [m], yaw [rad])``; None until :meth:`set_target`.
        rates: The target's world rates ``(x_dot [m/s], y_dot [m/s], yaw_dot [rad/s])``.
    """

    def __init__(self, robot: Robot, position_weight: float = 1.0, heading_weight: float = 1.0,
                 gain: float = 2.0):
        super().__init__(gain, [position_weight, position_weight, heading_weight])
        self.frame = base_frame(robot)
        self.target: np.ndarray | None = None
        self.rates = np.zeros(3)

    def set_target(self, pose, rates=None) -> None:
        """Aim at ``pose = (x, y, yaw)``, moving at ``rates`` (default at rest)."""
        pose = np.array(pose, dtype=float)
        rates = np.zeros(3) if rates is None else np.array(rates, dtype=float)
        if pose.shape != (3,) or rates.shape != (3,) or not (
                np.isfinite(pose).all() and np.isfinite(rates).all()):
            raise InvalidInputError(f"BaseTask.set_target: expected (x, y, yaw) and rates as 3 "
                                    f"finite numbers each, got {pose!r}, {rates!r}")
        self.target, self.rates = pose, rates

    def set_target_from_twist(self, pose, v: float, omega: float) -> None:
        """Aim at ``pose`` moving forward at v [m/s] and turning at omega [rad/s]."""
        yaw = float(pose[2])
        self.set_target(pose, (v * math.cos(yaw), v * math.sin(yaw), omega))

    def _pose(self, conf: Configuration) -> np.ndarray:
        T = conf.frame_placement(self.frame)
        R = T.rotation
        return np.array([T.translation[0], T.translation[1], math.atan2(R[1, 0], R[0, 0])])

    def error(self, conf: Configuration) -> np.ndarray:
        """``(x - x_t, y - y_t, wrap(yaw - yaw_t))`` [m, m, rad]."""
        if self.target is None:
            raise InvalidInputError("BaseTask: no target; call set_target")
        e = self._pose(conf) - self.target
        e[2] = wrap_angle(e[2])
        return e

    def jacobian(self, conf: Configuration) -> np.ndarray:
        """Rows (x, y, yaw) of ``J_base S`` (3, n_nu), world axes."""
        return conf.frame_jacobian_nu(self.frame)[[0, 1, 5]]

    def feedforward(self, conf: Configuration) -> np.ndarray | None:
        """The target's world rates; None at rest."""
        return self.rates if self.rates.any() else None
