"""Base path-tracking task: the base's (v, omega) from the Kanayama law on a base reference.

A differential drive cannot reduce a sideways error directly (its Jacobian row is zero at first
order), so a pose error in the world frame is a poor task for following a path. This task asks
for the twist of a tracking law that provably converges instead
(:func:`wbc.control.base_tracking.kanayama_twist`: the cross-track error turns the heading):

    J nu = f,    J = the (v, omega) rows of nu,    f = kanayama(pose, reference)

with both poses taken at the axle's midpoint (:func:`wbc.control.base_tracking.at_axle`): the
no-slip constraint holds there, so that is the point that moves like a unicycle.

Its error is zero by definition (the feedback on the pose is inside f), so :meth:`error`
returns zeros and the gain is unused; the weight says how strongly the QP follows the law.
"""

from __future__ import annotations

import numpy as np

from wbc.configuration import Configuration
from wbc.control.base_tracking import KanayamaGains, at_axle, kanayama_twist
from wbc.errors import InvalidInputError
from wbc.kinematics import ReducedCoordinates
from wbc.robot import Robot
from wbc.wholebody._joints import BASE_ENTRIES
from wbc.wholebody.tasks.task import Task

__all__ = ["BaseTwistTask"]


class BaseTwistTask(Task):
    """Follow a base reference with the Kanayama twist (module docstring).

    Args:
        robot: A robot with a differential-drive base.
        gains: :class:`~wbc.control.base_tracking.KanayamaGains` or a mapping of them
            (default ``robot.gains["base"]``).
        weight: Weight of the (v, omega) rows [cost s/m, cost s/rad].

    Attributes:
        reference: ``(x_r, y_r, yaw_r, v_r, omega_r)``; None until :meth:`set_reference`.
    """

    def __init__(self, robot: Robot, gains=None, weight: float = 1.0):
        if robot.base is None:
            raise InvalidInputError(f"BaseTwistTask: robot {robot.name!r} has no base")
        super().__init__(0.0, weight)
        if gains is None:
            gains = robot.gains.get("base") or {}
        if not isinstance(gains, KanayamaGains):
            try:
                gains = KanayamaGains(**dict(gains))
            except TypeError as exc:
                raise InvalidInputError(f"BaseTwistTask: the whole-body controller follows the "
                                        f"base path with the Kanayama law (gains kx, ky, "
                                        f"ktheta): {exc}") from None
        self.gains = gains
        reduced = ReducedCoordinates.of(robot)
        self._J = np.zeros((2, reduced.n))
        self._J[[0, 1], [reduced.names.index(e) for e in BASE_ENTRIES]] = 1.0
        self._J.setflags(write=False)
        self.reference: tuple | None = None

    def set_reference(self, reference) -> None:
        """Follow ``(x_r, y_r, yaw_r, v_r, omega_r)`` (a base trajectory's sample)."""
        self.reference = tuple(float(x) for x in reference[:5])

    def error(self, conf: Configuration) -> np.ndarray:
        """Zeros (2,): the pose feedback is in :meth:`feedforward`."""
        return np.zeros(2)

    def jacobian(self, conf: Configuration) -> np.ndarray:
        """The (v, omega) selection rows (2, n_nu)."""
        return self._J

    def feedforward(self, conf: Configuration) -> np.ndarray:
        """The Kanayama twist ``(v, omega)`` at the configuration's base pose."""
        if self.reference is None:
            raise InvalidInputError("BaseTwistTask: no reference; call set_reference")
        base = conf.robot.mobile_base()  # the law steers the axle's midpoint, the unicycle point
        return np.array(kanayama_twist(at_axle(base, conf.base_pose()),
                                       at_axle(base, self.reference), self.gains))
