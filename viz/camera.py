"""The playback's cameras: a chase view that follows the robot and keeps it unoccluded, and
the simpler follow, fixed and top views.

meshcat's orbit camera always looks at the viewer's origin from a fixed position (set per mode,
:func:`camera_offset`, in the start base frame). The camera is therefore moved by moving the
world under it: per frame k the scene root ``wbc`` gets

    T_view_world(k) = Rz(psi_0 - psi_v(k)) @ Trans(-p_look(k)),

so a point at p_look(k) appears at the viewer's origin and the camera sees the world as if it
had turned with the view heading psi_v(k) (psi_0 = the start yaw, for which the camera was
placed). The camera then sits at p_world_camera(k) = p_look(k) + Rz(psi_v(k)) @ offset in the
world. Per mode, from the base pose (x, y, psi) of every frame:

- chase: psi_v = psi_c + delta. psi_c is the base yaw, unwrapped and smoothed by a zero-phase
  Gaussian of standard deviation ``heading_smoothing`` [s] (playback is offline, so the view
  starts turning before the robot does and never jerks). delta picks the side the camera looks
  from: for each frame and each candidate in ``SIDE_CANDIDATES`` the share of sight lines from
  the camera to points on the robot (base, torso, gripper) that a world solid blocks (shelf
  parts, obstacles, raised zones; :func:`occluder_boxes`) is computed, and a Viterbi pass
  chooses the sequence minimising  sum_k [occluded(k, d_k) + SIDE_COST |d_k|] +
  SWITCH_COST * (number of changes); the chosen deltas are smoothed like the heading, so the
  camera orbits to the free side, starting before the view would be blocked.
  p_look = (x + a cos psi_c, y + a sin psi_c, LOOK_HEIGHT), ``look_ahead`` = a [m] in front of
  the base, where the arm works.
- follow: translation only, p_look = (x, y, LOOK_HEIGHT), the view's direction fixed.
- fixed: the start's transform every frame.
- top: like follow, the camera TOP_HEIGHT above the base, looking down.

Rotating the world instead of the camera looks the same on screen (the lights stay with the
camera) and leaves the orbit controls working as usual. What still stands between the camera
and the robot (any mode, or after the user orbits) is faded by the page itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.robot import Robot
from wbc.scenario import CAMERA_MODES
from wbc.viz import scene as sc
from wbc.world import World

TOP_OFFSET_BASE = (-1.2, 0.0, 8.0)  # [m] the top camera: 8 m up, tilted 8.5 deg (a camera
#                                     straight above has no defined azimuth for orbiting)
# View yaw offsets [rad]: the default camera is 120 deg from the heading (behind-left); these
# put it behind-left, behind-right (240), front-left (60) or front-right (300), never straight
# behind (where the torso hides the hand).
SIDE_CANDIDATES = np.deg2rad([0.0, 120.0, -60.0, 180.0])
SIDE_COST = 0.05  # [1/rad] preference for the default side (occlusion costs 1 per frame)
SWITCH_COST = 3.0  # per change of side: about 3 frames fully blocked
SIGHT_POINTS = ((0.0, 0.0, 0.35), (0.0, 0.0, 0.95))  # [m] base-frame points: base, torso


@dataclass(frozen=True)
class ChaseOptions:
    """How the chase camera follows the base.

    Attributes:
        heading_smoothing: [s] standard deviation of the Gaussian smoothing the yaw (0: none).
        look_ahead: [m] how far in front of the base the view is centred.
    """

    heading_smoothing: float = 1.0
    look_ahead: float = 0.3


def smooth(values: np.ndarray, sigma_frames: float) -> np.ndarray:
    """Zero-phase Gaussian smoothing of a (K,) signal; the ends are padded with the edge values
    (so a constant signal is returned unchanged and no offset leaks in at the ends)."""
    x = np.asarray(values, dtype=float)
    if sigma_frames <= 0 or len(x) < 2:
        return x.copy()
    half = int(np.ceil(4.0 * sigma_frames))
    k = np.arange(-half, half + 1, dtype=float)
    kernel = np.exp(-0.5 * (k / sigma_frames) ** 2)
    kernel /= kernel.sum()
    padded = np.concatenate([np.full(half, x[0]), x, np.full(half, x[-1])])
    return np.convolve(padded, kernel, mode="valid")


def base_poses(robot: Robot, qs: np.ndarray) -> np.ndarray:
    """(K, 3) world x [m], y [m], yaw [rad] of the base, yaw unwrapped (continuous)."""
    qs = np.asarray(qs, dtype=float)
    if qs.ndim != 2 or qs.shape[0] < 1 or qs.shape[1] != robot.nq:
        raise InvalidInputError(f"qs: expected (K, {robot.nq}) configurations of robot "
                                f"{robot.name!r}, K >= 1, got shape {qs.shape}")
    poses = np.array([robot.base_pose(q) for q in qs], dtype=float)
    poses[:, 2] = np.unwrap(poses[:, 2])
    return poses


def view_transform(psi_0: float, psi_c: float, p_look: np.ndarray) -> np.ndarray:
    """T_view_world = Rz(psi_0 - psi_c) @ Trans(-p_look) (4x4): p_look maps to the origin."""
    c, s = np.cos(psi_0 - psi_c), np.sin(psi_0 - psi_c)
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return sc.homogeneous(R, -R @ np.asarray(p_look, dtype=float))


def camera_offset(mode: str) -> tuple[float, float, float]:
    """The camera's position relative to the look point, in the start base frame [m]."""
    return TOP_OFFSET_BASE if mode == "top" else sc.CAMERA_OFFSET_BASE


def occluder_boxes(world: World) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The world's solids that can hide the robot, as oriented boxes (centre [m], half sizes
    [m], R_world_box): shelf parts, obstacles (a circle as its bounding square) and the stands
    of raised drop zones."""
    boxes = []
    for shelf in world.shelves.values():
        boxes += [(c, 0.5 * np.asarray(size, dtype=float), R) for c, size, R in shelf.boxes()]
    for ob in world.obstacles:
        h = float(ob.height)
        if ob.shape == "rectangle":
            half_xy, yaw = 0.5 * np.asarray(ob.size_xy, dtype=float), float(ob.yaw)
        else:
            half_xy, yaw = np.full(2, float(ob.radius)), 0.0
        c, s = np.cos(yaw), np.sin(yaw)
        boxes.append((np.array([*ob.center_xy, 0.5 * h]), np.array([*half_xy, 0.5 * h]),
                      np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])))
    for zone in world.zones.values():
        z = float(zone.center[2])
        if z > 0.01:
            boxes.append((np.array([zone.center[0], zone.center[1], 0.5 * z]),
                          np.array([0.5 * zone.size[0], 0.5 * zone.size[1], 0.5 * z]),
                          np.eye(3)))
    return boxes


def blocked(p_from: np.ndarray, p_to: np.ndarray, boxes) -> np.ndarray:
    """For segments p_from[i] -> p_to[i] ((N, 3) each, [m]): does any box cut them? Slab test
    in each box's frame. Returns an (N,) bool array."""
    p_from = np.atleast_2d(np.asarray(p_from, dtype=float))
    p_to = np.atleast_2d(np.asarray(p_to, dtype=float))
    hit = np.zeros(len(p_from), dtype=bool)
    for centre, half, R in boxes:
        a = (p_from - centre) @ R  # R^T (p - c) row-wise: the box frame
        d = (p_to - centre) @ R - a
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (-half - a) / d
            t2 = (half - a) / d
        inside = np.abs(a) <= half  # for d == 0 the slab holds iff the start is inside it
        lo = np.where(d == 0, np.where(inside, -np.inf, np.inf), np.minimum(t1, t2))
        hi = np.where(d == 0, np.where(inside, np.inf, -np.inf), np.maximum(t1, t2))
        t_in, t_out = np.max(lo, axis=1), np.min(hi, axis=1)
        hit |= (t_in <= t_out) & (t_out >= 0.0) & (t_in <= 1.0)
    return hit


def sight_points(robot: Robot, qs: np.ndarray) -> np.ndarray:
    """(K, P, 3) world points the camera should see per frame: SIGHT_POINTS in the base frame
    and the end effector's origin [m]."""
    pts = []
    conf = Configuration(robot, qs[0])
    for q in qs:
        conf.update(q)
        x, y, yaw = robot.base_pose(q)
        c, s = np.cos(yaw), np.sin(yaw)
        row = [np.array([x + c * px - s * py, y + s * px + c * py, pz])
               for px, py, pz in SIGHT_POINTS]
        row.append(np.asarray(conf.frame_placement(robot.end_effector).translation))
        pts.append(row)
    return np.array(pts, dtype=float)


def occlusion(p_look: np.ndarray, psi: np.ndarray, points: np.ndarray, boxes,
              offset=sc.CAMERA_OFFSET_BASE) -> np.ndarray:
    """(K,) share of the sight lines from the camera to ``points`` (K, P, 3) that a box cuts,
    the camera at p_look(k) + Rz(psi(k)) @ offset."""
    ox, oy, oz = offset
    cam = np.column_stack([p_look[:, 0] + np.cos(psi) * ox - np.sin(psi) * oy,
                           p_look[:, 1] + np.sin(psi) * ox + np.cos(psi) * oy,
                           p_look[:, 2] + oz])
    K, P, _ = points.shape
    hit = blocked(np.repeat(cam, P, axis=0), points.reshape(-1, 3), boxes)
    return hit.reshape(K, P).mean(axis=1)


def choose_sides(cost_occluded: np.ndarray, candidates: np.ndarray = SIDE_CANDIDATES,
                 side_cost: float = SIDE_COST, switch_cost: float = SWITCH_COST) -> np.ndarray:
    """Viterbi over the frames: the candidate index per frame minimising the sum of
    ``cost_occluded`` (K, C) + side_cost |candidate| + switch_cost per change."""
    K, C = cost_occluded.shape
    unary = cost_occluded + side_cost * np.abs(np.asarray(candidates))[None, :]
    total = unary[0].copy()
    back = np.zeros((K, C), dtype=int)
    switch = switch_cost * (1.0 - np.eye(C))
    for k in range(1, K):
        step = total[:, None] + switch  # from i (rows) to j (columns)
        back[k] = np.argmin(step, axis=0)
        total = step[back[k], np.arange(C)] + unary[k]
    path = np.empty(K, dtype=int)
    path[-1] = int(np.argmin(total))
    for k in range(K - 1, 0, -1):
        path[k - 1] = back[k, path[k]]
    return path


def view_transforms(robot: Robot, qs: np.ndarray, fps: float, mode: str = "chase",
                    options: ChaseOptions | None = None,
                    world: World | None = None) -> np.ndarray:
    """(K, 4, 4) T_view_world of every frame for the camera ``mode``.

    Args:
        robot: The robot.
        qs: (K, nq) configurations of the frames (qs[0] is where the camera was placed).
        fps: Frames per second (converts ``heading_smoothing`` to frames).
        mode: "chase" (follow and turn with the smoothed heading, see the module docstring),
            "follow" (translation only: T = Trans(-(x, y, LOOK_HEIGHT)), the base at the
            origin, the view's direction fixed), "fixed" (the start's T every frame) or "top"
            (as follow; the page puts the camera above, :func:`camera_offset`).
        options: Chase parameters (default :class:`ChaseOptions`).
        world: For "chase": the world whose solids the camera looks past (None: the side
            never changes).

    Raises:
        InvalidInputError: Unknown mode, fps not positive, bad options.
    """
    if mode not in CAMERA_MODES:
        raise InvalidInputError(f"camera mode {mode!r}: expected one of "
                                f"{', '.join(CAMERA_MODES)}")
    if not (np.isfinite(fps) and fps > 0):
        raise InvalidInputError(f"fps: expected a positive number, got {fps!r}")
    opts = options or ChaseOptions()
    if not (opts.heading_smoothing >= 0 and np.isfinite(opts.look_ahead)):
        raise InvalidInputError(f"chase options: heading_smoothing must be >= 0 [s] and "
                                f"look_ahead finite [m], got {opts}")
    poses = base_poses(robot, qs)
    if mode == "fixed":
        poses[:] = poses[0]
    if mode != "chase":
        return np.array([sc.homogeneous(p=(-x, -y, -sc.LOOK_HEIGHT)) for x, y, _ in poses])
    sigma = opts.heading_smoothing * fps
    psi_c = smooth(poses[:, 2], sigma)
    a = opts.look_ahead
    p_look = np.column_stack([poses[:, 0] + a * np.cos(psi_c), poses[:, 1] + a * np.sin(psi_c),
                              np.full(len(poses), sc.LOOK_HEIGHT)])
    psi_v = psi_c
    boxes = occluder_boxes(world) if world is not None else []
    if boxes:
        points = sight_points(robot, np.asarray(qs, dtype=float))
        cost = np.column_stack([occlusion(p_look, psi_c + d, points, boxes)
                                for d in SIDE_CANDIDATES])
        delta = SIDE_CANDIDATES[choose_sides(cost)]
        psi_v = psi_c + smooth(delta, sigma)
    psi_0 = float(poses[0, 2])
    return np.array([view_transform(psi_0, pv, p) for pv, p in zip(psi_v, p_look, strict=True)])
