"""The warehouse as data: shelves, objects, drop zones and obstacles in the world frame.

All poses are in the world frame (REP-103, z up, the floor at z = 0). A shelf is a box-shaped
frame open on one side (its local +x, the side the robot reaches in from) with horizontal boards
at given heights. Objects are boxes or cylinders (axis along their local z) resting on a surface
or held by the gripper. A drop zone is an axis-aligned region (a bin's inside, walls of a given
height and thickness around it) objects are placed into; an object is in it when its footprint
is inside the walls and its bottom between the zone's floor and the rim.

This module is below every layer (planning, control, task, sim read it); how objects move when
grasped, carried and released is the simulator's business (:mod:`wbc.sim.objects`), which
updates the poses held here through :meth:`World.set_object_pose`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from wbc.errors import InvalidInputError

BOARD_THICKNESS = 0.02  # [m]
BIN_WALL_THICKNESS = 0.01  # [m] a drop zone's walls, outside its size
GRAVITY = 9.81  # [m/s^2], along -z of the world
OBJECT_CELL = 0.5  # [m] side of the floor cells of the objects' spatial index


@dataclass(frozen=True)
class Obstacle:
    """A static obstacle standing on the floor: a footprint extruded to a height.

    Attributes:
        shape: ``"rectangle"`` (``size_xy`` [m], turned by ``yaw`` [rad]) or ``"circle"``
            (``radius`` [m]).
        center_xy: Footprint centre in the world [m].
        height: [m] (for drawing; planning uses the footprint).
    """

    shape: str
    center_xy: tuple[float, float]
    size_xy: tuple[float, float] = (0.0, 0.0)
    radius: float = 0.0
    yaw: float = 0.0
    height: float = 1.0


@dataclass(frozen=True)
class Shelf:
    """A shelf unit.

    Attributes:
        name: Identifier.
        center_xy: Footprint centre in the world [m].
        yaw: Heading of the open side's outward normal, the shelf's local +x [rad].
        size: (depth along local x, width along local y, height) [m].
        boards: Heights of the top surfaces of the boards above the floor [m].
    """

    name: str
    center_xy: tuple[float, float]
    yaw: float
    size: tuple[float, float, float]
    boards: tuple[float, ...]

    @property
    def R_world_shelf(self) -> np.ndarray:
        """Rotation (3, 3) of the shelf frame in the world: ``yaw`` [rad] about +z."""
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def to_local(self, p_world: np.ndarray) -> np.ndarray:
        """A world point in the shelf frame (origin at the footprint centre on the floor)."""
        p = np.asarray(p_world, dtype=float)
        d = p[:2] - np.asarray(self.center_xy)
        c, s = np.cos(self.yaw), np.sin(self.yaw)
        local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        return np.concatenate([local, p[2:]]) if p.shape[0] == 3 else local

    def contains_xy(self, p_world_xy, margin: float = 0.0) -> bool:
        """True when the point lies over the shelf's footprint (grown by margin)."""
        dx = float(p_world_xy[0]) - self.center_xy[0]  # floats: called per object and shelf
        dy = float(p_world_xy[1]) - self.center_xy[1]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return (abs(c * dx + s * dy) <= 0.5 * self.size[0] + margin
                and abs(-s * dx + c * dy) <= 0.5 * self.size[1] + margin)

    def boxes(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Solid parts as (centre_world, size, R_world_part): boards, two side panels, back."""
        depth, width, height = self.size
        parts = []
        for h in self.boards:
            parts.append((np.array([0.0, 0.0, h - 0.5 * BOARD_THICKNESS]),
                          np.array([depth, width, BOARD_THICKNESS])))
        t = BOARD_THICKNESS
        for side in (-1.0, 1.0):
            parts.append((np.array([0.0, side * (0.5 * width - 0.5 * t), 0.5 * height]),
                          np.array([depth, t, height])))
        parts.append((np.array([-0.5 * depth + 0.5 * t, 0.0, 0.5 * height]),
                      np.array([t, width, height])))
        R = self.R_world_shelf
        origin = np.array([*self.center_xy, 0.0])
        return [(origin + R @ c, s, R) for c, s in parts]


@dataclass(frozen=True)
class WorldObject:
    """A movable object.

    Attributes:
        name: Identifier.
        shape: ``"box"`` (size = (x, y, z) [m]) or ``"cylinder"`` (size = (radius, length) [m],
            axis along local z).
        size: Dimensions as above.
        mass: [kg].
        friction: Coulomb coefficient mu between the object and the fingers.
        T_world_object: Pose of the object's centre.
    """

    name: str
    shape: str
    size: tuple[float, ...]
    mass: float
    friction: float
    T_world_object: pin.SE3

    @property
    def half_height(self) -> float:
        """Half its extent along local z [m] (the axis standing upright)."""
        return 0.5 * (self.size[2] if self.shape == "box" else self.size[1])

    def corners(self) -> np.ndarray:
        """(k, 3) points of the object's hull in the world [m]: a box's 8 vertices, a cylinder's
        two caps as 16-gons (circumscribed, so the hull covers the cylinder)."""
        if self.shape == "box":
            half = 0.5 * np.asarray(self.size, dtype=float)
            local = np.array([(a, b, c) for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]) * half
        else:
            r, h = self.size
            a = np.linspace(0.0, 2 * np.pi, 16, endpoint=False)
            ring = np.stack([np.cos(a), np.sin(a)], axis=1) * r / np.cos(np.pi / 16)
            local = np.vstack([np.column_stack([ring, np.full(16, z)]) for z in (-h / 2, h / 2)])
        T = self.T_world_object
        return local @ T.rotation.T + T.translation

    def inertia(self) -> pin.Inertia:
        """Spatial inertia about the object's centre, in the object frame."""
        m = self.mass
        if self.shape == "box":
            x, y, z = self.size
            I = np.diag([y * y + z * z, x * x + z * z, x * x + y * y]) * m / 12.0
        else:
            r, h = self.size
            ixx = m * (3 * r * r + h * h) / 12.0
            I = np.diag([ixx, ixx, 0.5 * m * r * r])
        return pin.Inertia(m, np.zeros(3), I)


@dataclass(frozen=True)
class DropZone:
    """An axis-aligned region objects are placed into.

    Attributes:
        name: Identifier.
        center: Centre of the zone's floor [m] (z = the surface objects rest on).
        size: (x, y) extents of the inside [m]; ``wall_height`` [m] for a bin's walls (0: a
            marked area), ``wall_thickness`` [m] the walls' thickness outside that.
    """

    name: str
    center: tuple[float, float, float]
    size: tuple[float, float]
    wall_height: float = 0.0
    wall_thickness: float = 0.01

    @property
    def rim(self) -> float:
        """Height of the walls' top [m] (the floor's for a marked area)."""
        return self.center[2] + self.wall_height

    def boxes(self) -> list[tuple[str, np.ndarray, np.ndarray]]:
        """Solid parts as (part name, centre_world, size), axis-aligned: the stand under a
        raised zone (floor up to its floor, covering the walls) and the four walls
        (``BIN_WALL_THICKNESS`` thick, outside :attr:`size`, ``wall_height`` above the floor)."""
        cx, cy, cz = (float(v) for v in self.center)
        sx, sy = (float(v) for v in self.size)
        t, h = BIN_WALL_THICKNESS, float(self.wall_height)
        parts = []
        if cz > 0.0:
            parts.append(("stand", np.array([cx, cy, 0.5 * cz]),
                          np.array([sx + 2 * t, sy + 2 * t, cz])))
        if h > 0.0:
            z = cz + 0.5 * h
            for sign, label in ((-1.0, "-x"), (1.0, "+x")):
                parts.append((f"wall {label}", np.array([cx + sign * 0.5 * (sx + t), cy, z]),
                              np.array([t, sy + 2 * t, h])))
            for sign, label in ((-1.0, "-y"), (1.0, "+y")):
                parts.append((f"wall {label}", np.array([cx, cy + sign * 0.5 * (sy + t), z]),
                              np.array([sx, t, h])))
        return parts

    def contains(self, p_world: npt.ArrayLike, tol: float = 1e-9) -> bool:
        """True when the point's xy lies inside the zone (inside its walls)."""
        d = np.abs(np.asarray(p_world, dtype=float)[:2] - np.asarray(self.center[:2]))
        return bool(np.all(d <= 0.5 * np.asarray(self.size) + tol))

    def on_wall(self, p_world: npt.ArrayLike) -> bool:
        """True when the point's xy lies over the walls (outside the inside, within the
        walls' thickness of it); never for a marked area."""
        if self.wall_height <= 0.0:
            return False
        d = np.abs(np.asarray(p_world, dtype=float)[:2] - np.asarray(self.center[:2]))
        half = 0.5 * np.asarray(self.size)
        return bool(np.all(d <= half + self.wall_thickness) and np.any(d > half))

    def holds(self, obj: WorldObject, tol: float = 1e-3) -> bool:
        """True when the object lies in the zone: its footprint (every hull point's xy) inside
        the walls and its bottom between the zone's floor and the rim (tol [m] on each)."""
        pts = obj.corners()
        d = np.abs(pts[:, :2] - np.asarray(self.center[:2]))
        inside = bool(np.all(d <= 0.5 * np.asarray(self.size) + tol))
        bottom = float(np.min(pts[:, 2]))
        return inside and self.center[2] - tol <= bottom <= self.rim + tol


@dataclass
class World:
    """Everything in the warehouse but the robot. Mutable: objects move when carried.

    Attributes:
        size_xy: Extent of the floor [m]; origin_xy: its lower-left corner in the world.
        obstacles: Static :class:`Obstacle` s (racks, pallets, columns).
        shelves, objects, zones: By name.
    """

    size_xy: tuple[float, float]
    origin_xy: tuple[float, float] = (0.0, 0.0)
    obstacles: list[Obstacle] = field(default_factory=list)
    shelves: dict[str, Shelf] = field(default_factory=dict)
    objects: dict[str, WorldObject] = field(default_factory=dict)
    zones: dict[str, DropZone] = field(default_factory=dict)
    _cells: dict | None = field(default=None, init=False, repr=False, compare=False)
    _revision: int = field(default=0, init=False, repr=False, compare=False)
    _moved: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    # ------------------------------------------------------------------ what moved
    @property
    def revision(self) -> int:
        """A counter of :meth:`set_object_pose` calls (see :meth:`moved_since`)."""
        return self._revision

    def moved_since(self, revision: int) -> list[str]:
        """The objects moved after ``revision`` (a past :attr:`revision`): a reader of the
        world (a collision scene) updates only these, whatever the world holds."""
        return [name for name, r in self._moved.items() if r > revision]

    # ------------------------------------------------------------------ object index
    def _cell(self, p_world: np.ndarray) -> tuple[int, int]:
        return (math.floor(p_world[0] / OBJECT_CELL), math.floor(p_world[1] / OBJECT_CELL))

    def _index(self) -> dict:
        """Objects by floor cell (OBJECT_CELL [m] squares), built on first use."""
        if self._cells is None:
            self._cells = {}
            for name, obj in self.objects.items():
                self._cells.setdefault(self._cell(obj.T_world_object.translation),
                                       set()).add(name)
        return self._cells

    def objects_near(self, p_world: np.ndarray, radius: float) -> list[str]:
        """Names of the objects whose centre lies within ``radius`` [m] of the point
        horizontally, nearest first. The cost depends on the objects nearby, not on how many
        the world holds (a hash of floor cells, kept up to date by :meth:`set_object_pose`)."""
        cells = self._index()
        p = np.asarray(p_world, dtype=float)
        (i0, j0), (i1, j1) = self._cell(p - radius), self._cell(p + radius)
        found = []
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                for name in cells.get((i, j), ()):
                    d = float(np.hypot(*(self.objects[name].T_world_object.translation[:2]
                                         - p[:2])))
                    if d <= radius:
                        found.append((d, name))
        return [name for _, name in sorted(found)]

    def surface_below(self, p_world: np.ndarray) -> float:
        """Height [m] of the highest supporting surface at or below the point (floor = 0): shelf
        boards, zone floors, bin walls' rims, obstacles' tops."""
        x, y, z = np.asarray(p_world, dtype=float)
        return max((h for h in self._surfaces_at(x, y) if h <= z + 1e-6), default=0.0)

    def _surfaces_at(self, x: float, y: float):
        """Heights [m] of the surfaces over the point (x, y), the floor's included."""
        yield 0.0
        for shelf in self.shelves.values():
            if shelf.contains_xy((x, y)):
                yield from shelf.boards
        for zone in self.zones.values():
            if zone.contains((x, y)):
                yield zone.center[2]
            elif zone.on_wall((x, y)):
                yield zone.rim
        for obs in self.obstacles:
            if _obstacle_contains(obs, x, y):
                yield obs.height

    def support_below(self, obj: WorldObject) -> float:
        """Height [m] of the highest surface under the object's footprint at or below its
        bottom: where it lands when it falls straight down. A footprint that straddles a bin's
        wall (hull points inside and outside it) lands on the rim, not in the wall."""
        pts = obj.corners()
        bottom = float(np.min(pts[:, 2]))
        centre = obj.T_world_object.translation
        samples = np.vstack([pts[:, :2], centre[:2]])
        best = max(self.surface_below(np.array([x, y, bottom])) for x, y in samples)
        for zone in self.zones.values():
            inside = [zone.contains(p) for p in samples]
            if zone.wall_height > 0.0 and any(inside) and not all(inside) \
                    and best < zone.rim <= bottom + 1e-6:
                best = zone.rim
        return best

    def rested(self, name: str, T_world_seen: pin.SE3, within: float) -> pin.SE3:
        """``T_world_seen`` (a perceived pose of object ``name``) moved vertically onto the
        surface it rests on: an object at rest sits on a board, a zone's floor, a rim or the
        floor, so its height is known from the map, not from the look.

        The surface is the highest one under the object's footprint (:meth:`support_below`) at
        most ``within`` [m] above its seen bottom, and it is used only if it is at most
        ``within`` below it too; otherwise (it rests on something the map does not hold, e.g.
        another object) the pose is returned unchanged.
        """
        obj = self.objects[name]
        raised = pin.SE3(T_world_seen.rotation, T_world_seen.translation + [0.0, 0.0, within])
        probe = replace(obj, T_world_object=raised)
        dz = self.support_below(probe) - (float(np.min(probe.corners()[:, 2])) - within)
        if abs(dz) > within:
            return T_world_seen
        return pin.SE3(T_world_seen.rotation, T_world_seen.translation + [0.0, 0.0, dz])

    def set_object_pose(self, name: str, T_world_object: pin.SE3) -> None:
        """Move object ``name`` to a new pose."""
        if name not in self.objects:
            raise InvalidInputError(f"unknown object {name!r}; objects: {sorted(self.objects)}")
        if self._cells is not None:
            old = self._cell(self.objects[name].T_world_object.translation)
            new = self._cell(T_world_object.translation)
            if old != new:
                self._cells[old].discard(name)
                self._cells.setdefault(new, set()).add(name)
        self.objects[name] = replace(self.objects[name], T_world_object=T_world_object)
        self._revision += 1
        self._moved[name] = self._revision

    def zone_of(self, name: str) -> str | None:
        """The drop zone that holds the object (:meth:`DropZone.holds`: footprint inside the
        walls, bottom between floor and rim), or None. Geometry only: whether the object is
        held or still moving is the caller's to know (``WorldInterface.in_zone``)."""
        obj = self.objects[name]
        for zone in self.zones.values():
            if zone.holds(obj):
                return zone.name
        return None


def _obstacle_contains(obs: Obstacle, x: float, y: float) -> bool:
    """True when (x, y) [m] lies over the obstacle's footprint."""
    dx, dy = x - obs.center_xy[0], y - obs.center_xy[1]
    if obs.shape == "circle":
        return dx * dx + dy * dy <= obs.radius ** 2
    c, s = np.cos(obs.yaw), np.sin(obs.yaw)
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    return abs(lx) <= 0.5 * obs.size_xy[0] and abs(ly) <= 0.5 * obs.size_xy[1]
