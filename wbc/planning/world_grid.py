"""The occupancy grid of a world: static obstacles, shelves' and bins' footprints.

Everything standing on the floor that the base must not drive into becomes occupied cells: the
scenario's rectangles and circles, each shelf's footprint, each drop zone's bin (or stand). The
grid is then inflated by the base's footprint radius plus a margin, so planning a point through
the inflated grid plans the whole round base through the real one.
"""

from __future__ import annotations

from pathlib import Path

from wbc.planning.grid import OccupancyGrid, load_ros_map
from wbc.world import World


def grid_from_world(world: World, resolution: float, map_file: Path | None = None
                    ) -> OccupancyGrid:
    """Occupancy grid of the world's floor (not inflated).

    Args:
        world: Obstacles, shelves and zones in the world frame.
        resolution: Cell size [m] (ignored when ``map_file`` is given).
        map_file: A ROS map.yaml to start from instead of an empty floor.
    """
    if map_file is not None:
        grid = load_ros_map(map_file)
    else:
        grid = OccupancyGrid.empty(world.size_xy, resolution, world.origin_xy)
    for obs in world.obstacles:
        if obs.shape == "rectangle":
            grid = grid.with_rectangle(obs.center_xy, obs.size_xy, obs.yaw)
        else:
            grid = grid.with_circle(obs.center_xy, obs.radius)
    for shelf in world.shelves.values():
        grid = grid.with_rectangle(shelf.center_xy, shelf.size[:2], shelf.yaw)
    for zone in world.zones.values():
        grid = grid.with_rectangle(zone.center[:2], zone.size, 0.0)
    return grid
