"""Tracking of a time-parameterised base trajectory by a differential drive.

Cascade, as on the robot (cmd_vel at 200 Hz, wheel velocity loops at 1 kHz):

1. Outer loop at ``rate_hz``: a tracking law maps the reference ``(x_r, y_r, yaw_r, v_r,
   omega_r) = trajectory.sample(t)`` and the measured pose ``(x, y, yaw)`` to a twist
   ``(v, omega)``; it is held until the next tick.
2. The twist becomes wheel rates ``w = robot.base.wheel_speeds(v, omega)``; if a wheel would
   exceed ``wheel_speed_max`` both (v, omega) are scaled by the same factor, which keeps the
   curvature omega / v (the path's shape) and slows down along it.
3. Inner loop every call: the wheel velocity PI
   (:class:`~wbc.control.wheel_velocity.WheelVelocityPI`), saturated at the effort limit.

The laws act on the drive's unicycle point, the midpoint of the wheels' contact line (``d =
robot.base.axle_offset`` ahead of base_link, :mod:`wbc.kinematics`): the measured and the
reference base_link poses are both moved there (``robot.base.axle_pose``) before the errors are
formed, so (v, omega) is a unicycle's command for the point that moves like one.

Tracking laws (errors in the ROBOT frame)::

    e_x     =  cos(yaw) (x_r - x) + sin(yaw) (y_r - y)          [m]  along the robot's heading
    e_y     = -sin(yaw) (x_r - x) + cos(yaw) (y_r - y)          [m]  to its left
    e_theta =  wrap(yaw_r - yaw)                                [rad]

* ``"kanayama"`` (default; Kanayama, Kimura, Miyazaki & Noguchi, "A stable tracking control
  method for an autonomous mobile robot", ICRA 1990)::

      v     = v_r cos(e_theta) + k_x e_x
      omega = omega_r + v_r (k_y e_y + k_theta sin(e_theta))

  with ``V = (e_x^2 + e_y^2)/2 + (1 - cos e_theta)/k_y`` a Lyapunov function for v_r > 0
  (gains k_x [1/s], k_y [1/m^2], k_theta [1/m] from ``robot.gains["base"]``).
* ``"pid"`` (the seed's law): PID on the signed distance to the reference point,
  ``e_d = sign(e_x) sqrt(e_x^2 + e_y^2)``, and on a heading error ``e_h``: the bearing of the
  point, ``atan2(e_y, e_x)``, when the point is ahead and farther than ``2 near``, the reference
  heading error e_theta when it is nearer than ``near`` or behind, blended linearly in between;
  with feed-forward: ``v = v_r + PID(e_d)``, ``omega = omega_r + PID(e_h)``. It has no proof of
  convergence and corrects a cross-track error only through the bearing term.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from wbc.angles import wrap_angle
from wbc.control.rate_limited import RateLimited
from wbc.control.wheel_velocity import WheelVelocityPI
from wbc.errors import InvalidInputError, UnknownNameError
from wbc.robot import BASE_JOINT, Robot
from wbc.state import State

__all__ = ["BaseTracker", "HeadingPIDGains", "KanayamaGains", "WheelPIGains", "at_axle",
           "kanayama_twist", "tracking_errors"]

LAWS = ("kanayama", "pid")
#: Ticks of the outer loop sampled per (vectorised) trajectory call: a BaseTrajectory's sample
#: costs about 0.1 ms for 64 times and 0.3 ms for 1024 (per tick: 1.6 us against 0.3 us).
_PREFETCH = 1024


def _check_gains(obj) -> None:
    for name, value in vars(obj).items():
        if not (np.isfinite(value) and value >= 0):
            raise InvalidInputError(f"{type(obj).__name__}.{name}: expected a finite gain >= 0, "
                                    f"got {value!r}")


@dataclass(frozen=True)
class KanayamaGains:
    """Gains of the Kanayama law: kx [1/s], ky [1/m^2], ktheta [1/m]."""

    kx: float = 3.0
    ky: float = 30.0
    ktheta: float = 6.0

    def __post_init__(self) -> None:
        _check_gains(self)


@dataclass(frozen=True)
class HeadingPIDGains:
    """Gains of the ``"pid"`` law: distance [1/s, 1/s^2, 1], heading [1/s, 1/s^2, 1];
    ``near`` [m] the distance below which the heading error blends to the reference yaw."""

    kp_dist: float = 2.0
    ki_dist: float = 0.5
    kd_dist: float = 0.0
    kp_heading: float = 4.0
    ki_heading: float = 0.0
    kd_heading: float = 0.0
    near: float = 0.05

    def __post_init__(self) -> None:
        _check_gains(self)
        if self.near <= 0:
            raise InvalidInputError(f"HeadingPIDGains.near must be > 0 [m], got {self.near}")


@dataclass(frozen=True)
class WheelPIGains:
    """Wheel velocity loop: kp [N m s/rad], ki [N m/rad]."""

    kp: float = 8.0
    ki: float = 20.0

    def __post_init__(self) -> None:
        _check_gains(self)


def tracking_errors(pose, reference) -> tuple[float, float, float]:
    """(e_x, e_y, e_theta): the reference pose relative to the robot, in the robot frame.

    Args:
        pose: Robot (x, y, yaw) [m, m, rad] in the world.
        reference: Reference (x_r, y_r, yaw_r, ...).
    """
    x, y, yaw = pose[0], pose[1], pose[2]
    dx, dy = reference[0] - x, reference[1] - y
    c, s = math.cos(yaw), math.sin(yaw)
    return c * dx + s * dy, -s * dx + c * dy, wrap_angle(reference[2] - yaw)


def at_axle(base, pose) -> tuple:
    """A base_link pose or reference ``(x, y, yaw[, v, omega])`` moved to the axle's midpoint
    (:meth:`wbc.robot.DiffDriveBase.axle_pose`), the point the laws steer."""
    # :func:`wbc.robot.axle_pose` in scalar arithmetic (this runs on every outer-loop tick)
    x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
    d = base.axle_offset
    return (x + d * math.cos(yaw), y + d * math.sin(yaw), yaw, *pose[3:])


def kanayama_twist(pose, reference, gains: KanayamaGains) -> tuple[float, float]:
    """The Kanayama law (module docstring): ``(v [m/s], omega [rad/s])`` toward the reference.

    Args:
        pose: Robot (x, y, yaw) [m, m, rad].
        reference: ``(x_r, y_r, yaw_r, v_r, omega_r)``.
        gains: The law's gains.
    """
    e_x, e_y, e_th = tracking_errors(pose, reference)
    v_r, w_r = reference[3], reference[4]
    v = v_r * math.cos(e_th) + gains.kx * e_x
    omega = w_r + v_r * (gains.ky * e_y + gains.ktheta * math.sin(e_th))
    return v, omega


class BaseTracker:
    """Follow a base trajectory with wheel torques (module docstring).

    Args:
        robot: A robot with a differential-drive base.
        trajectory: ``sample(t) -> (x, y, yaw, v, omega)`` (a BaseTrajectory).
        law: ``"kanayama"`` or ``"pid"``.
        gains: :class:`KanayamaGains` / :class:`HeadingPIDGains` (or a mapping of their
            fields); default ``robot.gains["base"]`` for Kanayama, the dataclass defaults for
            PID.
        wheel_gains: :class:`WheelPIGains` or mapping; default ``robot.gains["wheel_velocity"]``.
        rate_hz: Rate of the outer (twist) loop [Hz]; ``math.inf`` = every call.
    """

    gains: KanayamaGains | HeadingPIDGains
    _tick: int | None  # the outer loop's last tick
    _pid_t: float | None  # time of the last "pid" law update [s]

    def __init__(self, robot: Robot, trajectory, law: str = "kanayama", gains=None,
                 wheel_gains=None, rate_hz: float = 200.0):
        if robot.base is None:
            raise InvalidInputError(f"robot {robot.name!r} has no differential-drive base")
        if law not in LAWS:
            raise UnknownNameError("tracking law", law, LAWS)
        if not hasattr(trajectory, "sample"):
            raise InvalidInputError(f"BaseTracker: trajectory {trajectory!r} has no sample(t)")
        if not rate_hz > 0:
            raise InvalidInputError(f"BaseTracker.rate_hz must be > 0 [Hz], got {rate_hz!r}")
        self.robot = robot
        self.base = robot.base
        self.trajectory = trajectory
        self.law = law
        gain_type = KanayamaGains if law == "kanayama" else HeadingPIDGains
        if gains is None and law == "kanayama":
            gains = robot.gains.get("base") or {}
        self.gains = gains if isinstance(gains, gain_type) else gain_type(**dict(gains or {}))
        if wheel_gains is None:
            wheel_gains = robot.gains.get("wheel_velocity") or {}
        self.wheel_gains = (wheel_gains if isinstance(wheel_gains, WheelPIGains)
                            else WheelPIGains(**dict(wheel_gains)))
        self.rate_hz = float(rate_hz)
        self._finite_rate = math.isfinite(self.rate_hz)
        self._sampler = (RateLimited(trajectory, rate_hz, "hold", _PREFETCH)
                         if self._finite_rate else trajectory)
        self._iq = robot.joint_q(BASE_JOINT).start
        #: The wheel velocity loops (a wheel slip fault sets their ``delivery``).
        self.wheel_loop = WheelVelocityPI(robot, self.wheel_gains.kp, self.wheel_gains.ki)
        self.idx_v = self.wheel_loop.idx_v
        self._w_max = self.base.limits.wheel_speed_max
        self.reset()

    def set_trajectory(self, trajectory) -> None:
        """Follow a new trajectory from now on (the wheel integrators carry over)."""
        if not hasattr(trajectory, "sample"):
            raise InvalidInputError(f"BaseTracker: trajectory {trajectory!r} has no sample(t)")
        self.trajectory = trajectory
        self._sampler = (RateLimited(trajectory, self.rate_hz, "hold", _PREFETCH)
                         if self._finite_rate else trajectory)
        self._tick = None
        self._pid_state[:] = 0.0
        self._pid_t = None

    def reset(self) -> None:
        """Zero the integrators and forget the held twist."""
        self._tick = None
        if isinstance(self._sampler, RateLimited):
            self._sampler.reset()
        self.wheel_loop.reset()
        self._pid_state = np.zeros(4)  # integral of e_d, e_h; previous e_d, e_h
        self._pid_t = None
        self.twist_command = (0.0, 0.0)
        self.wheel_speed_ref = (0.0, 0.0)
        self.reference = None

    def pose(self, q: np.ndarray) -> tuple[float, float, float]:
        """The axle midpoint's (x, y, yaw) [m, rad] at q (the unicycle point, module docstring)."""
        i = self._iq
        x, y, c, s = q[i:i + 4].tolist()  # floats: faster arithmetic than numpy scalars
        d = self.base.axle_offset
        return x + d * c, y + d * s, math.atan2(s, c)

    # ----------------------------------------------------------------- outer loop
    def twist(self, t: float, pose, reference) -> tuple[float, float]:
        """The tracking law: (v [m/s], omega [rad/s]) before wheel-speed saturation."""
        g = self.gains  # its type is the law's: KanayamaGains for "kanayama"
        if isinstance(g, KanayamaGains):
            return kanayama_twist(pose, reference, g)
        e_x, e_y, e_th = tracking_errors(pose, reference)
        v_r, w_r = reference[3], reference[4]
        d = math.hypot(e_x, e_y)
        e_d = math.copysign(d, e_x)
        bearing = math.atan2(e_y, e_x)
        # The bearing of the point is meaningless when it is close or behind: use it only for a
        # point ahead, fully beyond 2 near, blending to the reference heading below.
        blend = min(1.0, max(0.0, d / g.near - 1.0)) if e_x > 0.0 else 0.0
        e_h = blend * bearing + (1.0 - blend) * e_th
        st = self._pid_state
        dt = 0.0 if self._pid_t is None else t - self._pid_t
        if dt > 0:
            st[0] += e_d * dt
            st[1] += e_h * dt
            de_d, de_h = (e_d - st[2]) / dt, (e_h - st[3]) / dt
        else:
            de_d = de_h = 0.0
        st[2], st[3] = e_d, e_h
        self._pid_t = t
        v = v_r + g.kp_dist * e_d + g.ki_dist * st[0] + g.kd_dist * de_d
        omega = w_r + g.kp_heading * e_h + g.ki_heading * st[1] + g.kd_heading * de_h
        return v, omega

    def wheel_rates(self, v: float, omega: float) -> tuple[float, float]:
        """The wheel joint rates (right, left) [rad/s] of the twist (v [m/s], omega [rad/s]):
        :meth:`wbc.robot.DiffDriveBase.wheel_speeds` in scalar arithmetic."""
        b = self.base
        half = 0.5 * b.wheel_separation * omega
        r = b.wheel_radius
        return b.right_sign * ((v + half) / r), b.left_sign * ((v - half) / r)

    def saturate(self, v: float, omega: float) -> tuple[float, float]:
        """Scale (v, omega) so no wheel exceeds wheel_speed_max, keeping omega / v."""
        w_r, w_l = self.wheel_rates(v, omega)
        peak = max(abs(w_r), abs(w_l))
        if peak > self._w_max:
            k = self._w_max / peak
            return v * k, omega * k
        return v, omega

    # ----------------------------------------------------------------- command
    def command(self, t: float, state: State) -> np.ndarray:
        """Wheel torques (nv,) [N m], zeros elsewhere."""
        tau = np.zeros(state.v.shape[0])
        self.add_command(t, state, tau)
        return tau

    def add_command(self, t: float, state: State, tau: np.ndarray) -> None:
        """Add the wheel torques of :meth:`command` to ``tau`` (nv,) in place."""
        q, v = state.q, state.v
        if self._finite_rate:
            tick = math.floor(t * self.rate_hz + 1e-9)
            outer = tick != self._tick
            self._tick = tick
        else:
            outer = True
        if outer:
            ref = self._sampler.sample(t)
            self.reference = ref
            self.twist_command = self.saturate(*self.twist(t, self.pose(q),
                                                           at_axle(self.base, ref)))
            self.wheel_speed_ref = self.wheel_rates(*self.twist_command)
        self.wheel_loop.add_command(t, v, self.wheel_speed_ref, tau)

