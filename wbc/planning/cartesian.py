"""Task-space gripper paths: straight lines and arcs, each segment rest to rest, C2 in time.

A :class:`GripperPath` moves a frame's origin along segments (lines, and arcs about a vertical
axis) at constant orientation; ``sample(t) -> (T_world_frame, twist)`` with the twist in world
axes at the frame (linear [m/s] first, angular [rad/s]: zero, the orientation is constant), what
:class:`wbc.wholebody.tasks.FrameTask` tracks. :meth:`GripperPath.position`,
:meth:`~GripperPath.velocity` and :meth:`~GripperPath.acceleration` take a time or an array of
times (world axes, [m], [m/s], [m/s^2]).

Every segment starts and ends at rest (corners are taken at rest), and its arclength s(t) follows
one of two time scalings built on the quintic smoothstep
``sigma(x) = 10 x^3 - 15 x^4 + 6 x^5`` (sigma(0) = 0, sigma(1) = 1, sigma' and sigma'' zero at both
ends), so position, velocity and acceleration are continuous everywhere:

* ``timing="ramp"`` (long paths at a cruise speed V [m/s] with ramp time T_r [s]): the speed
  rises as ``s_dot = V sigma(t / T_r)``, cruises at V, and falls symmetrically; a segment of
  length L lasts ``T = L / V + T_r`` (peak acceleration 1.875 V / T_r). A segment shorter than
  ``V T_r`` is slowed to ``V = L / T_r`` (then it never cruises).
* ``timing="quintic"`` (short straight motions): the quintic time scaling
  ``s = L sigma(t / T)``, ``T = max(1.875 L / V, T_min)`` with ``T_min`` = ``ramp``: the peak
  speed 1.875 L / T is at most V, the peak acceleration 5.77 L / T^2.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.errors import InvalidInputError

__all__ = ["TIMINGS", "GripperPath", "Segment"]

TIMINGS = ("ramp", "quintic")
_ZERO3 = np.zeros(3)


@dataclass(frozen=True)
class Segment:
    """A line to ``end`` [m], or an arc of ``angle`` [rad] (counter-clockwise positive) about the
    vertical axis through ``center`` [m] when ``center`` is given (then ``end`` is unused)."""

    end: tuple[float, float, float] | None = None
    center: tuple[float, float, float] | None = None
    angle: float = 0.0


def smoothstep(x: float) -> tuple[float, float, float, float]:
    """The quintic smoothstep on x in [0, 1] (clipped): its integral from 0, value, first and
    second derivatives: ``2.5 x^4 - 3 x^5 + x^6``, ``10 x^3 - 15 x^4 + 6 x^5``,
    ``30 x^2 (1 - x)^2``, ``60 x (1 - x) (1 - 2 x)``."""
    x = min(max(x, 0.0), 1.0)
    x2 = x * x
    return (x2 * x2 * (2.5 - 3.0 * x + x2), x2 * x * (10.0 - 15.0 * x + 6.0 * x2),
            30.0 * x2 * (1.0 - x) ** 2, 60.0 * x * (1.0 - x) * (1.0 - 2.0 * x))


class _Profile:
    """Arclength s(t) of one rest-to-rest segment of length L (module docstring)."""

    def __init__(self, length: float, speed: float, ramp: float, timing: str):
        self.L, self.Tr, self.timing = length, ramp, timing
        if length <= 0.0:
            self.V, self.T = 0.0, 0.0
        elif timing == "quintic":
            self.T = max(1.875 * length / speed, ramp)
            self.V = 1.875 * length / self.T  # peak speed
        else:
            self.V = min(speed, length / ramp)
            self.T = length / self.V + ramp

    def __call__(self, t: float) -> tuple[float, float, float]:
        """(s [m], s_dot [m/s], s_ddot [m/s^2]) at local time t."""
        V, Tr, T, L = self.V, self.Tr, self.T, self.L
        if V == 0.0 or t <= 0.0:
            return 0.0, 0.0, 0.0
        if t >= T:
            return L, 0.0, 0.0
        if self.timing == "quintic":
            _, s, ds, dds = smoothstep(t / T)
            return L * s, L / T * ds, L / (T * T) * dds
        if t < Tr:
            i, s, ds, _ = smoothstep(t / Tr)
            return V * Tr * i, V * s, V / Tr * ds
        if t > T - Tr:
            i, s, ds, _ = smoothstep((T - t) / Tr)
            return L - V * Tr * i, V * s, -V / Tr * ds
        return V * (t - 0.5 * Tr), V, 0.0


class GripperPath:
    """A frame's path through segments from ``T_start`` (module docstring).

    Args:
        T_start: Start pose of the frame, ``T_world_frame`` (its orientation is kept).
        segments: The segments, in order.
        speed: Cruise speed (``ramp``) or peak speed (``quintic``) [m/s], > 0.
        ramp: Ramp time of each segment's start and stop (``ramp``) or shortest segment
            duration (``quintic``) [s], > 0.
        t0: Start time [s]; before it the frame is held at ``T_start``.
        timing: ``"ramp"`` or ``"quintic"`` (module docstring).

    Raises:
        InvalidInputError: A non-positive or non-finite speed or ramp, an unknown timing, a
            segment with neither end nor centre, or an arc whose centre is on the path.
    """

    def __init__(self, T_start: pin.SE3, segments: Sequence[Segment], speed: float = 0.2,
                 ramp: float = 1.0, t0: float = 0.0, timing: str = "ramp"):
        if not (math.isfinite(speed) and speed > 0 and math.isfinite(ramp) and ramp > 0):
            raise InvalidInputError(f"GripperPath: speed and ramp must be > 0, got {speed!r}, "
                                    f"{ramp!r}")
        if timing not in TIMINGS:
            raise InvalidInputError(f"GripperPath: timing: expected one of "
                                    f"{', '.join(TIMINGS)}, got {timing!r}")
        self.T_start = T_start.copy()
        self.t0 = float(t0)
        self.speed, self.ramp, self.timing = float(speed), float(ramp), timing
        self.segments = tuple(segments)
        self._segs: list[tuple[float, _Profile, tuple]] = []  # (t start [s], profile, kind)
        p = np.array(T_start.translation, dtype=float)
        t = self.t0
        for k, seg in enumerate(self.segments):
            if seg.center is not None:
                c = np.array(seg.center, dtype=float)
                r_vec = p - c
                r_vec[2] = 0.0
                radius = math.hypot(r_vec[0], r_vec[1])
                if radius <= 1e-9:
                    raise InvalidInputError(f"GripperPath: segment {k}: the arc's centre is on "
                                            "the path")
                c[2] = p[2]
                length = radius * abs(seg.angle)
                p_end = c + _rot_z(seg.angle) @ r_vec
                kind: tuple = ("arc", tuple(c.tolist()), (float(r_vec[0]), float(r_vec[1])),
                               radius, math.copysign(1.0, seg.angle))
            elif seg.end is not None:
                p_end = np.array(seg.end, dtype=float)
                length = float(np.linalg.norm(p_end - p))
                u = (p_end - p) / length if length > 0 else np.zeros(3)
                kind = ("line", tuple(p.tolist()), tuple(u.tolist()))
            else:
                raise InvalidInputError(f"GripperPath: segment {k}: give an end or a centre")
            prof = _Profile(length, speed, ramp, timing)
            self._segs.append((t, prof, kind))
            t += prof.T
            p = p_end
        self.t_end = t
        self.p_end = p
        self._starts = [seg[0] for seg in self._segs]
        self._R = np.array(T_start.rotation)

    @classmethod
    def line(cls, T_from: pin.SE3, T_to: pin.SE3, speed: float, t0: float = 0.0,
             min_duration: float = 0.5) -> GripperPath:
        """The straight line from ``T_from``'s origin to ``T_to``'s at ``T_to``'s orientation,
        quintic time scaling with peak speed ``speed`` [m/s], lasting at least
        ``min_duration`` [s]."""
        return cls(pin.SE3(T_to.rotation, T_from.translation),
                   [Segment(end=tuple(T_to.translation))], speed=speed, ramp=min_duration,
                   t0=t0, timing="quintic")

    # ------------------------------------------------------------------ timing
    @property
    def duration(self) -> float:
        """Time from t0 to the end of the last segment [s]."""
        return self.t_end - self.t0

    def times(self, rate_hz: float) -> np.ndarray:
        """Ticks ``t0 + k / rate_hz``, k = 0 .. round(duration * rate_hz) [s]."""
        n = int(round(self.duration * rate_hz))
        return self.t0 + np.arange(n + 1) / rate_hz

    @property
    def R_world_frame(self) -> np.ndarray:
        """The constant orientation of the frame (3, 3)."""
        return np.array(self.T_start.rotation)

    # ------------------------------------------------------------------ sampling
    def _state(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(p, v, a) of the frame's origin at time t (world axes), in scalar arithmetic (it
        runs every control tick)."""
        if not self._segs or t <= self.t0:
            return np.array(self.T_start.translation, dtype=float), np.zeros(3), np.zeros(3)
        k = bisect.bisect_right(self._starts, t) - 1
        t_seg, prof, kind = self._segs[k]
        if t >= self.t_end:
            return self.p_end.copy(), np.zeros(3), np.zeros(3)
        s, sd, sdd = prof(t - t_seg)
        if kind[0] == "line":
            _, (x, y, z), (ux, uy, uz) = kind
            return (np.array((x + s * ux, y + s * uy, z + s * uz)),
                    np.array((sd * ux, sd * uy, sd * uz)), np.array((sdd * ux, sdd * uy, sdd * uz)))
        _, (cx, cy, cz), (rx, ry), radius, sign = kind
        c, sn = math.cos(sign * s / radius), math.sin(sign * s / radius)
        x, y = c * rx - sn * ry, sn * rx + c * ry  # r_now = R_z(theta) r_start
        tx, ty = -y * sign / radius, x * sign / radius  # unit tangent: z x r_now, signed
        w2 = sd * sd / (radius * radius)
        return (np.array((cx + x, cy + y, cz)), np.array((sd * tx, sd * ty, 0.0)),
                np.array((sdd * tx - w2 * x, sdd * ty - w2 * y, 0.0)))

    def _map(self, t, k: int) -> np.ndarray:
        if np.ndim(t) == 0:
            return self._state(float(t))[k]
        return np.array([self._state(float(tk))[k] for tk in np.asarray(t).ravel()])

    def position(self, t) -> np.ndarray:
        """Origin of the frame in the world [m], (3,) or (N, 3) for an array of times."""
        return self._map(t, 0)

    def velocity(self, t) -> np.ndarray:
        """Linear velocity of the origin [m/s], world axes; (3,) or (N, 3)."""
        return self._map(t, 1)

    def acceleration(self, t) -> np.ndarray:
        """Linear acceleration of the origin [m/s^2], world axes; (3,) or (N, 3)."""
        return self._map(t, 2)

    def pose(self, t: float) -> pin.SE3:
        """``T_world_frame`` at time t."""
        return pin.SE3(self.T_start.rotation, self._state(float(t))[0])

    def twist(self, t: float) -> np.ndarray:
        """Twist (linear [m/s], angular [rad/s]) at the frame, world axes (6,)."""
        return np.r_[self._state(float(t))[1], np.zeros(3)]

    def sample(self, t: float) -> tuple[pin.SE3, np.ndarray]:
        """``(T_world_frame, twist (6,))`` at time t [s] (held before t0 and after the end):
        the task-space reference interface of the whole-body controller."""
        p, v, _ = self._state(float(t))
        return pin.SE3(self._R, p), np.concatenate((v, _ZERO3))

    def to_dict(self) -> dict:
        """JSON-ready description (times [s], lengths [m], speeds [m/s])."""
        segs = [{"center": list(s.center), "angle": s.angle} if s.center is not None
                else {"end": list(s.end)} for s in self.segments]  # type: ignore[arg-type]
        return {"timing": self.timing, "speed_mps": self.speed, "ramp_s": self.ramp,
                "t0_s": self.t0, "duration_s": self.duration,
                "p_world_start": self.T_start.translation.tolist(),
                "R_world_frame": self.R_world_frame.tolist(), "segments": segs}


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
