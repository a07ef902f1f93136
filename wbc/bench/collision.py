"""``wbc bench collision``: collision queries of the full robot against the demo world, and what
the checks cost a run of the demo.

Queries (``--n`` seeded random configurations of every joint within its limits, the base
facing shelf_a of the demo world 0.35-0.65 m from its front, where the arm reaches among the
boards; one :class:`~wbc.configuration.Configuration` per query, FK done beforehand as in the
task; the checker's scene holds the whole demo world, ``scene_margin=inf``: all pairs, not
only those of the local scene a run uses):

* ``distance world``: :meth:`CollisionChecker.clearance` over the robot-world pairs (every
  robot shape against every world part; the broad phase bounds every pair, the narrow phase
  measures the pairs whose bound beats the best: the exact closest pair);
* ``distance self``: the same over the self pairs;
* ``distance all``: world + gripper-object + self;
* ``check world`` / ``check all``: :meth:`CollisionChecker.is_clear` with a 1 cm margin (the
  narrow phase on the pairs whose bound is below the margin, to the first one within it).

Each is timed apart on the collision-free and on the colliding configurations (a penetrating
pair costs coal's EPA on top of GJK), per query: the median wall time, the median CPU time of
the thread (what the query costs when the shared machine deschedules the process) and the mean
wall time.

Demo cost (``--demo``): the demo run with every CollisionChecker method timed (the task's IK
validity tests, motion checks and the planner's state tests: ``task_checks_s``) and the report's
clearance over every logged frame (:func:`wbc.metrics.clearance`: ``clearance_metric_s``), against
the run's wall time; then the demo again without any check (no checker in the task, no
clearance metric: ``run_wall_no_checks_s``), whose difference is what the checks add. OMPL's own
search time between its state tests is not in the first figure (the run's events give each
plan's time).
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from wbc.bench.common import machine_info, write_json
from wbc.collision import CollisionChecker
from wbc.configuration import Configuration
from wbc.robot import load_robot
from wbc.scenarios import __file__ as _scenarios_init

DEMO = Path(_scenarios_init).parent / "warehouse_pick.yaml"
QUERIES = {
    "distance world": lambda ch, c: ch.clearance(c, ("world", "grip")),
    "distance self": lambda ch, c: ch.clearance(c, ("self",)),
    "distance all": lambda ch, c: ch.clearance(c),
    "check world": lambda ch, c: ch.is_clear(c, 0.01, ("world", "grip")),
    "check all": lambda ch, c: ch.is_clear(c, 0.01),
}


def _configurations(robot, world, n: int, seed: int) -> list[Configuration]:
    shelf = world.shelves["shelf_a"]
    normal = np.array([np.cos(shelf.yaw), np.sin(shelf.yaw)])
    front = np.asarray(shelf.center_xy) + 0.5 * shelf.size[0] * normal
    rng = np.random.default_rng(seed)
    confs = []
    for _ in range(n):
        q = robot.random_configuration(rng)
        xy = front + normal * rng.uniform(0.35, 0.65) \
            + np.array([-normal[1], normal[0]]) * rng.uniform(-0.3, 0.3)
        confs.append(Configuration(robot, robot.with_base_pose(q, xy[0], xy[1],
                                                               shelf.yaw + np.pi)))
    return confs


def bench_queries(n: int = 2000, seed: int = 0) -> dict:
    """Time each query of the module docstring over n configurations: mean [us], queries/s."""
    from wbc.scenario import load

    robot = load_robot("fetch")
    world = load(DEMO).world()
    checker = CollisionChecker(robot, world, scene_margin=np.inf)  # every pair in the scene
    confs = _configurations(robot, world, n, seed)
    clear = [c for c in confs if checker.is_clear(c, 0.0)]
    out: dict[str, Any] = {"pairs": checker.n_pairs, "queries": {}}
    hit = [c for c in confs if not checker.is_clear(c, 0.0)]
    out["colliding_fraction"] = len(hit) / n
    for subset, group in (("clear", clear), ("colliding", hit)):
        if not group:
            continue
        for name, query in QUERIES.items():
            query(checker, group[0])  # warm up (and the compiled bounds)
            wall, cpu = np.empty(len(group)), np.empty(len(group))
            for k, conf in enumerate(group):
                t0, c0 = time.perf_counter(), time.thread_time()
                query(checker, conf)
                wall[k], cpu[k] = time.perf_counter() - t0, time.thread_time() - c0
            out["queries"][f"{name} ({subset})"] = {
                "median_us": float(np.median(wall)) * 1e6,
                "median_cpu_us": float(np.median(cpu)) * 1e6,
                "mean_us": float(wall.mean()) * 1e6, "per_second": 1.0 / float(wall.mean()),
                "n": len(group)}
    return out


def bench_demo(repeat: int = 1) -> dict:
    """The demo with the checker's methods and the report's clearance metric timed apart, and
    without any check; ``repeat`` runs of each, alternating (the shared machine's load varies):
    the fastest of each."""
    from wbc import metrics, scenario
    from wbc.collision import checker as checker_module
    from wbc.runner import run

    spent = {"checks": 0.0, "metric": 0.0, "calls": 0, "depth": 0}

    def timed(fn, key):
        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            if spent["depth"]:  # inside a timed call (or inside the metric): counted there
                return fn(*args, **kwargs)
            spent["depth"] = 1
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                spent[key] += time.perf_counter() - t0
                spent["calls"] += key == "checks"
                spent["depth"] = 0
        return wrapper

    cls = checker_module.CollisionChecker
    names = ("__init__", "clearance", "clearances", "colliding", "is_clear", "link_clearances",
             "sync", "attach", "detach")
    originals = {name: getattr(cls, name) for name in names}
    original_metric = metrics.clearance
    s = scenario.load(DEMO)
    walls, walls_without, costs = [], [], []
    for _ in range(max(1, repeat)):
        spent.update(checks=0.0, metric=0.0, calls=0, depth=0)
        for name, fn in originals.items():
            setattr(cls, name, timed(fn, "checks"))
        metrics.clearance = timed(original_metric, "metric")
        try:
            t0 = time.perf_counter()
            result = run(s)
            walls.append(time.perf_counter() - t0)
        finally:
            for name, fn in originals.items():
                setattr(cls, name, fn)
            metrics.clearance = original_metric
        costs.append(dict(spent))
        wall_without, sim_without = _run_without_checks(s)
        walls_without.append(wall_without)
    spent = min(costs, key=lambda c: c["checks"] + c["metric"])
    wall, wall_without = min(walls), min(walls_without)
    frames = result.log
    planned = [text for _, text in result.context.events if "collides" in text]
    return {"success": result.report.success, "run_wall_s": wall,
            "run_wall_no_checks_s": wall_without, "repeat": max(1, repeat),
            "sim_time_s": float(frames.t[-1]), "sim_time_no_checks_s": sim_without,
            "task_checks_s": spent["checks"], "checker_calls": spent["calls"],
            "clearance_metric_s": spent["metric"], "frames": len(frames),
            "min_clearance_m": result.report.metrics.get("min_clearance_m", {}),
            "planned_around": planned}


class _NoTrace:
    def to_json(self) -> dict:
        return {}


def _run_without_checks(s) -> tuple[float, float]:
    """(wall time [s], simulated time [s]) of the scenario run with no collision checker and
    no clearance metric."""
    from unittest import mock

    from wbc import metrics, runner

    with (mock.patch.object(runner, "CollisionChecker", lambda robot, world: None),
          mock.patch.object(metrics, "clearance", lambda robot, world, log: _NoTrace())):
        t0 = time.perf_counter()
        result = runner.run(s)
        return time.perf_counter() - t0, float(result.log.t[-1])


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the table, optionally write JSON. Exit 0."""
    parser = argparse.ArgumentParser(prog="wbc bench collision",
                                     description="Collision queries of the full Fetch against "
                                                 "the demo world, and their cost in the demo.")
    parser.add_argument("--n", type=int, default=2000, help="configurations (default 2000)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the configurations")
    parser.add_argument("--demo", action="store_true",
                        help="also run the demo with the checks timed (about a minute)")
    parser.add_argument("--repeat", type=int, default=1,
                        help="--demo: runs with and without the checks, alternating (default 1)")
    parser.add_argument("--json", type=Path, default=None, help="write the results to this file")
    args = parser.parse_args(argv)
    if args.n < 1:
        print("error: --n must be >= 1", file=sys.stderr)
        return 2
    data = {"machine": machine_info(("numpy", "pinocchio", "coal", "ompl")), "n": args.n,
            "seed": args.seed}
    data.update(bench_queries(args.n, args.seed))
    print(f"full Fetch vs the demo world: pairs {data['pairs']}, "
          f"{100 * data['colliding_fraction']:.0f} % of the {args.n} configurations collide")
    print(f"{'query (configurations)':30s} {'median [us]':>11s} {'cpu [us]':>9s} "
          f"{'mean [us]':>10s} {'per second':>11s}")
    for name, q in data["queries"].items():
        print(f"{name:30s} {q['median_us']:11.1f} {q['median_cpu_us']:9.1f} {q['mean_us']:10.1f} "
              f"{q['per_second']:11.0f}")
    if args.demo:
        demo = bench_demo(args.repeat)
        data["demo"] = demo
        print(f"demo: {'success' if demo['success'] else 'FAILED'}, run {demo['run_wall_s']:.1f} s "
              f"wall; the task's checks {demo['task_checks_s']:.2f} s ({demo['checker_calls']} "
              f"calls), the report's clearance metric {demo['clearance_metric_s']:.2f} s over "
              f"{demo['frames']} frames ({demo['sim_time_s']:.1f} s simulated); without any "
              f"check the run takes {demo['run_wall_no_checks_s']:.1f} s "
              f"({demo['sim_time_no_checks_s']:.1f} s simulated); fastest of {demo['repeat']}")
    if args.json is not None:
        write_json(args.json, data)
    return 0
