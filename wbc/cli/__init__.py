"""The ``wbc`` command (also ``python -m wbc``).

    wbc run SCENARIO [--out DIR] [--force] [--seed N] [--viz]   simulate a scenario
    wbc sweep SCENARIO --n N [--vary PATH=DIST] [--workers K] [--backend local|ray] [--resume]
                                                 many seeded runs: success rate, failure reasons
    wbc validate SCENARIO                        check a scenario file, exit 0 or 2
    wbc scenarios                                list the shipped scenarios
    wbc view RUN_DIR [--camera MODE] [--no-browser]   open a run's playback.html
    wbc plan SCENARIO [--compare]                plan the scenario's base legs with A*, a figure
    wbc export RUN_DIR --rosbag2 OUT             a run as a ROS 2 bag
    wbc dh ROBOT [--json]                        DH table of the robot's arm
    wbc robots                                   list the robots wbc ships
    wbc bench ik|astar|sim|collision|wbc [...]   benchmarks: tables and JSON

A SCENARIO is a YAML file or the name of a shipped one (``wbc run warehouse_pick``). Exit codes:
0 success, 1 the task failed, 2 invalid input. One module per command family: :mod:`.run`,
:mod:`.sweep`, :mod:`.plan`, :mod:`.view`, :mod:`.scenarios`, :mod:`.export`, :mod:`.tools`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

import wbc
from wbc.errors import InvalidInputError

EXIT_OK, EXIT_TASK_FAILED, EXIT_INVALID = 0, 1, 2


def build_parser() -> argparse.ArgumentParser:
    """The ``wbc`` parser: one sub-parser per command, each registered by its module."""
    from wbc.cli import export, plan, run, scenarios, sweep, tools, view

    parser = argparse.ArgumentParser(
        prog="wbc", description="Whole-body control of differential-drive mobile manipulators.",
        epilog="SCENARIO is a YAML file or a shipped scenario's name (see `wbc scenarios`). "
               "Exit codes: 0 success, 1 task failed, 2 invalid input.")
    parser.add_argument("--version", action="version", version=f"wbc {wbc.__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in (run, sweep, scenarios, view, plan, export, tools):
        module.add_parsers(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``wbc`` command; returns its exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    handler: Callable[[argparse.Namespace], int] = args.func
    try:
        return handler(args)
    except InvalidInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID
