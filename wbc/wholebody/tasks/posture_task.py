"""Posture task: joints at target positions (the regularising "rest pose" of a redundant robot).

Error ``e_i = q_i - q_target_i`` [rad | m] for each named joint (wrapped to (-pi, pi] for a
continuous joint), Jacobian the joints' columns of nu (``de_i/dt = nu_i``), feed-forward the
target's own rates. The base is not part of a posture.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from wbc.angles import wrap_angle
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.kinematics import ReducedCoordinates
from wbc.robot import Robot
from wbc.wholebody._joints import JointReader, joint_columns
from wbc.wholebody.tasks.task import Task

__all__ = ["PostureTask"]


class PostureTask(Task):
    """Hold joints at a target posture (module docstring).

    Args:
        robot: The robot.
        joints: Joint names (default every non-base joint of nu).
        weight: Cost weight [cost]/[rad] (scalar, one per joint, or {joint: weight}).
        gain: Feedback gain [1/s].

    Attributes:
        joints: The joints, in the order of the error.
        target: Target positions (n,); None until :meth:`set_target`.
        rates: Target rates (n,) [rad/s | m/s].
    """

    def __init__(self, robot: Robot, joints: Sequence[str] | None = None, weight=1e-2,
                 gain: float = 1.0):
        self.robot = robot
        self.joints, self.columns = joint_columns(robot, joints)
        if isinstance(weight, Mapping):
            weight = [weight.get(j, 0.0) for j in self.joints]
        if np.ndim(weight) and len(weight) != len(self.joints):
            raise InvalidInputError(f"PostureTask.weight: expected {len(self.joints)} weights, "
                                    f"got {len(weight)}")
        super().__init__(gain, weight)
        self._continuous = np.array([robot.is_continuous(j) for j in self.joints])
        self._reader = JointReader(robot, self.joints)
        self._J = np.zeros((len(self.joints), ReducedCoordinates.of(robot).n))
        self._J[np.arange(len(self.joints)), self.columns] = 1.0
        self._J.setflags(write=False)
        self.target: np.ndarray | None = None
        self.rates = np.zeros(len(self.joints))
        self._moving = False
        self._i_continuous = np.flatnonzero(self._continuous)

    def set_target(self, positions, rates=None) -> None:
        """Aim at ``positions`` (n,) or {joint: position}, moving at ``rates`` (default 0)."""
        if not isinstance(positions, np.ndarray) and isinstance(positions, Mapping):
            missing = [j for j in self.joints if j not in positions]
            if missing:
                raise InvalidInputError(f"PostureTask.set_target: no position for {missing}")
            positions = [positions[j] for j in self.joints]
        q = np.array(positions, dtype=float)
        r = np.zeros(len(self.joints)) if rates is None else np.array(rates, dtype=float)
        if q.shape != (len(self.joints),) or r.shape != q.shape or not (
                np.isfinite(q).all() and np.isfinite(r).all()):
            raise InvalidInputError(f"PostureTask.set_target: expected {len(self.joints)} finite "
                                    f"positions and rates for {self.joints}")
        self.target, self.rates = q, r
        self._moving = bool(r.any())

    def set_target_from_configuration(self, conf: Configuration) -> None:
        """Aim at the joints' current positions, at rest."""
        self.set_target(self._reader.positions(conf.q))

    def error(self, conf: Configuration) -> np.ndarray:
        """``q - q_target`` (n,), wrapped for continuous joints."""
        if self.target is None:
            raise InvalidInputError("PostureTask: no target; call set_target")
        e = self._reader.positions(conf.q) - self.target
        ic = self._i_continuous
        if ic.size:
            e[ic] = wrap_angle(e[ic])
        return e

    def jacobian(self, conf: Configuration) -> np.ndarray:
        """The joints' selection rows of nu (n, n_nu), constant."""
        return self._J

    def feedforward(self, conf: Configuration) -> np.ndarray | None:
        """The target's rates; None at rest."""
        return self.rates if self._moving else None
