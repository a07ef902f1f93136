"""``wbc plan SCENARIO [--compare]``: every base leg of a scenario's task, planned with A*.

The legs are the task's own: each ``plan_base`` state of the pick-and-place state machine
(:func:`wbc.task.pick_place.build_task`) asks its goal function for the base goal (a ``go_to``
pose, the standoff in front of a shelf for a ``pick``, the free side of a zone for a ``place``),
each leg starting where the previous one ended (the robot's start for the first). Every leg is
searched on the scenario's grid inflated by the base's footprint radius plus the planner's
margin, then turned into a drivable, time-parameterised path (:mod:`wbc.planning.base_path`).

Timings: A* is compiled by numba on its first call in a process, so one untimed query on the
same grid runs first; the times shown are of the search itself.

Outputs (``--out``, default ``runs/plan/<scenario>``): ``base_legs.png`` (the map, the inflation
margin, each leg's A* route and drivable path) and ``base_legs.json``; with ``--compare`` also
``astar_comparison_<leg>.png/.json`` (4- vs 8-connected x heuristics, nodes expanded and cost).
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from wbc.cli.scenarios import load
from wbc.errors import InvalidInputError
from wbc.planning.astar import PlanResult, compare_heuristics, plan_world, plot_comparison
from wbc.planning.base_path import BaseTrajectory, plan_base_trajectory
from wbc.planning.grid import OccupancyGrid
from wbc.planning.world_grid import grid_from_world
from wbc.robot import Robot, load_robot
from wbc.scenario import Scenario
from wbc.state import State

if TYPE_CHECKING:
    from wbc.task.context import TaskContext

GoalFn = Callable[["TaskContext"], np.ndarray]  # a plan_base state's goal (x, y, yaw)


@dataclass(frozen=True)
class Leg:
    """One planned base leg.

    Attributes:
        name: The task state that plans it, e.g. ``"pick/plan_base"``.
        start, goal: Base poses (x [m], y [m], yaw [rad]) in the world frame.
        result: The A* answer (timed after the warm-up).
        trajectory: The drivable, timed path along it.
    """

    name: str
    start: np.ndarray
    goal: np.ndarray
    result: PlanResult
    trajectory: BaseTrajectory


def leg_goals(s: Scenario, robot: Robot,
              grid: OccupancyGrid) -> tuple[list[tuple[str, GoalFn]], TaskContext]:
    """(state name, goal function) of every ``plan_base`` state of the task, in order, and
    the planning-only task context the goal functions read (no simulator, no controllers)."""
    from wbc.collision import CollisionChecker
    from wbc.configuration import Configuration
    from wbc.references import BaseReference, JointReference
    from wbc.task.context import StaticWorld, TaskContext
    from wbc.task.pick_place import PlanBase, build_task

    q = robot.with_base_pose(robot.pose(s.robot.pose), *s.robot.start)
    ctx_world = s.world()  # the base placements check collisions as the run's do
    ctx = TaskContext(robot=robot, scenario=s, env=StaticWorld(ctx_world), grid=grid,
                      arm_joints=(), arm_ref=JointReference((), np.zeros(0)),
                      base_ref=BaseReference(np.array(s.robot.start, dtype=float)), gripper=None,
                      rng=np.random.default_rng(s.sim.seed), conf=Configuration(robot, q),
                      state=State(0.0, q, np.zeros(robot.nv)),
                      collision=CollisionChecker(robot, ctx_world))
    fsm = build_task(ctx)
    return [(name, state.goal_fn) for name, state in fsm.states.items()
            if isinstance(state, PlanBase)], ctx


def plan_legs(s: Scenario) -> tuple[list[Leg], OccupancyGrid, OccupancyGrid]:
    """Plan every base leg of a scenario (see the module docstring).

    Returns:
        (legs, grid, inflated grid).

    Raises:
        InvalidInputError: The task has no base leg, or a leg cannot be planned (says which).
    """
    robot = load_robot(s.robot.name)
    grid = grid_from_world(s.world(), s.map.resolution, s.map.file)
    goals, ctx = leg_goals(s, robot, grid)
    if not goals:
        raise InvalidInputError(f"{s.path}: task: no step moves the base (pick, place or go_to "
                                f"steps have base legs); nothing to plan")
    inflated = ctx.grid_inflated()
    planner = s.planner
    options = {"connectivity": planner.connectivity, "heuristic": planner.heuristic,
               "corner_cutting": planner.corner_cutting}
    start = np.array(s.robot.start, dtype=float)
    q_rest = robot.pose(s.robot.pose)
    legs = []
    base = robot.mobile_base()
    for name, goal_fn in goals:
        ctx.observe(State(0.0, robot.with_base_pose(q_rest, *start), np.zeros(robot.nv)))
        try:
            goal = np.asarray(goal_fn(ctx), dtype=float)
            plan_world(inflated, start[:2], goal[:2], **options)  # warm-up: numba compiles
            result = plan_world(inflated, start[:2], goal[:2], **options)
        except ValueError as exc:
            raise InvalidInputError(f"{s.path}: {name}: {exc}") from exc
        legs.append(Leg(name, start.copy(), goal, result,
                        plan_base_trajectory(inflated, start, goal, result.path_world,
                                             base.limits, axle_offset=base.axle_offset)))
        start = goal
    return legs, grid, inflated


def plot_legs(grid, inflated, legs: list[Leg], path_png: Path, title: str) -> None:
    """The map (obstacles dark, the inflation margin tinted), each leg's A* route (thin) and
    drivable path (thick) with its start and goal poses; saved as PNG. World axes [m]."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x0, y0 = grid.origin_xy
    x1, y1 = grid.origin_xy + grid.size_xy_m
    img = np.where(grid.occupied, 0.2, np.where(inflated.occupied, 0.8, 1.0))
    fig, ax = plt.subplots(figsize=(8.0, 8.0 * (y1 - y0) / (x1 - x0) + 0.8),
                           layout="constrained")
    ax.imshow(img, cmap="gray", vmin=0.0, vmax=1.0, origin="lower", extent=(x0, x1, y0, y1),
              interpolation="nearest")
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, leg in enumerate(legs):
        c = colours[k % len(colours)]
        r = leg.result
        ax.plot(r.path_world[:, 0], r.path_world[:, 1], ":", color=c, lw=1.0)
        xy = leg.trajectory.path_xy
        ax.plot(xy[:, 0], xy[:, 1], "-", color=c, lw=2.2,
                label=f"{leg.name}: {r.cost_m:.2f} m, {leg.trajectory.duration:.1f} s")
        for pose, marker in ((leg.start, "o"), (leg.goal, "*")):
            ax.plot(pose[0], pose[1], marker, color=c, ms=8)
            ax.arrow(pose[0], pose[1], 0.4 * np.cos(pose[2]), 0.4 * np.sin(pose[2]),
                     color=c, width=0.03, length_includes_head=True)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    fig.savefig(path_png, dpi=110)
    plt.close(fig)


def _leg_json(leg: Leg) -> dict:
    r = leg.result
    return {"leg": leg.name, "start": [round(float(v), 4) for v in leg.start],
            "goal": [round(float(v), 4) for v in leg.goal], "cost_m": r.cost_m,
            "nodes_expanded": r.nodes_expanded, "time_ms": 1e3 * r.time_s,
            "path_duration_s": leg.trajectory.duration}


def _compare(leg: Leg, inflated, out: Path) -> Path:
    start, goal = inflated.world_to_cell(leg.start[:2]), inflated.world_to_cell(leg.goal[:2])
    rows = compare_heuristics(inflated, start, goal)
    print(f"  {'moves':>6} {'heuristic':>10} {'admissible':>10} {'nodes':>8} {'cost [m]':>10} "
          f"{'time [ms]':>10}")
    for row in rows:
        print(f"  {row.connectivity:>6} {row.heuristic:>10} {str(row.admissible):>10} "
              f"{row.nodes_expanded:>8} {row.cost_m:>10.3f} {1e3 * row.time_s:>10.2f}")
    stem = "astar_comparison_" + leg.name.split("/")[0]
    png = out / f"{stem}.png"
    plot_comparison(inflated, rows, png)
    (out / f"{stem}.json").write_text(json.dumps(
        [{"connectivity": r.connectivity, "heuristic": r.heuristic, "admissible": r.admissible,
          "nodes_expanded": r.nodes_expanded, "cost_m": r.cost_m, "time_ms": 1e3 * r.time_s}
         for r in rows], indent=2))
    return png


def main(args: argparse.Namespace) -> int:
    """``wbc plan``: print each base leg's A* cost, nodes and time, write base_legs.png/.json
    (and, with --compare, one comparison figure per leg); returns the exit code 0."""
    s = load(args.scenario)
    legs, grid, inflated = plan_legs(s)
    out = Path(args.out or Path("runs") / "plan" / s.name)
    out.mkdir(parents=True, exist_ok=True)
    margin = s.planner.inflation + load_robot(s.robot.name).mobile_base().footprint_radius
    print(f"{s.name}: grid {inflated.nx} x {inflated.ny} cells at {inflated.resolution:g} m, "
          f"inflated by {margin:.2f} m; {s.planner.connectivity}-connected "
          f"{s.planner.heuristic}")
    for leg in legs:
        r = leg.result
        print(f"{leg.name}: ({leg.start[0]:.2f}, {leg.start[1]:.2f}) -> ({leg.goal[0]:.2f}, "
              f"{leg.goal[1]:.2f}): cost {r.cost_m:.3f} m, {r.nodes_expanded} nodes expanded, "
              f"{1e3 * r.time_s:.2f} ms; drivable path {leg.trajectory.duration:.1f} s")
        if args.compare:
            print(f"  figure: {_compare(leg, inflated, out)}")
    png = out / "base_legs.png"
    plot_legs(grid, inflated, legs, png, f"{s.name}: base legs (A* dotted, drivable solid)")
    (out / "base_legs.json").write_text(json.dumps([_leg_json(leg) for leg in legs], indent=2))
    print(f"figure: {png}")
    return 0


def add_parsers(sub) -> None:
    """Add the ``plan`` subcommand to the CLI's subparsers ``sub``."""
    p = sub.add_parser("plan", help="plan a scenario's base legs with A* and draw them",
                       description="Plan every base leg of a scenario's task (go_to, pick, "
                                   "place) with A* and a drivable path; print costs and "
                                   "timings, write a figure.")
    p.add_argument("scenario", help="scenario YAML file or shipped scenario name")
    p.add_argument("--compare", action="store_true",
                   help="per leg: 4- vs 8-connected x heuristics (nodes expanded, cost, time) "
                        "and a figure")
    p.add_argument("--out", default=None,
                   help="folder for the figures and JSON (default runs/plan/<scenario>)")
    p.set_defaults(func=main)
