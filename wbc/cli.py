"""The ``wbc`` command.

    wbc run SCENARIO [--out DIR] [--seed N] [--viz]   simulate a scenario, write a run directory
    wbc validate SCENARIO                            check a scenario file, exit 0 or 2
    wbc view RUN_DIR                                 open a run's playback.html
    wbc plan SCENARIO [--compare]                    plan the base route, compare A* heuristics
    wbc dh ROBOT [--json]                            DH table of the robot's arm
    wbc robots                                       list the robots wbc ships
    wbc bench ik|astar|sim [...]                     benchmarks: tables and JSON

Exit codes: 0 success, 1 the task failed, 2 invalid input.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from wbc.errors import InvalidInputError

EXIT_OK, EXIT_TASK_FAILED, EXIT_INVALID = 0, 1, 2


def _run(args: argparse.Namespace) -> int:
    from wbc.runner import run_cli

    return run_cli(args.scenario, out=args.out, seed=args.seed, viz=args.viz,
                   realtime_factor=args.realtime_factor, progress=not args.quiet)


def _validate(args: argparse.Namespace) -> int:
    from wbc import scenario

    s = scenario.load(args.scenario)
    steps = ", ".join(step.kind for step in s.task)
    print(f"{args.scenario}: valid ({s.robot.name}, {len(s.objects)} objects, task: {steps})")
    return EXIT_OK


def _view(args: argparse.Namespace) -> int:
    from wbc.viz.playback import main as view_main

    return view_main([args.run_dir])


def _plan(args: argparse.Namespace) -> int:
    from wbc.plan_cli import main as plan_main

    return plan_main(args)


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
    return EXIT_OK


def _bench(args: argparse.Namespace) -> int:
    import importlib

    module = importlib.import_module(f"wbc.bench.{args.what}")
    return module.main(args.rest)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="wbc", description="Whole-body control of differential-drive mobile manipulators.",
        epilog="Exit codes: 0 success, 1 task failed, 2 invalid input.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser("run", help="simulate a scenario and write a run directory")
    p.add_argument("scenario", help="scenario YAML, e.g. scenarios/warehouse_pick.yaml")
    p.add_argument("--out", default=None, help="run directory (default runs/<scenario name>)")
    p.add_argument("--seed", type=int, default=None, help="override sim.seed")
    p.add_argument("--viz", action="store_true",
                   help="stream to a local Meshcat server (127.0.0.1) in real time")
    p.add_argument("--realtime-factor", type=float, default=1.0,
                   help="with --viz: simulated seconds per wall-clock second")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)

    p = sub.add_parser("validate", help="check a scenario file (exit 0 or 2)")
    p.add_argument("scenario")
    p.set_defaults(func=_validate)

    p = sub.add_parser("view", help="open a run's playback in the browser")
    p.add_argument("run_dir")
    p.set_defaults(func=_view)

    p = sub.add_parser("plan", help="plan the base route of a scenario with A*")
    p.add_argument("scenario")
    p.add_argument("--compare", action="store_true",
                   help="4- vs 8-connected x heuristics: nodes expanded and cost, and a figure")
    p.add_argument("--out", default=None, help="folder for the figure (default runs/plan)")
    p.set_defaults(func=_plan)

    p = sub.add_parser("dh", help="DH table of a robot's arm chain")
    p.add_argument("robot", help="robot name or robot.yaml")
    p.add_argument("--base", default=None)
    p.add_argument("--tip", default=None)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_dh)

    p = sub.add_parser("robots", help="list the robots wbc ships")
    p.set_defaults(func=_robots)

    p = sub.add_parser("bench", help="benchmarks (see `wbc bench ik --help`)")
    p.add_argument("what", choices=["ik", "astar", "sim"])
    p.add_argument("rest", nargs=argparse.REMAINDER, help="options of that benchmark")
    p.set_defaults(func=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Callable[[argparse.Namespace], int] = args.func
    try:
        return handler(args)
    except InvalidInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID


if __name__ == "__main__":
    sys.exit(main())
