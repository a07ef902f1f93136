"""The kinematic state of a robot: q (and v), with forward kinematics computed once per q.

A :class:`Configuration` is the one owner of a ``pin.Data`` for forward kinematics. Build it (or
:meth:`Configuration.update` it) and the joint placements are computed; frame poses and
Jacobians are then answered from that data without running FK again. It follows pink's
``Configuration``: q is read-only, changed only through :meth:`update`.

Frames and notation: ``T_a_b`` is the pose of frame b in frame a (Pinocchio's ``aMb``); the world
frame is ``world`` (REP-103: x forward, y left, z up). A frame Jacobian ``J_frame`` (6 x nv) maps
the model velocity v to the frame's spatial velocity (linear rows first) in the reference frame
named by ``reference``: ``LOCAL_WORLD_ALIGNED`` (default: at the frame's origin, world axes),
``LOCAL`` or ``WORLD``.

Reduced velocities. For a differential-drive robot the admissible velocities are v = S nu,
nu = (v [m/s], omega [rad/s], joint rates) (:class:`wbc.kinematics.ReducedCoordinates`), so the
frame's velocity is ``J S nu``: :meth:`frame_jacobian_nu` returns ``J S`` (6 x n_nu), whose
columns can never ask the base to move sideways.

Example:
    >>> conf = Configuration(robot, robot.pose("ready"))
    >>> T_world_gripper = conf.frame_placement("gripper_link")
    >>> J = conf.frame_jacobian_nu("gripper_link")       # 6 x n_nu, in nu = (v, omega, ...)
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import pinocchio as pin

from wbc.checks import finite_vector
from wbc.kinematics import ReducedCoordinates
from wbc.robot import Robot

__all__ = ["Configuration"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class Configuration:
    """Robot + configuration q (+ velocity v), forward kinematics done.

    Args:
        robot: The robot.
        q: Configuration of the full model (nq,), planar base first.
        v: Optional velocity (nv,) [rad/s | m/s], default zero.

    Raises:
        InvalidInputError: q or v of the wrong shape or not finite.

    Attributes:
        robot: The robot.
        model: ``robot.model``.
        data: The ``pin.Data`` this configuration owns (its placements are at :attr:`q`).
    """

    def __init__(self, robot: Robot, q: np.ndarray, v: np.ndarray | None = None):
        self.robot = robot
        self.model = robot.model
        self.data = self.model.createData()
        self._frame_ids: dict[str, int] = {}
        self.update(q, v)

    # ------------------------------------------------------------------ state
    def update(self, q: np.ndarray, v: np.ndarray | None = None) -> None:
        """Move to configuration q (and velocity v) and run forward kinematics once.

        Raises:
            InvalidInputError: q or v of the wrong shape or not finite.
        """
        model = self.model
        q = _vector(q, model.nq, "q")
        v = np.zeros(model.nv) if v is None else _vector(v, model.nv, "v")
        q.setflags(write=False)
        v.setflags(write=False)
        self._q, self._v = q, v
        pin.forwardKinematics(model, self.data, q)
        self._frames: dict[int, pin.SE3] = {}
        self._jacobians_ready = False
        self._nu: np.ndarray | None = None

    @property
    def q(self) -> np.ndarray:
        """Configuration (nq,), read-only."""
        return self._q

    @property
    def v(self) -> np.ndarray:
        """Velocity (nv,), read-only."""
        return self._v

    def copy(self) -> Configuration:
        """An independent configuration at the same q and v (its own Data)."""
        return Configuration(self.robot, self._q, self._v)

    def __getstate__(self) -> dict:
        # pin.Data is rebuilt on unpickling: a configuration can be sent to worker processes.
        return {"robot": self.robot, "q": np.array(self._q), "v": np.array(self._v)}

    def __setstate__(self, state: dict) -> None:
        Configuration.__init__(self, state["robot"], state["q"], state["v"])

    # ------------------------------------------------------------------ frames
    def frame_placement(self, frame: str) -> pin.SE3:
        """``T_world_frame``: the frame's pose in the world (a copy)."""
        fid = self._frame_id(frame)
        T = self._frames.get(fid)
        if T is None:
            T = pin.updateFramePlacement(self.model, self.data, fid).copy()
            self._frames[fid] = T
        return T.copy()

    def _frame_id(self, frame: str) -> int:
        fid = self._frame_ids.get(frame)
        if fid is None:  # the robot checks the name (once per frame)
            fid = self._frame_ids[frame] = self.robot.frame_id(frame)
        return fid

    def transform(self, frame_a: str, frame_b: str) -> pin.SE3:
        """``T_a_b``: the pose of frame b in frame a."""
        return self.frame_placement(frame_a).actInv(self.frame_placement(frame_b))

    def frame_jacobian(self, frame: str, reference: pin.ReferenceFrame = _LWA) -> np.ndarray:
        """``J_frame`` (6, nv): v -> the frame's spatial velocity (linear rows first) in
        ``reference`` (default LOCAL_WORLD_ALIGNED)."""
        fid = self._frame_id(frame)
        if not self._jacobians_ready:  # every joint's, once per q, from update's placements
            pin.computeJointJacobians(self.model, self.data)
            self._jacobians_ready = True
        return pin.getFrameJacobian(self.model, self.data, fid, reference)  # a new array

    def frame_jacobian_nu(self, frame: str, reference: pin.ReferenceFrame = _LWA) -> np.ndarray:
        """``J_frame S`` (6, n_nu): the reduced velocities nu -> the frame's spatial velocity."""
        return self.frame_jacobian(frame, reference) @ self.reduced.S

    # ------------------------------------------------------------------ base
    @cached_property
    def reduced(self) -> ReducedCoordinates:
        """The admissible-velocity map v = S nu of the robot (constant in q)."""
        return ReducedCoordinates.of(self.robot)

    @property
    def S(self) -> np.ndarray:
        """S (nv, n_nu): the base's admissible directions and the joints' rates."""
        return self.reduced.S

    @property
    def nu(self) -> np.ndarray:
        """The reduced velocity of :attr:`v` (exact when v is admissible), read-only."""
        if self._nu is None:
            self._nu = self.reduced.nu_from_v(self._v)
            self._nu.setflags(write=False)
        return self._nu

    def base_pose(self) -> np.ndarray:
        """``(x [m], y [m], yaw [rad])`` of the base in the world."""
        return self.robot.base_pose(self._q)

    def joint(self, joint: str) -> float:
        """One joint's position [rad | m] (angle in (-pi, pi] for a continuous joint)."""
        return self.robot.get_joint(self._q, joint)

    def joint_positions(self, joints) -> np.ndarray:
        """Positions of the named joints, in that order."""
        return np.array([self.robot.get_joint(self._q, j) for j in joints])

    # ------------------------------------------------------------------ collision
    def clearance(self, checker, kinds: tuple[str, ...] | None = None):
        """The closest pair at q by a :class:`wbc.collision.CollisionChecker` (which owns the
        collision models): a :class:`wbc.collision.Clearance` with the signed distance [m]
        (< 0: penetration depth) and the two names. ``kinds``: ``"world"``, ``"held"``,
        ``"self"`` (default all)."""
        return checker.clearance(self) if kinds is None else checker.clearance(self, kinds)

    def min_distance(self, checker, kinds: tuple[str, ...] | None = None) -> float:
        """The minimum signed distance [m] over the checker's pairs at q."""
        return float(self.clearance(checker, kinds).distance)

    def closest_pair(self, checker, kinds: tuple[str, ...] | None = None) -> tuple[str, str]:
        """The names of the closest pair at q (robot link or held object, world part or link)."""
        return self.clearance(checker, kinds).pair


def _vector(x, n: int, name: str) -> np.ndarray:
    """A new finite float vector of length n; a float ndarray of that shape is checked without
    the general conversion (update runs every control tick)."""
    if (isinstance(x, np.ndarray) and x.dtype == np.float64 and x.shape == (n,)
            and np.isfinite(x).all()):
        return x.copy()
    return finite_vector(f"Configuration: {name}", x, n)
