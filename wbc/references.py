"""Switchable references: what the controllers track, swapped by the task's states.

Controllers only ever call ``sample(t)`` (a time or an array of times). The task hands them one
of these objects once, and its states swap the plan underneath: a new
:class:`~wbc.planning.quintic.JointTrajectory` for the arm, a new
:class:`~wbc.planning.base_path.BaseTrajectory` for the base, or a hold (the last point, at
rest). Every swap increments ``version``, so a sampler that prefetches samples
(:class:`wbc.control.rate_limited.RateLimited`) knows to drop them.
"""

from __future__ import annotations

import numpy as np

from wbc.errors import InvalidInputError


class JointReference:
    """Reference of a set of joints: a trajectory, then a hold at its end.

    Args:
        joint_names: The controlled joints (the column order of every sample).
        q_hold: Initial hold position (n,) [rad | m].
    """

    def __init__(self, joint_names: tuple[str, ...], q_hold: np.ndarray):
        self.joint_names = tuple(joint_names)
        self.trajectory = None
        self.version = 0
        self._q_hold = np.array(q_hold, dtype=float)
        self._zero = np.zeros(len(self.joint_names))

    def set(self, trajectory) -> None:
        """Track ``trajectory`` (a JointTrajectory over exactly these joints)."""
        if tuple(trajectory.joint_names) != self.joint_names:
            raise ValueError(f"trajectory joints {trajectory.joint_names} differ from the "
                             f"reference's {self.joint_names}")
        self.trajectory = trajectory
        self._q_hold = np.array(trajectory.q_end, dtype=float)
        self.version += 1

    def hold(self, q: np.ndarray) -> None:
        """Hold still at q (n,)."""
        self.trajectory = None
        self._q_hold = np.array(q, dtype=float)
        self.version += 1

    @property
    def t_end(self) -> float:
        """End time of the current trajectory [s] (-inf when holding)."""
        return -np.inf if self.trajectory is None else self.trajectory.t_end

    @property
    def q_final(self) -> np.ndarray:
        """Where the reference ends up (n,)."""
        return self._q_hold.copy()

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, v, a) at time t [s] ((n,) each), or at an array of times ((len(t), n) each); a
        hold, and a trajectory after its end (it ends at rest), have v = a = 0."""
        if self.trajectory is not None:
            return self.trajectory.sample(t)
        if np.ndim(t) == 0:
            return self._q_hold, self._zero, self._zero
        shape = (len(t), len(self._zero))
        return (np.broadcast_to(self._q_hold, shape), np.zeros(shape), np.zeros(shape))


class BaseReference:
    """Reference of the base: a BaseTrajectory, or a hold pose (x, y, yaw) at rest."""

    def __init__(self, pose_hold: np.ndarray):
        self.trajectory = None
        self.version = 0
        self._pose = np.array(pose_hold, dtype=float)

    def set(self, trajectory) -> None:
        """Follow ``trajectory`` (a BaseTrajectory); its final pose becomes the hold pose."""
        self.trajectory = trajectory
        x, y, yaw, _, _ = trajectory.sample(trajectory.t_end)
        self._pose = np.array([float(x), float(y), float(yaw)])
        self.version += 1

    def hold(self, pose: np.ndarray) -> None:
        """Stop following any trajectory and hold ``pose`` (x [m], y [m], yaw [rad]) at rest."""
        self.trajectory = None
        self._pose = np.array(pose, dtype=float)
        self.version += 1

    @property
    def t_end(self) -> float:
        """End time [s] of the trajectory followed (-inf when holding)."""
        return -np.inf if self.trajectory is None else self.trajectory.t_end

    @property
    def pose_final(self) -> np.ndarray:
        """The pose (x [m], y [m], yaw [rad]) the reference ends at: the trajectory's last or
        the hold pose."""
        return self._pose.copy()

    @property
    def moving(self) -> bool:
        """True while a trajectory (rather than a hold pose) is set."""
        return self.trajectory is not None

    def sample(self, t):
        """(x [m], y [m], yaw [rad], v [m/s], omega [rad/s]) at time t (floats), or at an array
        of times (arrays); after the trajectory's end, and when holding, at rest."""
        if self.trajectory is not None:
            return self.trajectory.sample(t)
        x, y, yaw = self._pose
        if np.ndim(t) == 0:
            return float(x), float(y), float(yaw), 0.0, 0.0
        n = len(t)
        return (np.full(n, x), np.full(n, y), np.full(n, yaw), np.zeros(n), np.zeros(n))


class FrameReference:
    """Task-space reference of the gripper for the whole-body controller: a path, or none.

    ``sample(t)`` returns ``(T_world_frame, twist)`` while a path is set (held at its end after
    it) and None when cleared: the controller then tracks the joint and base references.
    """

    def __init__(self):
        self.path = None
        self.version = 0

    def set(self, path) -> None:
        """Follow ``path`` (``sample(t) -> (T_world_frame, twist)``, e.g. a GripperPath)."""
        if not hasattr(path, "sample"):
            raise InvalidInputError(f"FrameReference.set: {path!r} has no sample(t)")
        self.path = path
        self.version += 1

    def clear(self) -> None:
        """No task-space reference: the joint and base references rule again."""
        self.path = None
        self.version += 1

    def sample(self, t):
        """``(T_world_frame, twist (6,))`` at time t, or None without a path."""
        return None if self.path is None else self.path.sample(t)


class Hold:
    """A constant reference: ``sample(t) = (q, 0, 0)``.

    Args:
        q: Joint positions to hold [rad | m], in the controller's joint order.
    """

    def __init__(self, q):
        q = np.array(q, dtype=float).reshape(-1)
        if not np.all(np.isfinite(q)):
            raise InvalidInputError(f"Hold: positions must be finite, got {q.tolist()}")
        q.setflags(write=False)
        self.q = q
        self._zero = np.zeros_like(q)
        self._zero.setflags(write=False)

    def sample(self, t):
        """(q, 0, 0): the held positions, zero velocity and acceleration, at any time t [s]."""
        return self.q, self._zero, self._zero
