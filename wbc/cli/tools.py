"""``wbc dh``, ``wbc robots``, ``wbc collision-pairs``, ``wbc bench``: DH table, shipped robots,
the self-collision pairs to allow, benchmarks."""

from __future__ import annotations

import argparse
import importlib


def _dh(args: argparse.Namespace) -> int:
    from wbc.dh import main as dh_main

    argv = [args.robot] + (["--json"] if args.json else [])
    argv += (["--base", args.base] if args.base else []) + (["--tip", args.tip] if args.tip else [])
    return dh_main(argv)


def _robots(args: argparse.Namespace) -> int:
    from wbc.robot import available_robots, load_robot

    for name in available_robots():
        r = load_robot(name)
        groups = ", ".join(f"{g} ({len(jg.joints)})" for g, jg in r.groups.items())
        print(f"{name:8s} nq={r.nq:2d} nv={r.nv:2d}  ee={r.end_effector}  groups: {groups}")
    return 0


def _collision_pairs(args: argparse.Namespace) -> int:
    from wbc.collision.allowed_pairs import generate_allowed_pairs, yaml_block
    from wbc.robot import load_robot

    robot = load_robot(args.robot)
    pairs = generate_allowed_pairs(robot, samples=args.samples, seed=args.seed)
    print(yaml_block(robot, pairs, args.samples, args.seed), end="")
    return 0


def _bench(args: argparse.Namespace) -> int:
    module = importlib.import_module(f"wbc.bench.{args.what}")
    return module.main(args.rest)


def add_parsers(sub) -> None:
    """Add the ``dh``, ``robots`` and ``bench`` subcommands to the CLI's subparsers ``sub``."""
    p = sub.add_parser("dh", help="DH table of a robot's arm chain",
                       description="Modified (Craig) DH table of a robot's arm, derived from its "
                                   "model.")
    p.add_argument("robot", help="robot name (see `wbc robots`), robot.yaml or URDF path")
    p.add_argument("--base", default=None,
                   help="base frame of the chain (default: the robot's arm_base)")
    p.add_argument("--tip", default=None,
                   help="tip frame of the chain (default: the robot's end_effector)")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    p.set_defaults(func=_dh)

    p = sub.add_parser("robots", help="list the robots wbc ships",
                       description="The robots wbc ships: joints, end effector, joint groups.")
    p.set_defaults(func=_robots)

    p = sub.add_parser("collision-pairs", help="the self-collision pairs to allow (robot.yaml)",
                       description="Adjacent link pairs and pairs apart in every sampled "
                                   "configuration, as robot.yaml's collision: block (review it).")
    p.add_argument("robot", help="robot name (see `wbc robots`) or robot.yaml path")
    p.add_argument("--samples", type=int, default=10000,
                   help="random configurations a pair must be apart in (default 10000)")
    p.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    p.set_defaults(func=_collision_pairs)

    p = sub.add_parser("bench", help="benchmarks (see `wbc bench ik --help`)",
                       description="Benchmarks: a table on stdout, JSON with --json.")
    p.add_argument("what", choices=["ik", "astar", "sim", "collision", "wbc", "storage"],
                   help="ik: IK solvers vs TRAC-IK; astar: A* vs libtcod on MovingAI maps; "
                        "sim: tracking errors and simulation speed; collision: distance "
                        "queries and the demo's collision checks; wbc: whole-body controllers "
                        "vs PlaCo and the Robotics Toolbox on the drive-and-reach path; "
                        "storage: the demo with 10,000 stored boxes against the demo")
    p.add_argument("rest", nargs=argparse.REMAINDER,
                   help="options of that benchmark (`wbc bench WHAT --help`)")
    p.set_defaults(func=_bench)
