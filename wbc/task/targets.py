"""Where the robot must stand and where its gripper must go, computed from the world.

Frames: ``T_world_grasp`` is the pose the gripper frame (``gripper_link``) must reach to hold an
object: its x axis is the horizontal approach direction (from the robot towards the object), z
points up, y = z x x (the fingers close along y). Its origin is the object's centre, the middle of
the finger pads.

Base poses are (x, y, yaw) of base_link in the world.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from wbc.planning.grid import OccupancyGrid
from wbc.world import DropZone, Shelf, WorldObject


def grasp_frame(p_world_target: np.ndarray, approach_world: np.ndarray) -> pin.SE3:
    """Gripper pose at a point with x along the horizontal approach direction and z up."""
    x = np.array([approach_world[0], approach_world[1], 0.0], dtype=float)
    norm = np.linalg.norm(x)
    if norm < 1e-9:
        raise ValueError("the approach direction must have a horizontal component")
    x /= norm
    z = np.array([0.0, 0.0, 1.0])
    y = np.cross(z, x)
    return pin.SE3(np.column_stack([x, y, z]), np.asarray(p_world_target, dtype=float))


PALM_MARGIN = 0.002  # [m] the palm off the near face of an object it grasps


def grasp_point(obj: WorldObject, approach_world: np.ndarray, palm_front: float,
                reach: float) -> np.ndarray:
    """Where the gripper frame goes to grasp ``obj`` [m, world].

    The object's centre c, moved back along the horizontal approach d so that the palm (its
    front ``palm_front`` [m] along the gripper's x, :func:`wbc.grasp.palm_front`) stays
    ``PALM_MARGIN`` off the object's near face,

        p = c - s d,   s = clip(h + PALM_MARGIN + palm_front, 0, reach),

    h the object's half extent along d (the support of its hull), ``reach`` [m] the most the
    object's centre may be ahead of the gripper frame (half the pads' length: still on them).
    An object deeper than that still puts the palm into it: the approach's check says so."""
    d = np.array([approach_world[0], approach_world[1], 0.0], dtype=float)
    d /= np.linalg.norm(d)
    c = obj.T_world_object.translation
    h = float(np.max((obj.corners() - c) @ d))
    return c - float(np.clip(h + PALM_MARGIN + palm_front, 0.0, reach)) * d


def offset(T_world_frame: pin.SE3, d_frame: npt.ArrayLike) -> pin.SE3:
    """The frame moved by a displacement expressed in its own axes [m]."""
    return pin.SE3(T_world_frame.rotation,
                   T_world_frame.translation + T_world_frame.rotation @ np.asarray(d_frame))


def lifted(T_world_frame: pin.SE3, dz: float) -> pin.SE3:
    """The frame moved straight up by dz [m] in the world."""
    return pin.SE3(T_world_frame.rotation, T_world_frame.translation + np.array([0.0, 0.0, dz]))


def shelf_standoff(shelf: Shelf, obj: WorldObject, reach: float, clearance: float,
                   yaw: float = 0.0) -> np.ndarray:
    """Base pose in front of a shelf's open side, facing the object.

    The base stands on the outward normal n of the shelf's open side through the object (turned
    by ``yaw`` [rad] about the vertical for an oblique approach), at a horizontal distance
    ``reach`` [m] from the object, but never closer to the shelf's front face than
    ``clearance`` [m] (footprint radius + margin).
    """
    n = np.array([np.cos(shelf.yaw), np.sin(shelf.yaw)])
    p_obj = obj.T_world_object.translation[:2]
    front = np.asarray(shelf.center_xy) + n * 0.5 * shelf.size[0]
    depth_in = float(np.dot(front - p_obj, n))  # how far the object sits behind the front face
    c, s = np.cos(yaw), np.sin(yaw)
    ray = np.array([c * n[0] - s * n[1], s * n[0] + c * n[1]])
    distance = max(reach, (depth_in + clearance) / max(c, 1e-3))
    p_base = p_obj + ray * distance
    return np.array([p_base[0], p_base[1], np.arctan2(-ray[1], -ray[0])])


def zone_standoff(zone: DropZone, grid_inflated: OccupancyGrid, p_world_from: np.ndarray,
                  reach: float, clearance: float) -> np.ndarray:
    """Base pose beside a drop zone, facing its centre: of the four sides, the free one nearest
    to ``p_world_from``.

    Raises:
        ValueError: No side is free in the inflated grid.
    """
    c = np.asarray(zone.center[:2], dtype=float)
    candidates = []
    for k, n in enumerate(np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])):
        half = 0.5 * zone.size[0 if k % 2 == 0 else 1]
        p = c + n * max(reach, half + clearance)
        if grid_inflated.contains_world(p) and grid_inflated.is_free_world(p):
            candidates.append((float(np.linalg.norm(p - p_world_from[:2])), k, p, n))
    if not candidates:
        raise ValueError(f"no free side to stand beside zone {zone.name!r}")
    _, _, p, n = min(candidates, key=lambda c: (c[0], c[1]))
    return np.array([p[0], p[1], np.arctan2(-n[1], -n[0])])
