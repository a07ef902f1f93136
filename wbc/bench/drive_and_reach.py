"""The drive-and-reach reference path: Fetch's gripper along a shelf face, beyond the arm's reach.

Frames: ``world`` (REP-103: x forward, y left, z up), ``base_link`` (the planar base),
``gripper_link`` (the end effector). ``T_a_b`` is the pose of frame b in frame a.

The path, defined once as a function of time t [s] (:class:`GripperPath`):

* the robot starts at :data:`START_POSITIONS` with its base at the world origin, heading +x; the
  gripper is then at ``T_world_start`` (0.90 m ahead of the base, 0.94 m high, pointing ahead);
* leg 1: the gripper moves 3 m straight ahead (+x, the base's heading) at constant height and
  orientation, which no arm reach covers: the base must drive;
* leg 2: it then moves 1 m sideways to the base's starting heading (+y): a differential drive
  cannot slide, so the base must turn.

Each leg starts and ends at rest: its speed s_dot(t) rises from 0 to the cruise speed V
(0.2 m/s) along the quintic time scaling sigma(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 over the ramp
time T_r (1 s), cruises, and falls back the same way, so

    s_dot = V sigma(t / T_r)              (0 <= t < T_r)
    s_dot = V                             (T_r <= t <= T - T_r)
    s_dot = V sigma((T - t) / T_r)        (T - T_r < t <= T),   T = L / V + T_r,

for a leg of length L: position, velocity and acceleration are continuous everywhere (the corner
between the legs included: the gripper is at rest there), the peak acceleration is
1.875 V / T_r = 0.375 m/s^2. The orientation is constant: the reference twist's angular part is
zero. Twists are ``(linear [m/s], angular [rad/s])`` at the gripper's origin in world axes
(Pinocchio's LOCAL_WORLD_ALIGNED).

Example:
    >>> robot = load_robot("fetch")
    >>> q0 = start_configuration(robot)
    >>> path = drive_and_reach_path(robot, q0)
    >>> T_world_gripper, twist = path.pose(3.0), path.twist(3.0)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.robot import Robot

__all__ = ["GRIPPER_FRAME", "START_POSITIONS", "GripperPath", "axle_point",
           "drive_and_reach_path", "start_configuration"]

#: The end-effector frame the path is for.
GRIPPER_FRAME = "gripper_link"
#: Start configuration [rad | m] (base at the origin, heading +x): torso half-way up, elbow bent,
#: wrist levelled so the gripper points ahead, fingers open. Joints not named stay at neutral.
START_POSITIONS = {
    "torso_lift_joint": 0.20,
    "shoulder_pan_joint": 0.0,
    "shoulder_lift_joint": -0.70,
    "upperarm_roll_joint": 0.0,
    "elbow_flex_joint": 1.70,
    "forearm_roll_joint": 0.0,
    "wrist_flex_joint": -1.00,
    "wrist_roll_joint": 0.0,
    "r_gripper_finger_joint": 0.05,
    "l_gripper_finger_joint": 0.05,
}
SPEED = 0.2        # [m/s] cruise speed of the gripper
RAMP_TIME = 1.0    # [s] of each quintic speed ramp
RATE_HZ = 200.0    # [Hz] control rate of the benchmark
LEG_AHEAD = 3.0    # [m] along the base's starting heading
LEG_SIDEWAYS = 1.0  # [m] to its left


def _sigma(tau: Any) -> tuple[Any, Any, Any]:
    """Quintic time scaling on tau in [0, 1] (a number or an array): its integral, value and
    derivative.

    sigma = 10 tau^3 - 15 tau^4 + 6 tau^5, int_0^tau sigma = 2.5 tau^4 - 3 tau^5 + tau^6,
    dsigma/dtau = 30 tau^2 (1 - tau)^2.
    """
    t2 = tau * tau
    return (t2 * t2 * (2.5 - 3.0 * tau + t2), t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2),
            30.0 * t2 * (1.0 - tau) ** 2)


@dataclass(frozen=True)
class GripperPath:
    """Straight legs of a gripper at constant orientation, each rest to rest (module docstring).

    Args:
        T_world_start: The gripper's pose at t = 0.
        legs: World displacement of each leg [m], shape (n_legs, 3).
        speed: Cruise speed V [m/s].
        ramp_time: Duration T_r of each quintic speed ramp [s].
        rate_hz: Rate of :meth:`times` [Hz].

    Raises:
        InvalidInputError: A non-positive speed, ramp time or rate, or a leg shorter than
            ``speed * ramp_time`` (no room for the two ramps).
    """

    T_world_start: pin.SE3
    legs: np.ndarray
    speed: float = SPEED
    ramp_time: float = RAMP_TIME
    rate_hz: float = RATE_HZ
    # Derived in __post_init__ for the scalar sampler.
    _legs_scalar: tuple = field(init=False, repr=False, compare=False)
    _R: np.ndarray = field(init=False, repr=False, compare=False)
    _duration: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        legs = np.array(self.legs, dtype=float).reshape(-1, 3)
        for name in ("speed", "ramp_time", "rate_hz"):
            if not getattr(self, name) > 0:
                raise InvalidInputError(f"GripperPath: {name} must be > 0, got "
                                        f"{getattr(self, name)}")
        lengths = np.linalg.norm(legs, axis=1)
        if np.any(lengths < self.speed * self.ramp_time):
            raise InvalidInputError(
                f"GripperPath: legs: every leg must be >= speed * ramp_time = "
                f"{self.speed * self.ramp_time:g} m long, got {lengths.round(4).tolist()}")
        legs.setflags(write=False)
        object.__setattr__(self, "legs", legs)
        # Per-leg constants of the scalar sampler (sample(t) runs every control tick).
        durations = lengths / self.speed + self.ramp_time
        starts = np.vstack([np.zeros(3), np.cumsum(legs, axis=0)[:-1]])
        p0 = np.array(self.T_world_start.translation)
        object.__setattr__(self, "_legs_scalar", tuple(
            (float(e), float(T), float(L), tuple((p0 + a).tolist()), tuple((d / L).tolist()))
            for e, T, L, a, d in zip(np.cumsum(durations), durations, lengths, starts, legs,
                                     strict=True)))
        object.__setattr__(self, "_R", np.array(self.T_world_start.rotation))
        object.__setattr__(self, "_duration", float(durations.sum()))

    # ------------------------------------------------------------------ timing
    @property
    def lengths(self) -> np.ndarray:
        """Length of each leg [m]."""
        return np.linalg.norm(self.legs, axis=1)

    @property
    def durations(self) -> np.ndarray:
        """Duration of each leg, L / V + T_r [s]."""
        return self.lengths / self.speed + self.ramp_time

    @property
    def duration(self) -> float:
        """Duration of the whole path [s]."""
        return self._duration

    def times(self) -> np.ndarray:
        """The control ticks t_k = k / rate, k = 0 .. round(duration * rate) [s]."""
        n = int(round(self.duration * self.rate_hz))
        return np.arange(n + 1) / self.rate_hz

    # ------------------------------------------------------------------ sampling
    def _leg_profile(self, t: np.ndarray) -> tuple[np.ndarray, ...]:
        """Per time: leg index, and s, s_dot, s_ddot along that leg (t clipped to the path)."""
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration)
        ends = np.cumsum(self.durations)
        leg = np.minimum(np.searchsorted(ends, t, side="left"), len(ends) - 1)
        tl = t - (ends[leg] - self.durations[leg])
        T, L, V, Tr = self.durations[leg], self.lengths[leg], self.speed, self.ramp_time
        up, down = tl < Tr, tl > T - Tr
        s, sd, sdd = V * (tl - 0.5 * Tr), np.full_like(tl, V), np.zeros_like(tl)
        I, S, dS = _sigma(np.clip(tl / Tr, 0.0, 1.0))
        s = np.where(up, V * Tr * I, s)
        sd = np.where(up, V * S, sd)
        sdd = np.where(up, V / Tr * dS, sdd)
        I, S, dS = _sigma(np.clip((T - tl) / Tr, 0.0, 1.0))
        s = np.where(down, L - V * Tr * I, s)
        sd = np.where(down, V * S, sd)
        sdd = np.where(down, -V / Tr * dS, sdd)
        return leg, s, sd, sdd

    def position(self, t) -> np.ndarray:
        """Gripper origin in the world [m], shape (3,) or (N, 3) for an array of times."""
        leg, s, _, _ = self._leg_profile(np.atleast_1d(t))
        starts = np.vstack([np.zeros(3), np.cumsum(self.legs, axis=0)[:-1]])
        u = self.legs[leg] / self.lengths[leg, None]
        p = self.T_world_start.translation + starts[leg] + s[:, None] * u
        return p[0] if np.ndim(t) == 0 else p

    def velocity(self, t) -> np.ndarray:
        """Linear velocity of the gripper origin [m/s], world axes; (3,) or (N, 3)."""
        leg, _, sd, _ = self._leg_profile(np.atleast_1d(t))
        v = sd[:, None] * self.legs[leg] / self.lengths[leg, None]
        return v[0] if np.ndim(t) == 0 else v

    def acceleration(self, t) -> np.ndarray:
        """Linear acceleration of the gripper origin [m/s^2], world axes; (3,) or (N, 3)."""
        leg, _, _, sdd = self._leg_profile(np.atleast_1d(t))
        a = sdd[:, None] * self.legs[leg] / self.lengths[leg, None]
        return a[0] if np.ndim(t) == 0 else a

    @property
    def R_world_gripper(self) -> np.ndarray:
        """The constant orientation of the gripper (3, 3)."""
        return np.array(self.T_world_start.rotation)

    def pose(self, t: float) -> pin.SE3:
        """``T_world_gripper`` reference at time t."""
        return self.sample(t)[0]

    def twist(self, t: float) -> np.ndarray:
        """Reference twist (linear [m/s], angular [rad/s]) at the gripper, world axes (6,)."""
        return self.sample(t)[1]

    def sample(self, t: float) -> tuple[pin.SE3, np.ndarray]:
        """``(T_world_gripper, twist)`` at time t: the task-space reference interface of
        wbc's WholeBodyController (``set_ee_reference``).

        The same profile as :meth:`position` and :meth:`velocity` for one time, in scalar
        arithmetic (it runs every control tick; the array methods serve whole runs)."""
        t = min(max(float(t), 0.0), self._duration)
        legs = self._legs_scalar  # the first leg not ended before t:
        end, T, L, p_start, u = next((leg for leg in legs if t <= leg[0]), legs[-1])
        tl = t - (end - T)
        V, Tr = self.speed, self.ramp_time
        if tl > T - Tr:
            i, sig, _ = _sigma(min((T - tl) / Tr, 1.0))
            s, sd = L - V * Tr * i, V * sig
        elif tl < Tr:
            i, sig, _ = _sigma(max(tl / Tr, 0.0))
            s, sd = V * Tr * i, V * sig
        else:
            s, sd = V * (tl - 0.5 * Tr), V
        p = np.array((p_start[0] + s * u[0], p_start[1] + s * u[1], p_start[2] + s * u[2]))
        twist = np.array((sd * u[0], sd * u[1], sd * u[2], 0.0, 0.0, 0.0))
        return pin.SE3(self._R, p), twist

    def to_dict(self, samples: bool = False) -> dict:
        """JSON-ready description; with ``samples``, the path at every tick of :meth:`times`
        (``t`` [s], ``p`` (N, 3) [m], ``v`` (N, 3) [m/s], ``a`` (N, 3) [m/s^2])."""
        d = {
            "frame": GRIPPER_FRAME,
            "rate_hz": self.rate_hz,
            "speed_mps": self.speed,
            "ramp_time_s": self.ramp_time,
            "legs_m": self.legs.tolist(),
            "duration_s": self.duration,
            "p_world_start": self.T_world_start.translation.tolist(),
            "R_world_gripper": self.R_world_gripper.tolist(),
        }
        if samples:
            t = self.times()
            d.update(t=t.tolist(), p=self.position(t).tolist(), v=self.velocity(t).tolist(),
                     a=self.acceleration(t).tolist())
        return d


def start_configuration(robot: Robot) -> np.ndarray:
    """The q of :data:`START_POSITIONS` with the base at the origin heading +x (joints not named
    at the robot's neutral)."""
    return robot.configuration(START_POSITIONS)


def drive_and_reach_path(robot: Robot, q0: np.ndarray | None = None, *, speed: float = SPEED,
                         ramp_time: float = RAMP_TIME, rate_hz: float = RATE_HZ) -> GripperPath:
    """The drive-and-reach path from configuration q0 (default :func:`start_configuration`):
    3 m along the base's heading, then 1 m to its left, starting at the gripper's pose at q0."""
    q0 = start_configuration(robot) if q0 is None else q0
    conf = Configuration(robot, q0)
    _, _, yaw = conf.base_pose()
    ahead = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    return GripperPath(conf.frame_placement(GRIPPER_FRAME),
                       np.vstack([LEG_AHEAD * ahead, LEG_SIDEWAYS * left]),
                       speed=speed, ramp_time=ramp_time, rate_hz=rate_hz)


def axle_point(robot: Robot) -> np.ndarray:
    """``p_base_axle``: the midpoint of the two wheel joints' origins in base_link [m], the point
    whose sideways velocity a rolling differential drive keeps at zero."""
    if robot.base is None:
        raise InvalidInputError(f"robot {robot.name!r} has no differential-drive base")
    m = robot.model
    # The wheel joints hang from the planar base, so their placements in the parent are in
    # base_link's frame.
    pts = [m.jointPlacements[m.getJointId(w)].translation
           for w in (robot.base.right_wheel, robot.base.left_wheel)]
    return 0.5 * (pts[0] + pts[1])
