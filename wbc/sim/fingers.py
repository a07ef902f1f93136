"""Where the gripper's pads meet an object: the object's surface along the closing axis.

Frames: ``gripper_link`` has x along the fingers, y the closing axis, z completing the frame
(:mod:`wbc.grasp`). The right pad's inner face is the rectangle ``y = +(offset + q_right)``,
``|x| <= l/2``, ``|z| <= h/2`` (l, h = ``robot.gripper.pad_size``), the left pad's the same at
``y = -(offset + q_left)``; the pads close toward y = 0.

A pad coming from +y meets the object where the object's largest y within the pad's footprint
is, one from -y where its smallest is. Both are found by casting closing lines
``p(s) = (x_i, s, z_i)`` (gripper frame) at the object, a box (slab method) or a cylinder (axis
along its local z: the circle in the object's xy plane, clipped by its caps)::

    s_max = max_i (exit of line i),   s_min = min_i (entry of line i)

over the lines that hit. The lines pass through a 3 x 3 grid of the pad's face (corners, edge
midpoints, centre), where a flat face turned by a small angle reaches farthest, and through the
points of the object that can be extreme inside the footprint, clamped to the face: a box's
vertices, a cylinder's axis where it crosses the face's rows (an upright can bulges farthest at
its axis). What the lines can still miss (a box edge crossing the face's border between grid
points) is below the tilt times the grid spacing; the tests measure the true penetration with
coal's exact distances.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.world import WorldObject

__all__ = ["PadSpan", "pad_grid", "span_along_closing_axis"]


@dataclass(frozen=True)
class PadSpan:
    """The object's extent along the gripper's closing axis, within the pads' footprint.

    Attributes:
        s_min: Smallest y of the object there, in gripper_link [m] (the left pad meets it).
        s_max: Largest y [m] (the right pad meets it).
        hits: How many of the closing lines hit the object.
    """

    s_min: float
    s_max: float
    hits: int

    @property
    def width(self) -> float:
        """s_max - s_min [m]: the gap at which both pads touch."""
        return self.s_max - self.s_min


def pad_grid(pad_size: tuple[float, float]) -> np.ndarray:
    """(9, 2) points (x, z) [m] of the pad face: its corners, edge midpoints and centre."""
    hx, hz = 0.5 * pad_size[0], 0.5 * pad_size[1]
    return np.array([(x, z) for x in (-hx, 0.0, hx) for z in (-hz, 0.0, hz)])


def _object_points(obj: WorldObject, T_gripper_object: pin.SE3, grid: np.ndarray) -> np.ndarray:
    """(k, 2) points (x, z) of the pad face facing the object's possibly extreme points."""
    R, p = T_gripper_object.rotation, T_gripper_object.translation
    if obj.shape == "box":
        half = 0.5 * np.asarray(obj.size, dtype=float)
        corners = np.array([(a, b, c) for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)])
        pts = p + (corners * half) @ R.T
        xz = pts[:, [0, 2]]
    else:
        axis = R[:, 2]
        rows = np.unique(grid[:, 1])
        if abs(axis[2]) > 1e-6:  # the axis crosses each row z = z_i of the face
            t = (rows - p[2]) / axis[2]
            xz = np.stack([p[0] + t * axis[0], rows], axis=1)
        else:
            xz = np.array([[p[0], p[2]]])
    hx, hz = np.max(np.abs(grid), axis=0)
    return np.clip(xz, [-hx, -hz], [hx, hz])


def span_along_closing_axis(obj: WorldObject, T_world_gripper: pin.SE3,
                            grid_xz: np.ndarray) -> PadSpan | None:
    """Where the closing lines enter and leave the object (module docstring), or None when no
    line hits it.

    Args:
        obj: The object (its pose and shape).
        T_world_gripper: The gripper's pose.
        grid_xz: The pad face's grid, :func:`pad_grid`.
    """
    T_object_gripper = obj.T_world_object.actInv(T_world_gripper)
    lines_xz = np.vstack([grid_xz, _object_points(obj, T_object_gripper.inverse(), grid_xz)])
    R, p = T_object_gripper.rotation, T_object_gripper.translation
    # line i in the object frame: o_i + s d, d the gripper's y axis
    d = R[:, 1]
    origins = p + lines_xz[:, :1] * R[:, 0] + lines_xz[:, 1:] * R[:, 2]
    if obj.shape == "box":
        s_in, s_out = _box_entries(origins, d, 0.5 * np.asarray(obj.size, dtype=float))
    else:
        s_in, s_out = _cylinder_entries(origins, d, obj.size[0], 0.5 * obj.size[1])
    hit = s_in <= s_out
    if not np.any(hit):
        return None
    return PadSpan(float(np.min(s_in[hit])), float(np.max(s_out[hit])), int(np.sum(hit)))


def _slab(o: np.ndarray, d: float, half: float) -> tuple[np.ndarray, np.ndarray]:
    """Entry and exit parameters of lines o + s d through the slab |x| <= half."""
    if abs(d) < 1e-12:
        inside = np.abs(o) <= half
        return np.where(inside, -np.inf, np.inf), np.where(inside, np.inf, -np.inf)
    a, b = (-half - o) / d, (half - o) / d
    return np.minimum(a, b), np.maximum(a, b)


def _box_entries(origins: np.ndarray, d: np.ndarray, half: np.ndarray):
    s_in = np.full(origins.shape[0], -np.inf)
    s_out = np.full(origins.shape[0], np.inf)
    for k in range(3):
        a, b = _slab(origins[:, k], d[k], half[k])
        s_in, s_out = np.maximum(s_in, a), np.minimum(s_out, b)
    return s_in, s_out


def _cylinder_entries(origins: np.ndarray, d: np.ndarray, radius: float, half_length: float):
    # |(o + s d)_xy|^2 <= r^2: a s^2 + 2 b s + c <= 0
    a = d[0] ** 2 + d[1] ** 2
    b = origins[:, 0] * d[0] + origins[:, 1] * d[1]
    c = origins[:, 0] ** 2 + origins[:, 1] ** 2 - radius ** 2
    if a < 1e-12:  # lines along the axis
        inside = c <= 0.0
        s_in, s_out = np.where(inside, -np.inf, np.inf), np.where(inside, np.inf, -np.inf)
    else:
        disc = b * b - a * c
        root = np.sqrt(np.maximum(disc, 0.0))
        s_in = np.where(disc >= 0.0, (-b - root) / a, np.inf)
        s_out = np.where(disc >= 0.0, (-b + root) / a, -np.inf)
    z_in, z_out = _slab(origins[:, 2], d[2], half_length)
    return np.maximum(s_in, z_in), np.minimum(s_out, z_out)
