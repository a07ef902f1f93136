"""Kinematics of the mobile manipulator: frame placements, Jacobians and the nonholonomic map.

Frames: ``world`` (REP-103: x forward, y left, z up), ``base_link`` on the floor between the
wheels, the URDF's links above it. ``T_a_b`` is the pose of frame b in frame a (Pinocchio's
``aMb``).

The nonholonomic base map. A differential drive moves with a forward speed v [m/s] and a yaw rate
omega [rad/s] only: it cannot slip sideways. In world coordinates

    (x_dot, y_dot, yaw_dot) = S(yaw) @ (v, omega),   S(yaw) = [[cos yaw, 0], [sin yaw, 0], [0, 1]],

and its wheels roll without slipping, w_r = (v + omega b/2) / r, w_l = (v - omega b/2) / r.
Pinocchio's planar joint expresses the base velocity in the base frame, (v_x, v_y, omega), so in
the model's tangent space the constraint is v_y = 0 and the wheel rates follow (v, omega): the
map from the reduced velocities nu = (v, omega, the other joints' rates) to the model's
velocity v = S nu is a constant matrix (:class:`ReducedCoordinates`), and S_dot = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.dynamics import _model_data
from wbc.errors import InvalidInputError
from wbc.robot import BASE_JOINT, Robot


def base_velocity_map(yaw: float) -> np.ndarray:
    """S(yaw): world-frame base rates (x_dot, y_dot, yaw_dot) = S @ (v, omega). Shape (3, 2)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, 0.0], [s, 0.0], [0.0, 1.0]])


def frame_jacobian(robot: Robot, q: np.ndarray, frame: str,
                   reference: pin.ReferenceFrame = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
                   ) -> np.ndarray:
    """6 x nv Jacobian of ``frame`` (linear rows first) at q, in the given reference frame.

    Uses the model's cached ``pin.Data`` (see :mod:`wbc.dynamics`: not thread-safe); the result
    is a fresh array."""
    fid = robot.frame_id(frame)
    model, data = _model_data(robot)
    return pin.computeFrameJacobian(model, data, q, fid, reference)


@dataclass(frozen=True)
class ReducedCoordinates:
    """The admissible velocities of a diff-drive mobile manipulator: v = S @ nu.

    nu = (v [m/s], omega [rad/s], then the rate of every joint that is neither the base nor a
    wheel, in model order). The rows of S for the base are (v_x, v_y, omega) = (v, 0, omega); for
    the wheels, each wheel's rate from (v, omega); for the other joints, identity.

    Attributes:
        S: (nv, n_nu) constant matrix.
        names: Names of the entries of nu (``"base_v"``, ``"base_omega"``, joint names).
        idx_v_joints: For nu[2:], their indices in v.
    """

    S: np.ndarray
    names: tuple[str, ...]
    idx_v_joints: np.ndarray

    @classmethod
    def of(cls, robot: Robot) -> ReducedCoordinates:
        """Build the map for a robot with a differential-drive base."""
        if robot.base is None:
            raise InvalidInputError(f"robot {robot.name!r} has no differential-drive base")
        base = robot.base
        sl_base = robot.joint_v(BASE_JOINT)
        v_r, v_l = robot.joint_v(base.right_wheel).start, robot.joint_v(base.left_wheel).start
        others = [j for j in robot.joint_names
                  if j not in (BASE_JOINT, base.right_wheel, base.left_wheel)]
        idx = np.array([robot.joint_v(j).start for j in others], dtype=int)
        S = np.zeros((robot.nv, 2 + len(others)))
        S[sl_base.start, 0] = 1.0  # v_x = v
        S[sl_base.start + 2, 1] = 1.0  # omega
        # Wheel rates are linear in (v, omega): take the columns from wheel_speeds.
        S[[v_r, v_l], 0] = base.wheel_speeds(1.0, 0.0)
        S[[v_r, v_l], 1] = base.wheel_speeds(0.0, 1.0)
        S[idx, np.arange(2, 2 + len(others))] = 1.0
        S.setflags(write=False)
        idx.setflags(write=False)
        return cls(S=S, names=("base_v", "base_omega", *others), idx_v_joints=idx)

    @property
    def n(self) -> int:
        """Size of nu."""
        return self.S.shape[1]

    def v_from_nu(self, nu: np.ndarray) -> np.ndarray:
        """Model velocity v = S nu."""
        return self.S @ nu

    def nu_from_v(self, v: np.ndarray) -> np.ndarray:
        """nu from an admissible v (exact when v = S nu for some nu)."""
        nu = np.empty(self.n)
        nu[0], nu[1] = v[0], v[2]
        nu[2:] = v[self.idx_v_joints]
        return nu


def lateral_velocity(robot: Robot, v: np.ndarray) -> float:
    """Sideways speed of base_link, v_y in the base frame [m/s]; zero for admissible motion."""
    return float(v[robot.joint_v(BASE_JOINT).start + 1])
