"""Drivable paths and time-optimal trajectories for a differential-drive base.

Two separate steps (inspect either on its own):

1. :func:`build_path` -- geometry. From a route in world coordinates (an A* ``path_world``, any
   polyline, or nothing) between two base poses (x, y, yaw) in the ``world`` frame:

   * line-of-sight shortcutting on the (inflated) occupancy grid: from an anchor the path jumps
     to the farthest following route point whose straight segment is free. A segment is free
     when every cell whose CLOSED square it touches is free (an exact supercover: a segment
     through a cell corner or along a cell edge counts all cells sharing it); cells outside the
     grid count as occupied. The route's own consecutive segments are trusted.
   * corners whose heading change is at most ``turn_in_place_threshold_rad`` (default 60 deg)
     are rounded by a symmetric pair of clothoids (curvature ramps linearly 0 -> kappa_max -> 0
     over two arcs of length L, turning Delta/2 each; ``kappa_max = Delta / L``), so curvature
     and therefore omega = kappa v are continuous and the angular acceleration stays bounded.
     The tangent length is ``d = L (X(1) + Y(1) tan(Delta/2))`` with X, Y the Fresnel
     integrals of the unit clothoid; ``d`` starts at the room available on both adjacent
     segments (half a segment when the other end is rounded too) and is halved until the
     curve, sampled into chords of at most res/4 and checked with the closed-square rule plus
     the chords' sagitta, lies in free cells. When no size fits, or the heading change is larger
     than the threshold, the robot stops at the corner and turns in place.
   * the start and goal poses are exact: turn in place at the start to face the first segment
     and at the goal to the goal yaw (the short way round).

   The base drives forwards only.

2. :func:`time_parameterise` -- timing under :class:`DiffDriveLimits`. Turns in place get a
   trapezoidal (or triangular) omega profile within ``min(omega_max, 2 r w_max / b)`` and
   ``alpha_max``. Each drive section (between stops) gets the time-optimal speed profile along
   arc length s on a grid of spacing <= ``ds``: with ``x = v^2`` linear in s on each grid
   interval (constant acceleration ``a = dx/ds / 2``),

   * speed caps: ``v <= v_max``, ``|kappa| v <= omega_max``, wheels
     ``|v +- omega b/2| / r = v (1 + |kappa| b/2) / r <= w_max``, optional
     ``|kappa| v^2 <= a_lat_max`` -- with the largest |kappa| of the interval, so they hold
     everywhere, not only at grid points;
   * ``|a| <= a_max`` and ``|alpha| = |d(kappa v)/dt| = |kappa' v^2 + kappa a| <= alpha_max``
     at both ends of each interval (alpha is affine in s on an interval, so everywhere);
   * a backward pass computes, per grid point, the largest v^2 from which the rest can still be
     driven to a stop (each step a 2-variable LP: the controllable sets of TOPP-RA, Pham & Pham
     2018), then a greedy forward pass takes the largest admissible v^2 at each point. On
     straight parts this is the classic trapezoid (accelerate at a_max, cruise, brake).

:class:`BaseTrajectory` samples (x, y, yaw, v, omega) at any times; by construction
``d(x, y)/dt = v (cos yaw, sin yaw)`` and ``d yaw/dt = omega`` (no sideways motion).

Grid contract: only ``grid.occupied`` (bool ``(ny, nx)`` indexed ``[iy, ix]``),
``grid.resolution`` [m] and ``grid.origin_xy`` (world (x, y) of the outer corner of cell (0, 0);
cell (ix, iy) covers ``origin + [ix, ix+1) x [iy, iy+1) * res``) are used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.special import fresnel

from wbc.angles import wrap_angle
from wbc.checks import finite_scalar
from wbc.errors import InvalidInputError, WbcError
from wbc.planning._util import sample_times
from wbc.planning.grid import (
    _EPS_CELLS,
    _chords_free,
    _grid_frame,
    _point_free,
    _segment_free,
)
from wbc.robot import DiffDriveLimits, axle_pose, base_link_pose

__all__ = [
    "BasePath",
    "BaseTrajectory",
    "DiffDriveLimits",
    "DriveSection",
    "PathOptions",
    "PathPiece",
    "TurnInPlace",
    "build_path",
    "plan_base_trajectory",
    "shortcut_polyline",
    "time_parameterise",
    "turn_trajectory",
]

#: Grid-unit tolerance of the closed-square rule (a touch within this counts as a touch).


def _positive(name: str, value) -> float:
    x = finite_scalar(name, value)
    if x <= 0.0:
        raise InvalidInputError(f"{name} must be positive, got {x}")
    return x


def _pose(name: str, pose) -> tuple[float, float, float]:
    try:
        arr = np.asarray(pose, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be (x, y, yaw) numbers, got {pose!r}") from exc
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be a finite (x [m], y [m], yaw [rad]), got {pose!r}")
    return float(arr[0]), float(arr[1]), float(arr[2])


# ---------------------------------------------------------------------------- limits


# ---------------------------------------------------------------------------- geometry


@dataclass(frozen=True)
class PathPiece:
    """A planar curve whose curvature is affine in arc length: line, arc or clothoid.

    ``yaw(s) = yaw0 + kappa0 s + sharpness s^2 / 2`` and ``(x, y)(s) = (x0, y0) + int_0^s
    (cos yaw, sin yaw) ds'`` in the world frame, for s in ``[0, length]`` [m]; curvature
    ``kappa(s) = kappa0 + sharpness s`` [1/m]. Clothoids are evaluated in closed form with
    Fresnel integrals.
    """

    x0: float
    y0: float
    yaw0: float
    length: float
    kappa0: float = 0.0
    sharpness: float = 0.0

    def evaluate(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x [m], y [m], yaw [rad], kappa [1/m]) at arc lengths ``s`` [m] from the start."""
        s = np.asarray(s, dtype=float)
        k0, c, th0 = self.kappa0, self.sharpness, self.yaw0
        yaw = th0 + k0 * s + 0.5 * c * s * s
        kappa = k0 + c * s
        if c == 0.0 and k0 == 0.0:
            return self.x0 + s * math.cos(th0), self.y0 + s * math.sin(th0), yaw, kappa
        if c == 0.0:
            x = self.x0 + (np.sin(yaw) - math.sin(th0)) / k0
            y = self.y0 - (np.cos(yaw) - math.cos(th0)) / k0
            return x, y, yaw, kappa
        a = abs(c)
        sig = 1.0 if c > 0.0 else -1.0
        scale = math.sqrt(math.pi / a)
        u0 = k0 / c
        phi = th0 - k0 * k0 / (2.0 * c)
        S1, C1 = fresnel((u0 + s) / scale)
        S0, C0 = fresnel(u0 / scale)
        dFc = scale * (C1 - C0)
        dFs = sig * scale * (S1 - S0)
        x = self.x0 + math.cos(phi) * dFc - math.sin(phi) * dFs
        y = self.y0 + math.sin(phi) * dFc + math.cos(phi) * dFs
        return x, y, yaw, kappa

    def end(self) -> tuple[float, float, float, float]:
        """(x, y, yaw, kappa) at ``s = length``."""
        x, y, yaw, kappa = self.evaluate(self.length)
        return float(x), float(y), float(yaw), float(kappa)


@dataclass(frozen=True)
class TurnInPlace:
    """Rotate on the spot at (x, y) [m] from yaw ``yaw_start`` by ``delta_yaw`` [rad]."""

    x: float
    y: float
    yaw_start: float
    delta_yaw: float


@dataclass(frozen=True, eq=False)
class DriveSection:
    """A G2 (position, heading and curvature continuous) curve driven without stopping."""

    pieces: tuple[PathPiece, ...]
    offsets: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        offsets = np.concatenate([[0.0], np.cumsum([p.length for p in self.pieces])])
        offsets.setflags(write=False)
        object.__setattr__(self, "offsets", offsets)

    @property
    def length(self) -> float:
        """Arc length [m]."""
        return float(self.offsets[-1])

    def evaluate(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(x, y, yaw, kappa) at arc lengths ``s`` [m] (1-D array) from the section start."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        idx = np.clip(np.searchsorted(self.offsets, s, side="right") - 1, 0, len(self.pieces) - 1)
        out = [np.empty_like(s) for _ in range(4)]
        for k in np.unique(idx):
            m = idx == k
            vals = self.pieces[k].evaluate(s[m] - self.offsets[k])
            for o, v in zip(out, vals, strict=True):
                o[m] = v
        return tuple(out)

    def sample_xy(self, spacing: float) -> np.ndarray:
        """World points (N, 2) [m] along the section, evenly spaced in arc length by at most
        ``spacing`` [m], both ends included."""
        n = max(2, int(math.ceil(self.length / spacing)) + 1)
        x, y, _, _ = self.evaluate(np.linspace(0.0, self.length, n))
        return np.stack([x, y], axis=1)


@dataclass(frozen=True)
class PathOptions:
    """Options of :func:`build_path`.

    Attributes:
        shortcut: Apply line-of-sight shortcutting to the route.
        smooth: Round corners with clothoids (otherwise turn in place at every corner).
        turn_in_place_threshold_rad: Corners turning more than this [rad] are taken by
            stopping and turning in place.
        corner_tangent_max_m: Optional cap on the tangent length d of a rounded corner [m].
        corner_halvings: How many times a corner that leaves free space is shrunk (halving d)
            before falling back to a turn in place.
    """

    shortcut: bool = True
    smooth: bool = True
    turn_in_place_threshold_rad: float = math.radians(60.0)
    corner_tangent_max_m: float | None = None
    corner_halvings: int = 8

    def __post_init__(self):
        th = finite_scalar("turn_in_place_threshold_rad", self.turn_in_place_threshold_rad)
        if not 0.0 <= th < math.pi:
            raise InvalidInputError(f"turn_in_place_threshold_rad must be in [0, pi), got {th}")
        if self.corner_tangent_max_m is not None:
            _positive("corner_tangent_max_m", self.corner_tangent_max_m)
        if int(self.corner_halvings) != self.corner_halvings or self.corner_halvings < 0:
            raise InvalidInputError(
                f"corner_halvings must be a nonnegative integer, got {self.corner_halvings!r}"
            )


@dataclass(frozen=True, eq=False)
class BasePath:
    """The geometric plan: stops (turns in place) and drive sections, in driving order.

    Attributes:
        pose_start: (x [m], y [m], yaw [rad]) in the world frame.
        pose_goal: The same for the goal.
        sections: :class:`TurnInPlace` and :class:`DriveSection` items in order.
        waypoints_xy: ``(K, 2)`` the shortcut polyline (start and goal included) [m].
        yaw_end: Final yaw [rad], continuous from ``pose_start``'s yaw (equals the goal yaw
            modulo 2 pi).
    """

    pose_start: tuple[float, float, float]
    pose_goal: tuple[float, float, float]
    sections: tuple[TurnInPlace | DriveSection, ...]
    waypoints_xy: np.ndarray
    yaw_end: float

    def __post_init__(self):
        W = np.array(self.waypoints_xy, dtype=float).reshape(-1, 2)
        W.setflags(write=False)
        object.__setattr__(self, "waypoints_xy", W)
        object.__setattr__(self, "sections", tuple(self.sections))
        object.__setattr__(self, "yaw_end", float(self.yaw_end))

    @property
    def length(self) -> float:
        """Driven arc length [m]."""
        return sum(s.length for s in self.sections if isinstance(s, DriveSection))

    def sample_xy(self, spacing: float = 0.01) -> np.ndarray:
        """``(N, 2)`` points along the driven curve every <= ``spacing`` [m] (for plots)."""
        spacing = _positive("spacing", spacing)
        parts = [np.array([self.pose_start[:2]])]
        for sec in self.sections:
            if isinstance(sec, DriveSection):
                parts.append(sec.sample_xy(spacing))
        parts.append(np.array([self.pose_goal[:2]]))
        return np.concatenate(parts)


# ---------------------------------------------------------------------------- route handling


def _route_points(route) -> np.ndarray:
    if route is None:
        return np.zeros((0, 2))
    pts = getattr(route, "path_world", route)
    if isinstance(pts, np.ndarray) and np.issubdtype(pts.dtype, np.integer):
        raise InvalidInputError(
            "route is an integer array: pass world (x, y) [m] as floats (A* cells (ix, iy) "
            "convert with cells_to_polyline(grid, cells))"
        )
    try:
        P = np.asarray(pts, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(
            f"route must be a PlanResult, an (N, 2) world polyline [m] or None, got {route!r}"
        ) from exc
    if P.size == 0:
        return np.zeros((0, 2))
    if P.ndim != 2 or P.shape[1] != 2:
        raise InvalidInputError(f"route must be an (N, 2) polyline of world (x, y), got {P.shape}")
    if not np.all(np.isfinite(P)):
        raise InvalidInputError("route points must be finite (no NaN or inf)")
    return P


def _dedup(P: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    keep = [0]
    for i in range(1, len(P)):
        if np.linalg.norm(P[i] - P[keep[-1]]) > tol:
            keep.append(i)
    Q = P[keep]
    if len(P) > 1 and len(Q) > 1 and np.linalg.norm(P[-1] - Q[-1]) > 0.0:
        Q[-1] = P[-1]  # keep the goal exact when a near-duplicate was merged into it
    return Q


def shortcut_polyline(grid, points) -> np.ndarray:
    """Line-of-sight shortcut of a polyline ``(N, 2)`` [m]; first and last points kept.

    Greedy: from the current anchor, advance while the straight segment from the anchor to the
    next point is free (:func:`segment_is_free`); the last visible point becomes the new anchor.
    The segment to the very next point is kept even if it is not free (the route is trusted).
    """
    occ, res, origin = _grid_frame(grid)
    P = np.asarray(points, dtype=float)
    N = len(P)
    if N <= 2:
        return P.copy()
    out = [P[0]]
    anchor = 0
    while anchor < N - 1:
        best = anchor + 1
        k = anchor + 2
        while k < N and _segment_free(occ, res, origin, P[anchor], P[k]):
            best = k
            k += 1
        out.append(P[best])
        anchor = best
    return np.array(out)


# ---------------------------------------------------------------------------- corners


def _unit_clothoid_xy(delta: float) -> tuple[float, float]:
    """End point (X, Y) of the clothoid of length 1 turning ``delta / 2`` (sharpness delta)."""
    scale = math.sqrt(math.pi / delta)
    S, C = fresnel(1.0 / scale)
    return scale * float(C), scale * float(S)


def _corner_pieces(p_a, yaw_in: float, delta: float, L: float) -> tuple[PathPiece, PathPiece]:
    """Symmetric clothoid pair from tangent point ``p_a`` turning by ``delta`` (signed)."""
    sig = 1.0 if delta > 0.0 else -1.0
    c = float(abs(delta) / (L * L))
    L = float(L)
    first = PathPiece(float(p_a[0]), float(p_a[1]), float(yaw_in), L, 0.0, sig * c)
    x, y, yaw, kappa = first.end()
    second = PathPiece(x, y, yaw, L, kappa, -sig * c)
    return first, second


def _try_corner(occ, res, origin, W, k, yaw_in, delta, d_max, options):
    """Clothoid pieces and tangent length for corner W[k], or None when none fits."""
    ad = abs(delta)
    X1, Y1 = _unit_clothoid_xy(ad)
    g = X1 + Y1 * math.tan(0.5 * ad)
    u_in = (W[k] - W[k - 1]) / np.linalg.norm(W[k] - W[k - 1])
    spacing = 0.25 * res
    for i in range(options.corner_halvings + 1):
        d = d_max * 0.5**i
        L = d / g
        if L <= 1e-9:
            break
        pieces = _corner_pieces(W[k] - d * u_in, yaw_in, delta, L)
        n = max(2, int(math.ceil(L / spacing)) + 1)
        s = np.linspace(0.0, L, n)
        pts = []
        for p in pieces:
            x, y, _, _ = p.evaluate(s)
            pts.append(np.stack([x, y], axis=1))
        P = np.concatenate([pts[0], pts[1][1:]])
        h = L / (n - 1)
        sagitta = (ad / L) * h * h / 8.0
        if _chords_free(occ, res, origin, P, sagitta / res + _EPS_CELLS):
            return pieces, d
    return None


# ---------------------------------------------------------------------------- build_path


def build_path(grid, pose_start, pose_goal, route=None, options: PathOptions | None = None):
    """A drivable path from ``pose_start`` to ``pose_goal`` along ``route``.

    Args:
        grid: Occupancy grid, already inflated by the robot radius (see the module docstring
            for the attributes used).
        pose_start: (x [m], y [m], yaw [rad]) in the world frame.
        pose_goal: The same for the goal.
        route: An A* ``PlanResult`` (its ``path_world`` is used), an ``(N, 2)`` world polyline
            [m], or None for the straight segment. Start and goal positions are prepended and
            appended, so the route may start and end at cell centres.
        options: :class:`PathOptions`.

    Returns:
        The :class:`BasePath`.

    Raises:
        InvalidInputError: Bad poses or route, or a start/goal position in an occupied cell or
            outside the grid.
    """
    options = PathOptions() if options is None else options
    occ, res, origin = _grid_frame(grid)
    start = _pose("pose_start", pose_start)
    goal = _pose("pose_goal", pose_goal)
    for name, pose in (("start", start), ("goal", goal)):
        if not _point_free(occ, res, origin, pose[:2]):
            raise InvalidInputError(
                f"the {name} position ({pose[0]:.3f}, {pose[1]:.3f}) m is in an occupied cell "
                "(or on its edge) or outside the grid"
            )
    P = np.vstack([[start[:2]], _route_points(route), [goal[:2]]])
    P = _dedup(P)
    W = shortcut_polyline(grid, P) if options.shortcut else P
    yaw = start[2]
    sections: list[TurnInPlace | DriveSection] = []
    if len(W) < 2:
        turn = wrap_angle(goal[2] - yaw)
        if turn != 0.0:
            sections.append(TurnInPlace(start[0], start[1], yaw, turn))
        return BasePath(start, goal, tuple(sections), W, yaw + turn)

    seg = np.diff(W, axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    K = len(W)
    delta = np.zeros(K)
    for k in range(1, K - 1):
        delta[k] = wrap_angle(heading[k] - heading[k - 1])
    th = options.turn_in_place_threshold_rad
    smoothable = np.zeros(K, dtype=bool)
    if options.smooth:
        smoothable[1:-1] = (np.abs(delta[1:-1]) <= th) & (np.abs(delta[1:-1]) > 0.0)

    # Tangent lengths of the rounded corners (0 = stop and turn in place).
    d = np.zeros(K)
    corners: dict[int, tuple[PathPiece, PathPiece]] = {}
    yaw_in = yaw + wrap_angle(heading[0] - yaw)
    yaws_in = np.zeros(K)  # unwrapped heading of the segment arriving at vertex k
    for k in range(1, K):
        yaws_in[k] = yaw_in
        if k < K - 1:
            yaw_in += delta[k]
    for k in range(1, K - 1):
        if not smoothable[k]:
            continue
        room_in = lengths[k - 1] - d[k - 1]  # what the previous corner left
        room_out = lengths[k] * (0.5 if (k + 1 < K - 1 and smoothable[k + 1]) else 1.0)
        d_max = min(room_in, room_out)
        if options.corner_tangent_max_m is not None:
            d_max = min(d_max, options.corner_tangent_max_m)
        found = None
        if d_max > 1e-9:
            found = _try_corner(occ, res, origin, W, k, yaws_in[k], delta[k], d_max, options)
        if found is None:
            smoothable[k] = False
        else:
            corners[k], d[k] = found

    pieces: list[PathPiece] = []
    turn0 = wrap_angle(heading[0] - yaw)
    if turn0 != 0.0:
        sections.append(TurnInPlace(start[0], start[1], yaw, turn0))
    yaw = float(yaw + turn0)
    cursor = W[0].copy()
    for k in range(K - 1):
        ell = lengths[k] - d[k] - (d[k + 1] if k + 1 < K - 1 else 0.0)
        if ell > 1e-12:
            pieces.append(PathPiece(float(cursor[0]), float(cursor[1]), float(yaw), float(ell)))
        if k + 1 == K - 1:
            break
        if delta[k + 1] == 0.0:  # collinear: drive straight on
            cursor = W[k + 1].copy()
        elif k + 1 in corners:
            pieces.extend(corners[k + 1])
            yaw += float(delta[k + 1])
            cursor = W[k + 1] + d[k + 1] * seg[k + 1] / lengths[k + 1]
        else:
            if pieces:
                sections.append(DriveSection(tuple(pieces)))
                pieces = []
            sections.append(
                TurnInPlace(float(W[k + 1][0]), float(W[k + 1][1]), float(yaw), float(delta[k + 1]))
            )
            yaw += float(delta[k + 1])
            cursor = W[k + 1].copy()
    if pieces:
        sections.append(DriveSection(tuple(pieces)))
    turn = wrap_angle(goal[2] - yaw)
    if turn != 0.0:
        sections.append(TurnInPlace(goal[0], goal[1], yaw, turn))
    return BasePath(start, goal, tuple(sections), W, yaw + turn)


# ---------------------------------------------------------------------------- timing


@dataclass(frozen=True)
class _TurnProfile:
    """Trapezoidal yaw-rate profile of a turn in place."""

    section: TurnInPlace
    alpha: float
    omega_peak: float
    t_acc: float
    t_cruise: float

    @classmethod
    def make(cls, section: TurnInPlace, limits: DiffDriveLimits) -> _TurnProfile:
        th = abs(section.delta_yaw)
        al = limits.alpha_max
        wp = limits.omega_turn_max
        if th >= wp * wp / al:
            return cls(section, al, wp, wp / al, (th - wp * wp / al) / wp)
        wp = math.sqrt(th * al)
        return cls(section, al, wp, wp / al, 0.0)

    @property
    def duration(self) -> float:
        return 2.0 * self.t_acc + self.t_cruise

    def sample(self, tau: np.ndarray):
        """(x, y, yaw, v, omega, a, alpha) at local times tau in [0, duration]."""
        sec = self.section
        sig = 1.0 if sec.delta_yaw >= 0.0 else -1.0
        al, wp, ta, tc = self.alpha, self.omega_peak, self.t_acc, self.t_cruise
        T = self.duration
        tau = np.clip(tau, 0.0, T)
        td = T - tau
        th_acc = 0.5 * al * ta * ta
        ang = np.where(
            tau < ta,
            0.5 * al * tau * tau,
            np.where(
                tau < ta + tc, th_acc + wp * (tau - ta), abs(sec.delta_yaw) - 0.5 * al * td**2
            ),
        )
        om = np.where(tau < ta, al * tau, np.where(tau < ta + tc, wp, al * td))
        alpha = np.where(tau < ta, al, np.where(tau < ta + tc, 0.0, -al))
        yaw = np.where(tau >= T, sec.yaw_start + sec.delta_yaw, sec.yaw_start + sig * ang)
        z = np.zeros_like(tau)
        return (z + sec.x, z + sec.y, yaw, z, sig * om, z, sig * alpha)


@dataclass(frozen=True, eq=False)
class _DriveProfile:
    """Speed profile of a drive section: v^2 affine in s between grid points."""

    section: DriveSection
    s: np.ndarray  # (N + 1,) arc length of the grid points [m]
    v: np.ndarray  # (N + 1,) speed [m/s]
    t: np.ndarray  # (N + 1,) local time [s]
    acc: np.ndarray  # (N,) constant acceleration of each interval [m/s^2]
    sharp: np.ndarray  # (N,) dkappa/ds of each interval [1/m^2]

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def sample(self, tau: np.ndarray):
        N = self.acc.shape[0]
        tau = np.clip(tau, 0.0, self.duration)
        i = np.clip(np.searchsorted(self.t, tau, side="right") - 1, 0, N - 1)
        dt = tau - self.t[i]
        a = self.acc[i]
        v = np.maximum(self.v[i] + a * dt, 0.0)
        s = np.minimum(self.s[i] + self.v[i] * dt + 0.5 * a * dt * dt, self.s[i + 1])
        x, y, yaw, kappa = self.section.evaluate(s)
        alpha = self.sharp[i] * v * v + kappa * a
        return x, y, yaw, v, kappa * v, a, alpha


def _grid_for(section: DriveSection, ds: float):
    s_parts, k_parts, sharp = [], [], []
    n_pieces = len(section.pieces)
    for j, p in enumerate(section.pieces):
        n = max(1, int(math.ceil(p.length / ds)))
        if n_pieces == 1:
            n = max(n, 2)  # at least one interior point so the base can move at all
        sl = np.linspace(0.0, p.length, n + 1)
        _, _, _, kap = p.evaluate(sl)
        start = 0 if j == 0 else 1
        s_parts.append(section.offsets[j] + sl[start:])
        k_parts.append(np.asarray(kap, dtype=float)[start:])
        sharp.append(np.full(n, p.sharpness))
    return np.concatenate(s_parts), np.concatenate(k_parts), np.concatenate(sharp)


def _rows(D, ka, kb, ks, a_max, alpha) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Constraints A x + B y <= b on (x, y) = (v_i^2, v_{i+1}^2) of one interval."""
    la, lb = ka / D, kb / D
    A = np.array([-1.0, 1.0, ks - la, la - ks, -lb, lb])
    B = np.array([1.0, -1.0, la, -la, ks + lb, -(ks + lb)])
    b = np.array([D * a_max, D * a_max, alpha, alpha, alpha, alpha])
    return A, B, b


_PAIRS = np.array([(i, j) for i in range(10) for j in range(i + 1, 10)])


def _lp_max_x(A, B, b, cap_x, cap_y) -> float:
    """Largest x s.t. A x + B y <= b, 0 <= x <= cap_x, 0 <= y <= cap_y (vertex enumeration)."""
    A = np.concatenate([A, [1.0, -1.0, 0.0, 0.0]])
    B = np.concatenate([B, [0.0, 0.0, 1.0, -1.0]])
    b = np.concatenate([b, [cap_x, 0.0, cap_y, 0.0]])
    i, j = _PAIRS[:, 0], _PAIRS[:, 1]
    det = A[i] * B[j] - A[j] * B[i]
    ok = np.abs(det) > 1e-300
    det = np.where(ok, det, 1.0)
    x = (b[i] * B[j] - b[j] * B[i]) / det
    y = (A[i] * b[j] - A[j] * b[i]) / det
    lhs = A[None, :] * x[:, None] + B[None, :] * y[:, None]
    tol = 1e-12 * (
        1.0 + np.abs(b)[None, :] + np.abs(A[None, :] * x[:, None]) + np.abs(B[None, :] * y[:, None])
    )
    feas = ok & np.all(lhs <= b[None, :] + tol, axis=1)
    if not np.any(feas):
        return 0.0
    return float(min(max(np.max(x[feas]), 0.0), cap_x))


def _forward_y(A, B, b, x, cap_y) -> float:
    r = b - A * x
    hi, lo = cap_y, 0.0
    pos, neg = B > 0.0, B < 0.0
    if np.any(pos):
        hi = min(hi, float(np.min(r[pos] / B[pos])))
    if np.any(neg):
        lo = max(lo, float(np.max(r[neg] / B[neg])))
    return max(hi, lo, 0.0) if hi < lo else max(hi, 0.0)


def _drive_profile(section: DriveSection, limits: DiffDriveLimits, ds: float) -> _DriveProfile:
    s, kap, sharp = _grid_for(section, ds)
    N = s.shape[0] - 1
    D = 2.0 * np.diff(s)
    kmax = np.maximum(np.abs(kap[:-1]), np.abs(kap[1:]))
    r, b, wm = limits.wheel_radius, limits.wheel_separation, limits.wheel_speed_max
    cap_int = np.minimum(limits.v_max**2, (r * wm / (1.0 + 0.5 * b * kmax)) ** 2)
    with np.errstate(divide="ignore"):
        cap_int = np.minimum(cap_int, (limits.omega_max / kmax) ** 2)
        if limits.lateral_accel_max is not None:
            cap_int = np.minimum(cap_int, limits.lateral_accel_max / kmax)
    cap = np.empty(N + 1)
    cap[1:-1] = np.minimum(cap_int[:-1], cap_int[1:])
    cap[0] = cap[-1] = 0.0
    straight = (kap[:-1] == 0.0) & (kap[1:] == 0.0) & (sharp == 0.0)
    am, al = limits.a_max, limits.alpha_max
    Kc = np.zeros(N + 1)
    for i in range(N - 1, -1, -1):
        if straight[i]:
            Kc[i] = min(cap[i], Kc[i + 1] + D[i] * am)
        else:
            rows = _rows(D[i], kap[i], kap[i + 1], sharp[i], am, al)
            Kc[i] = _lp_max_x(*rows, cap[i], Kc[i + 1])
    x = np.zeros(N + 1)
    for i in range(N):
        if straight[i]:
            x[i + 1] = min(Kc[i + 1], x[i] + D[i] * am)
        else:
            rows = _rows(D[i], kap[i], kap[i + 1], sharp[i], am, al)
            x[i + 1] = min(_forward_y(*rows, x[i], Kc[i + 1]), Kc[i + 1])
    x[-1] = 0.0
    v = np.sqrt(np.maximum(x, 0.0))
    vsum = v[:-1] + v[1:]
    if np.any(vsum <= 0.0):
        raise WbcError("time parameterisation stalled: zero speed on an interval of the path")
    dt = D / vsum
    t = np.concatenate([[0.0], np.cumsum(dt)])
    acc = (x[1:] - x[:-1]) / D
    for arr in (s, v, t, acc, sharp):
        arr.setflags(write=False)
    return _DriveProfile(section, s, v, t, acc, sharp)


@dataclass(frozen=True, eq=False)
class BaseTrajectory:
    """A timed, nonholonomically feasible base motion in the world frame.

    Made by :func:`time_parameterise` (or :func:`plan_base_trajectory`); equality is identity.

    The path is the one of the drive's unicycle point, the midpoint of the wheels' contact line;
    :meth:`sample` answers for base_link, ``axle_offset`` d behind it along the heading
    (``p_base = p_axle - d (cos yaw, sin yaw)``, :mod:`wbc.kinematics`), with the same (v, omega).

    Attributes:
        path: The geometric :class:`BasePath` (of the axle's midpoint).
        limits: The :class:`DiffDriveLimits` it was timed for.
        t0: Start time [s].
        duration: Total duration [s].
        axle_offset: d [m] (0: base_link is the unicycle point).
    """

    path: BasePath
    limits: DiffDriveLimits
    t0: float
    duration: float
    _profiles: tuple = field(repr=False)
    _starts: np.ndarray = field(repr=False)
    axle_offset: float = 0.0

    @property
    def t_end(self) -> float:
        """End time ``t0 + duration`` [s]."""
        return self.t0 + self.duration

    @property
    def section_start_times(self) -> np.ndarray:
        """Absolute start time [s] of each item of ``path.sections``."""
        return self.t0 + self._starts

    @property
    def path_xy(self) -> np.ndarray:
        """``(N, 2)`` points of the driven curve [m], for plotting."""
        return self.path.sample_xy()

    def _sample_all(self, t):
        t_arr, scalar = sample_times(t)
        tau = t_arr - self.t0
        n = tau.shape[0]
        xs, ys, ya = self.path.pose_start
        xg, yg, _ = self.path.pose_goal
        out = [np.empty(n) for _ in range(7)]
        before = tau <= 0.0
        for o, val in zip(out, (xs, ys, ya, 0.0, 0.0, 0.0, 0.0), strict=True):
            o[before] = val
        after = tau >= self.duration
        for o, val in zip(out, (xg, yg, self.path.yaw_end, 0.0, 0.0, 0.0, 0.0), strict=True):
            o[after & ~before] = val
        inside = ~before & ~after
        if np.any(inside):
            k = np.clip(
                np.searchsorted(self._starts, tau, side="right") - 1, 0, len(self._profiles) - 1
            )
            for j in np.unique(k[inside]):
                m = inside & (k == j)
                vals = self._profiles[j].sample(tau[m] - self._starts[j])
                for o, val in zip(out, vals, strict=True):
                    o[m] = val
        if self.axle_offset:  # the axle's midpoint -> base_link
            out[0], out[1], _ = base_link_pose(np.stack(out[:3], axis=-1), self.axle_offset).T
        return tuple(float(o[0]) for o in out) if scalar else tuple(out)

    def sample(self, t):
        """(x [m], y [m], yaw [rad], v [m/s], omega [rad/s]) of base_link at time(s) ``t`` [s].

        Vectorised: arrays of shape ``(len(t),)`` for an array ``t``, floats for a scalar.
        Before ``t0`` the start pose at rest, after the end the goal pose at rest (yaw
        continuous, equal to the goal yaw modulo 2 pi).
        """
        return self._sample_all(t)[:5]

    def sample_acceleration(self, t):
        """(a [m/s^2], alpha [rad/s^2]) at time(s) ``t`` [s], shaped as :meth:`sample`."""
        return self._sample_all(t)[5:]

    def wheel_speeds(self, t):
        """``[w_right, w_left]`` rolling speeds [rad/s] at time(s) ``t`` [s] (last axis)."""
        _, _, _, v, om = self.sample(t)
        return self.limits.wheel_speeds(v, om)


def time_parameterise(
    path: BasePath, limits: DiffDriveLimits, t0: float = 0.0, ds: float = 0.005,
    axle_offset: float = 0.0,
) -> BaseTrajectory:
    """Time the path under the diff-drive limits (see the module docstring).

    Args:
        path: From :func:`build_path`, for the axle's midpoint (its start and goal from
            ``DiffDriveBase.axle_pose`` of base_link's).
        limits: :class:`DiffDriveLimits`.
        t0: Start time [s].
        ds: Largest arc-length step of the speed-profile grid [m] (each path piece gets at least
            one interval; finer is closer to time-optimal and slower to compute).
        axle_offset: d [m], base_link behind the axle (``robot.base.axle_offset``).

    Returns:
        The :class:`BaseTrajectory`.
    """
    if not isinstance(path, BasePath):
        raise InvalidInputError(f"path must be a BasePath, got {type(path).__name__}")
    if not isinstance(limits, DiffDriveLimits):
        raise InvalidInputError(f"limits must be DiffDriveLimits, got {type(limits).__name__}")
    t0 = finite_scalar("t0", t0)
    ds = _positive("ds", ds)
    profiles: list[_TurnProfile | _DriveProfile] = []
    for sec in path.sections:
        if isinstance(sec, TurnInPlace):
            profiles.append(_TurnProfile.make(sec, limits))
        elif isinstance(sec, DriveSection) and sec.length > 0.0:
            profiles.append(_drive_profile(sec, limits, ds))
        else:
            raise InvalidInputError(
                f"path sections must be TurnInPlace or DriveSection of positive length, got {sec!r}"
            )
    durations = np.array([p.duration for p in profiles])
    starts = np.concatenate([[0.0], np.cumsum(durations)])
    starts.setflags(write=False)
    return BaseTrajectory(path, limits, t0, float(starts[-1]), tuple(profiles), starts[:-1],
                          float(axle_offset))


def plan_base_trajectory(
    grid_inflated,
    pose_start,
    pose_goal,
    route,
    limits: DiffDriveLimits,
    options: PathOptions | None = None,
    t0: float = 0.0,
    ds: float = 0.005,
    axle_offset: float = 0.0,
) -> BaseTrajectory:
    """:func:`build_path` for the axle's midpoint then :func:`time_parameterise`.

    Args:
        grid_inflated: Occupancy grid inflated by the robot radius.
        pose_start: Start pose of base_link (x [m], y [m], yaw [rad]) in the world frame.
        pose_goal: Goal pose of base_link (x [m], y [m], yaw [rad]) in the world frame.
        route: A* ``PlanResult``, ``(N, 2)`` world polyline [m], or None.
        limits: :class:`DiffDriveLimits`.
        options: :class:`PathOptions`.
        t0: Start time [s].
        ds: Speed-profile grid step [m].
        axle_offset: d [m], base_link behind the axle (``robot.base.axle_offset``).
    """
    start = tuple(axle_pose(_pose("pose_start", pose_start), axle_offset))
    goal = tuple(axle_pose(_pose("pose_goal", pose_goal), axle_offset))
    path = build_path(grid_inflated, start, goal, route, options)
    return time_parameterise(path, limits, t0=t0, ds=ds, axle_offset=axle_offset)


def turn_trajectory(pose_start, yaw_goal: float, limits: DiffDriveLimits, t0: float = 0.0,
                    axle_offset: float = 0.0) -> BaseTrajectory:
    """A turn in place from base_link's pose ``pose_start`` (x [m], y [m], yaw [rad]) to the
    heading ``yaw_goal`` [rad], the shorter way round, about the axle's midpoint (where a
    differential drive turns on the spot), timed by :func:`time_parameterise` from t0 [s]."""
    x, y, yaw = (float(c) for c in axle_pose(_pose("pose_start", pose_start), axle_offset))
    turn = float(wrap_angle(finite_scalar("yaw_goal", yaw_goal) - yaw))
    path = BasePath((x, y, yaw), (x, y, yaw + turn), (TurnInPlace(x, y, yaw, turn),),
                    np.array([[x, y]]), yaw + turn)
    return time_parameterise(path, limits, t0=t0, axle_offset=axle_offset)
