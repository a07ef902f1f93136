"""Task-space gripper paths: straight lines and arcs at a cruise speed, smoothly started.

A :class:`GripperPath` moves a frame's origin along segments (lines, and arcs about a vertical
axis) at constant orientation; ``sample(t) -> (T_world_frame, twist)`` with the twist in world
axes at the frame (linear [m/s] first, angular [rad/s]: zero, the orientation is constant), what
:class:`wbc.wholebody.tasks.FrameTask` tracks.

Time scaling of a segment of length L [m] at cruise speed V [m/s] with ramp time T_r [s]: the
speed rises as ``V (3 x^2 - 2 x^3)``, ``x = t / T_r`` (continuous acceleration, zero at both
ends of the ramp), cruises at V, and falls symmetrically; each segment starts and ends at rest,
so corners are taken at rest and the reference acceleration is continuous everywhere. A segment
too short for two ramps is slowed to ``V = L / T_r``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.errors import InvalidInputError

__all__ = ["GripperPath", "Segment"]


@dataclass(frozen=True)
class Segment:
    """A line to ``end`` [m], or an arc of ``angle`` [rad] (counter-clockwise positive) about the
    vertical axis through ``center`` [m] when ``center`` is given (then ``end`` is unused)."""

    end: tuple[float, float, float] | None = None
    center: tuple[float, float, float] | None = None
    angle: float = 0.0


class _Profile:
    """Arclength s(t) of one rest-to-rest segment (module docstring)."""

    def __init__(self, length: float, speed: float, ramp: float):
        self.L, self.Tr = length, ramp
        self.V = min(speed, length / ramp) if length > 0 else 0.0
        d_ramp = 0.5 * self.V * ramp
        self.T = 2 * ramp + ((length - 2 * d_ramp) / self.V if self.V > 0 else 0.0)

    def __call__(self, t: float) -> tuple[float, float]:
        """(s [m], s_dot [m/s]) at local time t."""
        V, Tr, T = self.V, self.Tr, self.T
        if V == 0.0 or t <= 0.0:
            return 0.0, 0.0
        if t >= T:
            return self.L, 0.0
        if t < Tr:
            x = t / Tr
            return V * Tr * (x ** 3 - 0.5 * x ** 4), V * (3 * x * x - 2 * x ** 3)
        if t > T - Tr:
            s, sd = self(T - t)
            return self.L - s, sd
        return 0.5 * V * Tr + V * (t - Tr), V


class GripperPath:
    """A frame's path through segments from ``T_start`` (module docstring).

    Args:
        T_start: Start pose of the frame (its orientation is kept).
        segments: The segments, in order.
        speed: Cruise speed [m/s], > 0.
        ramp: Ramp time of each segment's start and stop [s], > 0.
        t0: Start time [s]; before it the frame is held at ``T_start``.
    """

    def __init__(self, T_start: pin.SE3, segments: Sequence[Segment], speed: float = 0.2,
                 ramp: float = 1.0, t0: float = 0.0):
        if not (math.isfinite(speed) and speed > 0 and math.isfinite(ramp) and ramp > 0):
            raise InvalidInputError(f"GripperPath: speed and ramp must be > 0, got {speed!r}, "
                                    f"{ramp!r}")
        self.T_start = T_start.copy()
        self.t0 = float(t0)
        self._segs: list[tuple[float, _Profile, tuple]] = []  # (t start [s], profile, kind)
        p = np.array(T_start.translation, dtype=float)
        t = self.t0
        for k, seg in enumerate(segments):
            if seg.center is not None:
                c = np.array(seg.center, dtype=float)
                r_vec = p - c
                radius = math.hypot(r_vec[0], r_vec[1])
                if radius <= 1e-9:
                    raise InvalidInputError(f"GripperPath: segment {k}: the arc's centre is on "
                                            "the path")
                length = radius * abs(seg.angle)
                p_end = c + _rot_z(seg.angle) @ r_vec
                kind: tuple = ("arc", c, r_vec, radius, math.copysign(1.0, seg.angle))
            elif seg.end is not None:
                p_end = np.array(seg.end, dtype=float)
                length = float(np.linalg.norm(p_end - p))
                u = (p_end - p) / length if length > 0 else np.zeros(3)
                kind = ("line", p.copy(), u)
            else:
                raise InvalidInputError(f"GripperPath: segment {k}: give an end or a centre")
            prof = _Profile(length, speed, ramp)
            self._segs.append((t, prof, kind))
            t += prof.T
            p = p_end
        self.t_end = t
        self.p_end = p

    @property
    def duration(self) -> float:
        """Time from t0 to the end of the last segment [s]."""
        return self.t_end - self.t0

    def sample(self, t: float) -> tuple[pin.SE3, np.ndarray]:
        """``(T_world_frame, twist (6,))`` at time t [s] (held before t0 and after the end)."""
        R = self.T_start.rotation
        if not self._segs or t <= self.t0:
            return pin.SE3(R, self.T_start.translation.copy()), np.zeros(6)
        current = next((seg for seg in self._segs if t < seg[0] + seg[1].T), None)
        if current is None:
            return pin.SE3(R, self.p_end.copy()), np.zeros(6)
        t_seg, prof, kind = current
        s, sd = prof(t - t_seg)
        if kind[0] == "line":
            _, p0, u = kind
            return pin.SE3(R, p0 + s * u), np.r_[sd * u, np.zeros(3)]
        _, c, r_vec, radius, sign = kind
        theta = sign * s / radius
        r_now = _rot_z(theta) @ r_vec
        w = np.array([0.0, 0.0, sign * sd / radius])
        return pin.SE3(R, c + r_now), np.r_[np.cross(w, r_now), np.zeros(3)]


def _rot_z(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
