"""A* and a drivable base path on a ROS map (``map.yaml`` + PGM, as map_server writes them).

The map is ``scenarios/maps/warehouse_map.yaml``: a 12 m x 8 m warehouse at 0.05 m/cell with
walls, three racks and a pillar, its top-right corner unmapped (unknown cells count as
occupied). The grid is inflated by Fetch's footprint radius plus a 5 cm margin; A* (8-connected,
octile heuristic, no corner cutting) finds a route from the bottom-left to the top aisle;
the route is shortcut by line of sight, its corners rounded with clothoids, and the result is
timed under Fetch's base limits (v, a, omega, alpha, wheel speeds). The script checks every
driven point against the inflated grid, then writes a figure and a Meshcat view of the path.

    python examples/astar_on_ros_map.py             # opens the figure and the view
    WBC_HEADLESS=1 python examples/astar_on_ros_map.py   # only writes them
"""

from __future__ import annotations

import os
import webbrowser
from pathlib import Path

import numpy as np

import wbc
import wbc.viz
from wbc.planning.astar import plan_world
from wbc.planning.base_path import build_path, time_parameterise
from wbc.planning.grid import load_ros_map
from wbc.scenarios import scenarios_dir
from wbc.world import World

OUT = Path(os.environ.get("WBC_EXAMPLES_OUT", "runs/examples")) / "astar_on_ros_map"
MAP = scenarios_dir() / "maps" / "warehouse_map.yaml"
START = (1.0, 1.0, 0.0)  # [m, m, rad] base pose in the map frame
GOAL = (6.0, 7.25, np.pi)  # the top aisle, facing -x
MARGIN = 0.05  # [m] on top of the footprint radius


def main() -> dict:
    robot = wbc.load_robot("fetch")
    grid = load_ros_map(MAP)
    inflated = grid.inflate(robot.base.footprint_radius + MARGIN)
    route = plan_world(inflated, START[:2], GOAL[:2], connectivity=8, heuristic="octile")
    path = build_path(inflated, START, GOAL, route.path_world)
    traj = time_parameterise(path, robot.base.limits)
    xy = traj.path_xy
    free = all(inflated.is_free_world(p) for p in xy)
    print(f"map {grid.nx} x {grid.ny} cells at {grid.resolution:g} m; A*: {route.cost_m:.2f} m, "
          f"{route.nodes_expanded} nodes expanded; drivable path {traj.duration:.1f} s, "
          f"every point free: {free}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x0, y0 = grid.origin_xy
    x1, y1 = grid.origin_xy + grid.size_xy_m
    img = np.where(grid.occupied, 0.15, np.where(inflated.occupied, 0.8, 1.0))
    fig, ax = plt.subplots(figsize=(9, 6.4), layout="constrained")
    ax.imshow(img, cmap="gray", vmin=0, vmax=1, origin="lower", extent=(x0, x1, y0, y1),
              interpolation="nearest")
    ax.plot(route.path_world[:, 0], route.path_world[:, 1], ":", color="tab:blue", lw=1,
            label=f"A* route, {route.cost_m:.2f} m")
    ax.plot(xy[:, 0], xy[:, 1], "-", color="tab:red", lw=2,
            label=f"drivable path, {traj.duration:.1f} s")
    ax.plot(*START[:2], "o", color="tab:green", ms=8, label="start")
    ax.plot(*GOAL[:2], "*", color="tab:purple", ms=12, label="goal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("A* on a ROS map (grey: inflation margin)")
    ax.legend(loc="lower right", fontsize=8)
    OUT.mkdir(parents=True, exist_ok=True)
    png = OUT / "path.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)

    q = robot.with_base_pose(robot.pose("tuck"), *START)
    world = World(size_xy=tuple(grid.size_xy_m), origin_xy=tuple(grid.origin_xy))
    page = wbc.viz.show(robot, q, world=world, base_path=xy, camera="top",
                        path=OUT / "view.html", grid=grid, inflated_grid=inflated)
    if not wbc.viz.display.headless():
        webbrowser.open(png.resolve().as_uri())
    print(f"figure: {png}\nview: {page}")
    return {"free": free, "cost_m": route.cost_m, "duration_s": traj.duration, "figure": png,
            "view": page}


if __name__ == "__main__":
    main()
