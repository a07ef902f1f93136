"""Frame pose task: a frame of the robot (the gripper) at a target pose, moving with it.

Error. With ``E = T_world_target^-1 T_world_frame`` (the frame's pose in the target's frame),

    e = log6(E) = (linear [m], angular [rad]) in the target's axes,

zero when the frame is at the target. Its rate along the robot's motion is
``de/dt = Jlog6(E) J_frame^LOCAL S nu`` (Jlog6: the right Jacobian of log on SE(3); J^LOCAL S:
the frame's body twist per nu). A target moving with the body twist V_b (T_world_target
evolving as ``T exp(V_b dt)``) changes E to ``E exp(-Ad_{E^-1} V_b dt)``, so the task follows
it with the feed-forward ``f = Jlog6(E) Ad_{E^-1} V_b``. The target twist is given in world
axes at the target's origin (``V = (v_world, w_world)``, what a Cartesian trajectory gives).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.wholebody.tasks.task import Task

__all__ = ["FrameTask"]

_LOCAL = pin.ReferenceFrame.LOCAL


class FrameTask(Task):
    """Drive ``frame`` to :attr:`T_world_target`, following its twist (module docstring).

    Args:
        frame: Name of the robot frame (e.g. ``"gripper_link"``).
        position_weight: Weight of the three linear rows [cost]/[m].
        orientation_weight: Weight of the three angular rows [cost]/[rad].
        gain: Feedback gain [1/s].

    Attributes:
        T_world_target: Target pose (None until :meth:`set_target`).
        twist_target: Target twist (6,), (linear [m/s], angular [rad/s]) in world axes.
    """

    def __init__(self, frame: str, position_weight: float = 1.0, orientation_weight: float = 1.0,
                 gain: float = 10.0):
        super().__init__(gain, [position_weight] * 3 + [orientation_weight] * 3)
        self.frame = frame
        self.T_world_target: pin.SE3 | None = None
        self.twist_target = np.zeros(6)
        self._V_b: pin.Motion | None = None

    def set_target(self, T_world_target: pin.SE3, twist: np.ndarray | None = None) -> None:
        """Aim at a pose, moving with ``twist`` (6,) in world axes (default at rest)."""
        twist = np.zeros(6) if twist is None else np.array(twist, dtype=float)
        if twist.shape != (6,) or not np.isfinite(twist).all():
            raise InvalidInputError(f"FrameTask.set_target: twist must be 6 finite numbers, got "
                                    f"{twist!r}")
        self.T_world_target = T_world_target.copy()
        self.twist_target = twist
        # The target's body twist V_b = (R^T v, R^T w) (its axes, at its origin), for the
        # feed-forward; the rows of twist.reshape(2, 3) @ R are (R^T v)^T and (R^T w)^T.
        self._V_b = (pin.Motion((twist.reshape(2, 3) @ self.T_world_target.rotation).ravel())
                     if twist.any() else None)

    def set_target_from_configuration(self, conf: Configuration) -> None:
        """Aim at the frame's current pose, at rest."""
        self.set_target(conf.frame_placement(self.frame))

    def _target(self) -> pin.SE3:
        if self.T_world_target is None:
            raise InvalidInputError(f"FrameTask({self.frame!r}): no target; call set_target")
        return self.T_world_target

    def _E(self, conf: Configuration) -> pin.SE3:
        return self._target().actInv(conf.frame_placement(self.frame))

    def error(self, conf: Configuration) -> np.ndarray:
        """``log6(T_world_target^-1 T_world_frame)`` (6,) [m, rad]."""
        return np.array(pin.log6(self._E(conf)).vector)

    def jacobian(self, conf: Configuration) -> np.ndarray:
        """``Jlog6(E) J_frame^LOCAL S`` (6, n_nu)."""
        return pin.Jlog6(self._E(conf)) @ conf.frame_jacobian_nu(self.frame, _LOCAL)

    def feedforward(self, conf: Configuration) -> np.ndarray | None:
        """``Jlog6(E) Ad_{E^-1} V_b`` with V_b the target's body twist; None at rest."""
        return self.terms(conf)[2]

    def terms(self, conf: Configuration) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """``(e, J, f)`` with E and Jlog6(E) computed once."""
        E = self._E(conf)
        Jlog = pin.Jlog6(E)
        J = Jlog @ conf.frame_jacobian_nu(self.frame, _LOCAL)
        f = None if self._V_b is None else Jlog @ E.actInv(self._V_b).vector
        return np.array(pin.log6(E).vector), J, f
