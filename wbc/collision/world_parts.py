"""The world's solid parts as coal shapes, each with a name a failure message can quote.

Every part is a primitive in the world frame (REP-103, z up, the floor at z = 0):

* a shelf's boards (``"shelf_a board@0.75"``: the board whose top is at 0.75 m), its two side
  panels (``"shelf_a side +y"``, ``"shelf_a side -y"``, in the shelf's local axes) and its back
  (``"shelf_a back"``), from :meth:`wbc.world.Shelf.boxes`;
* a drop zone's stand and walls (``"bin_1 stand"``, ``"bin_1 wall +x"``...), from
  :meth:`wbc.world.DropZone.boxes`;
* an obstacle's footprint extruded to its height (``"obstacle 2 (circle)"``);
* every object (its name), a box or a cylinder about its local z.

The floor is not a part: nothing of the robot but its wheels reaches it, and objects rest on
boards and bins.
"""

from __future__ import annotations

from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from wbc.world import Obstacle, World, WorldObject

__all__ = ["WorldPart", "object_shape", "world_parts"]


@dataclass(frozen=True)
class WorldPart:
    """One solid of the world.

    Attributes:
        name: What a message calls it (``"shelf_a board@1.15"``).
        shape: The coal geometry, in the part's frame.
        T_world_part: The part frame's pose in the world.
        movable: True for an object (it moves when carried), False for the fixed structure.
    """

    name: str
    shape: coal.CollisionGeometry
    T_world_part: pin.SE3
    movable: bool = False


def object_shape(obj: WorldObject) -> coal.CollisionGeometry:
    """The coal shape of an object about its centre (a cylinder's axis along local z)."""
    if obj.shape == "box":
        return coal.Box(*(float(s) for s in obj.size))
    radius, length = (float(s) for s in obj.size)
    return coal.Cylinder(radius, length)


def _obstacle_part(k: int, obstacle: Obstacle) -> WorldPart:
    cx, cy = (float(v) for v in obstacle.center_xy)
    h = float(obstacle.height)
    if obstacle.shape == "circle":
        shape: coal.CollisionGeometry = coal.Cylinder(float(obstacle.radius), h)
    else:
        shape = coal.Box(float(obstacle.size_xy[0]), float(obstacle.size_xy[1]), h)
    R = pin.utils.rpyToMatrix(0.0, 0.0, float(obstacle.yaw))
    return WorldPart(f"obstacle {k} ({obstacle.shape})", shape,
                     pin.SE3(R, np.array([cx, cy, 0.5 * h])))


def world_parts(world: World, objects: bool = True) -> list[WorldPart]:
    """Every solid part of the world (see the module docstring), objects last.

    Args:
        world: The world.
        objects: Include the objects (at their current poses).
    """
    parts: list[WorldPart] = []
    for shelf in world.shelves.values():
        boxes = shelf.boxes()
        names = [f"{shelf.name} board@{h:.2f}" for h in shelf.boards]
        names += [f"{shelf.name} side -y", f"{shelf.name} side +y", f"{shelf.name} back"]
        for name, (centre, size, R) in zip(names, boxes, strict=True):
            parts.append(WorldPart(name, coal.Box(*(float(s) for s in size)),
                                   pin.SE3(np.array(R), np.array(centre, dtype=float))))
    for zone in world.zones.values():
        for label, centre, size in zone.boxes():
            parts.append(WorldPart(f"{zone.name} {label}", coal.Box(*(float(s) for s in size)),
                                   pin.SE3(np.eye(3), centre)))
    for k, obstacle in enumerate(world.obstacles):
        parts.append(_obstacle_part(k, obstacle))
    if objects:
        for obj in world.objects.values():
            parts.append(WorldPart(obj.name, object_shape(obj), obj.T_world_object, movable=True))
    return parts
