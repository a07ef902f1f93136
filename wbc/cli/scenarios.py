"""``wbc scenarios`` and ``wbc validate``: the shipped scenarios, and checking a scenario file."""

from __future__ import annotations

import argparse

from wbc import scenario as scenario_mod
from wbc.scenarios import available, resolve


def load(name_or_path: str) -> scenario_mod.Scenario:
    """Load a scenario given as a file or as a shipped scenario's name.

    Raises:
        UnknownNameError: Neither a file nor a shipped name (the names are listed).
        ScenarioError: The file is invalid (names the file, the field and what was expected).
    """
    return scenario_mod.load(resolve(name_or_path))


def _scenarios(args: argparse.Namespace) -> int:
    for name in available():
        s = load(name)
        steps = ", ".join(step.kind for step in s.task)
        print(f"{name:18s} {s.robot.name:6s} task: {steps:24s} {s.description}")
    return 0


def _validate(args: argparse.Namespace) -> int:
    s = load(args.scenario)
    steps = ", ".join(step.kind for step in s.task)
    print(f"{args.scenario}: valid ({s.robot.name}, {len(s.objects)} objects, task: {steps})")
    return 0


def add_parsers(sub) -> None:
    """Add the ``scenarios`` and ``validate`` subcommands to the CLI's subparsers ``sub``."""
    p = sub.add_parser("scenarios", help="list the shipped scenarios",
                       description="The scenarios installed with wbc; run one by name, e.g. "
                                   "`wbc run warehouse_pick`.")
    p.set_defaults(func=_scenarios)

    p = sub.add_parser("validate", help="check a scenario file (exit 0 or 2)",
                       description="Check a scenario without running it; an error names the "
                                   "file, the field and what was expected.")
    p.add_argument("scenario", help="scenario YAML file or shipped scenario name")
    p.set_defaults(func=_validate)
