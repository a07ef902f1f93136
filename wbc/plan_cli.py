"""``wbc plan SCENARIO [--compare]``: the base route of a scenario, and the heuristic study.

The query is the robot's start to the first ``go_to`` pose of the task. The grid is the
scenario's world, inflated by the base's footprint radius plus the planner's margin.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from wbc import scenario as scenario_mod
from wbc.planning.astar import compare_heuristics, plan_world, plot_comparison
from wbc.planning.world_grid import grid_from_world
from wbc.robot import load_robot


def main(args: argparse.Namespace) -> int:
    s = scenario_mod.load(args.scenario)
    robot = load_robot(s.robot.name)
    world = s.world()
    grid = grid_from_world(world, s.map.resolution, s.map.file)
    inflated = grid.inflate(robot.base.footprint_radius + s.planner.inflation)
    start = np.array(s.robot.start[:2])
    goals = [step.args["pose"] for step in s.task if step.kind == "go_to"]
    if not goals:
        raise scenario_mod.ScenarioError(str(args.scenario), "task",
                                         "wbc plan needs a go_to step to plan to")
    goal = np.array(goals[0][:2])
    out = Path(args.out or Path("runs") / "plan" / s.name)
    out.mkdir(parents=True, exist_ok=True)
    if not args.compare:
        r = plan_world(inflated, start, goal, connectivity=s.planner.connectivity,
                       heuristic=s.planner.heuristic, corner_cutting=s.planner.corner_cutting)
        print(f"{s.name}: {s.planner.connectivity}-connected {s.planner.heuristic}: "
              f"cost {r.cost_m:.3f} m, {r.nodes_expanded} nodes expanded, "
              f"{1e3 * r.time_s:.2f} ms")
        return 0
    rows = compare_heuristics(inflated, inflated.world_to_cell(start),
                              inflated.world_to_cell(goal))
    print(f"{s.name}: grid {inflated.nx} x {inflated.ny} cells at {inflated.resolution:g} m, "
          f"inflated by {robot.base.footprint_radius + s.planner.inflation:.2f} m")
    print(f"{'moves':>6} {'heuristic':>10} {'admissible':>10} {'nodes':>8} {'cost [m]':>10} "
          f"{'time [ms]':>10}")
    for row in rows:
        print(f"{row.connectivity:>6} {row.heuristic:>10} {str(row.admissible):>10} "
              f"{row.nodes_expanded:>8} {row.cost_m:>10.3f} {1e3 * row.time_s:>10.2f}")
    png = out / "astar_comparison.png"
    plot_comparison(inflated, rows, png)
    (out / "astar_comparison.json").write_text(json.dumps(
        [{"connectivity": r.connectivity, "heuristic": r.heuristic, "admissible": r.admissible,
          "nodes_expanded": r.nodes_expanded, "cost_m": r.cost_m} for r in rows], indent=2))
    print(f"figure: {png}")
    return 0
