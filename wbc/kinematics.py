"""The nonholonomic base map: the admissible velocities of a differential-drive robot.

Frames: ``world`` (REP-103: x forward, y left, z up), ``base_link`` on the floor between the
wheels, the URDF's links above it. ``T_a_b`` is the pose of frame b in frame a (Pinocchio's
``aMb``). Frame poses and Jacobians at a configuration are answered by
:class:`wbc.configuration.Configuration`; this module holds the maps that do not depend on q.

A differential drive moves with a forward speed v [m/s] and a yaw rate omega [rad/s] only: its
wheels cannot slip sideways where they touch the floor. That constraint holds on the wheels'
contact line, below the axle's midpoint A, which for Fetch lies d = 1.2914 mm ahead of base_link's
origin B along base_link's x (``robot.base.axle_offset``). The axle's midpoint is the unicycle:
its velocity is v along the heading. base_link, a rigid point d behind it, moves with

    v_B = v_A + omega z x (-d x_b) = v x_b - d omega y_b,   i.e.  (v_x, v_y) = (v, -d omega)

in the base frame: base_link slips sideways by -d omega whenever the base turns (a turn in place
sweeps base_link around a circle of radius d). In world coordinates

    (x_dot, y_dot, yaw_dot) = S(yaw) @ (v, omega),
    S(yaw) = [[cos yaw,  d sin yaw], [sin yaw, -d cos yaw], [0, 1]],

and the wheels roll without slipping, w_r = (v + omega b/2) / r, w_l = (v - omega b/2) / r (v is
the forward speed of every point of the base's x axis, the axle's included). Pinocchio's planar
joint expresses the base velocity in the base frame, (v_x, v_y, omega), so in the model's tangent
space the constraints are v_y = -d omega and the wheel rates from (v, omega): the map from the
reduced velocities nu = (v, omega, the other joints' rates) to the model's velocity v = S nu is a
constant matrix (:class:`ReducedCoordinates`), and S_dot = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numba
import numpy as np
import pinocchio as pin

from wbc.checks import finite_scalar
from wbc.robot import BASE_JOINT, Robot

__all__ = ["ReducedCoordinates", "base_velocity_map", "integrate", "lateral_velocity"]


def base_velocity_map(yaw: float, axle_offset: float = 0.0) -> np.ndarray:
    """S(yaw): world-frame rates of base_link (x_dot, y_dot, yaw_dot) = S @ (v, omega), with
    base_link ``axle_offset`` d [m] behind the wheels' contact line (module docstring).
    Shape (3, 2)."""
    yaw = finite_scalar("base_velocity_map: yaw [rad]", yaw)
    c, s = math.cos(yaw), math.sin(yaw)
    d = axle_offset
    return np.array([[c, d * s], [s, -d * c], [0.0, 1.0]])


@dataclass(frozen=True)
class ReducedCoordinates:
    """The admissible velocities of a mobile manipulator: v = S @ nu.

    For a differential-drive robot nu = (v [m/s], omega [rad/s], then the rate of every joint
    that is neither the base nor a wheel, in model order). The rows of S for the base are
    (v_x, v_y, omega) = (v, -d omega, omega), d = ``robot.base.axle_offset`` (no sideways slip
    at the wheels' contact line, module docstring); for the wheels, each wheel's rate from
    (v, omega); for the other joints, identity. A robot without a differential-drive base (fixed
    to the world) has S = I and nu = v.

    Attributes:
        S: (nv, n_nu) constant matrix, read-only.
        names: Names of the entries of nu (``"base_v"``, ``"base_omega"``, joint names).
        pivot: For each entry of nu, the row of v it is read from (``nu = v[pivot]`` for an
            admissible v): base v_x for v, base omega for omega, the joint's own row otherwise.
    """

    S: np.ndarray
    names: tuple[str, ...]
    pivot: np.ndarray
    _pivot_values: np.ndarray = field(init=False, repr=False, compare=False)

    @classmethod
    def of(cls, robot: Robot) -> ReducedCoordinates:
        """The map of a robot: the diff-drive map if it has a base, else the identity."""
        m = robot.model
        if robot.base is None:
            names = tuple(m.names[j] for j in range(1, m.njoints) for _ in range(m.joints[j].nv))
            return cls._frozen(np.eye(m.nv), names, np.arange(m.nv))
        base = robot.base
        sl_base = robot.joint_v(BASE_JOINT)
        v_r, v_l = robot.joint_v(base.right_wheel).start, robot.joint_v(base.left_wheel).start
        others = [j for j in robot.joint_names
                  if j not in (BASE_JOINT, base.right_wheel, base.left_wheel)]
        idx = np.array([robot.joint_v(j).start for j in others], dtype=int)
        S = np.zeros((robot.nv, 2 + len(others)))
        S[sl_base.start, 0] = 1.0  # v_x = v
        S[sl_base.start + 1, 1] = -base.axle_offset  # v_y = -d omega: no slip at the axle
        S[sl_base.start + 2, 1] = 1.0  # omega
        # Wheel rates are linear in (v, omega): take the columns from wheel_speeds.
        S[[v_r, v_l], 0] = base.wheel_speeds(1.0, 0.0)
        S[[v_r, v_l], 1] = base.wheel_speeds(0.0, 1.0)
        S[idx, np.arange(2, 2 + len(others))] = 1.0
        pivot = np.concatenate([[sl_base.start, sl_base.start + 2], idx]).astype(int)
        return cls._frozen(S, ("base_v", "base_omega", *others), pivot)

    @classmethod
    def _frozen(cls, S: np.ndarray, names: tuple[str, ...], pivot: np.ndarray
                ) -> ReducedCoordinates:
        S = np.array(S, dtype=float)
        pivot = np.array(pivot, dtype=np.int64)
        S.setflags(write=False)
        pivot.setflags(write=False)
        return cls(S=S, names=tuple(names), pivot=pivot)

    @property
    def n(self) -> int:
        """Size of nu."""
        return self.S.shape[1]

    def v_from_nu(self, nu: np.ndarray) -> np.ndarray:
        """Model velocity v = S nu."""
        return self.S @ nu

    def nu_from_v(self, v: np.ndarray) -> np.ndarray:
        """The reduced velocity nu of an admissible v (exact when v = S nu for some nu), read
        at ``v[pivot]``."""
        return np.asarray(v, dtype=float)[self.pivot] / self._pivot_values

    def __post_init__(self) -> None:
        values = self.S[self.pivot, np.arange(self.S.shape[1])]
        values.setflags(write=False)
        object.__setattr__(self, "_pivot_values", values)  # S[pivot[i], i], for nu_from_v

    def sparse_columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The nonzeros of each column of S, for kernels that multiply by S by index arithmetic.

        Returns:
            ``rows (n, w)``, ``vals (n, w)``, ``count (n,)``: column i has ``count[i]``
            nonzeros ``S[rows[i, a], i] = vals[i, a]`` (rows increasing, padded with zeros).
        """
        S = self.S
        n = S.shape[1]
        cnt = np.count_nonzero(S, axis=0).astype(np.int64)
        width = int(cnt.max()) if n else 0
        rows = np.zeros((n, width), dtype=np.int64)
        vals = np.zeros((n, width))
        for i in range(n):
            r = np.flatnonzero(S[:, i])
            rows[i, :r.size] = r
            vals[i, :r.size] = S[r, i]
        return rows, vals, cnt


def lateral_velocity(robot: Robot, v: np.ndarray) -> float:
    """Sideways speed of the wheels' contact line, ``v_y + d omega`` in the base frame [m/s]
    (v_y, omega of base_link; d = ``robot.base.axle_offset``); zero for admissible motion."""
    i = robot.joint_v(BASE_JOINT).start
    d = robot.base.axle_offset if robot.base is not None else 0.0
    return float(v[i + 1] + d * v[i + 2])


@numba.njit(cache=True)
def _base_arc(q: np.ndarray, v: np.ndarray, dt: float, iq: int, iv: int,
              q_new: np.ndarray) -> None:
    """Overwrite q_new's base entries with the exact arc when 0 < |theta| < 1e-3 (integrate)."""
    theta = v[iv + 2] * dt
    if theta == 0.0 or abs(theta) >= 1e-3:
        return  # Pinocchio's arc is exact to rounding there
    t2 = theta * theta  # the series of sin(theta) / theta and (1 - cos(theta)) / theta
    a = 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0)
    b = theta / 2.0 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0))
    vx, vy = v[iv], v[iv + 1]
    dx, dy = (a * vx - b * vy) * dt, (b * vx + a * vy) * dt  # in the base frame
    c, s = q[iq + 2], q[iq + 3]
    ct, st = math.cos(theta), math.sin(theta)
    c2, s2 = c * ct - s * st, s * ct + c * st
    norm = math.sqrt(c2 * c2 + s2 * s2)
    q_new[iq] = q[iq] + c * dx - s * dy
    q_new[iq + 1] = q[iq + 1] + s * dx + c * dy
    q_new[iq + 2] = c2 / norm
    q_new[iq + 3] = s2 / norm


def integrate(robot: Robot, q: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
    """``q (+) v dt``: Pinocchio's integrate, with the planar base moved along its exact arc.

    The base's body twist (v_x, v_y, omega) held for dt moves it by the SE(2) exponential,
    ``p += R(yaw) V(theta) (v_x, v_y) dt``, ``yaw += theta = omega dt``, with
    ``V = [[a, -b], [b, a]]``, ``a = sin(theta) / theta``, ``b = (1 - cos(theta)) / theta``.
    Pinocchio 4.1's planar integrate loses b to cancellation for small theta (a base turning at
    2e-6 rad/s slid ~1e-11 m sideways per 5 ms step, 3e-9 m/s at the axle); for
    0 < |theta| < 1e-3 the base is moved here with a and b from their series (above, and at 0,
    Pinocchio's arc is exact to rounding), so an admissible v moves the axle along its heading
    to rounding.

    Returns:
        The new q (nq,).
    """
    q_new = pin.integrate(robot.model, q, v * dt)
    if robot.base is not None:
        iq, iv = robot.base_indices
        _base_arc(np.asarray(q, dtype=float), np.asarray(v, dtype=float), float(dt), iq, iv,
                  q_new)
    return q_new
