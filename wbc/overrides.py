"""Scenario overrides: ``PATH=VALUE`` assignments applied to a scenario's YAML, then validated.

A PATH is dotted: mapping keys, list indices, or the ``name`` of a list element, e.g.
``world.objects.box_1.pose.0`` (x of box_1's pose), ``sim.time_limit``,
``faults.wheel_slip`` (missing mappings are created), ``task.0.pick.effort``. A VALUE is a YAML
scalar or flow sequence (``0.05``, ``true``, ``[0.01, 0.02]``). The overridden document goes
through the same validation as a file, so an override can never produce a scenario a file could
not (``wbc run --set``, ``wbc sweep --vary``).
"""

from __future__ import annotations

import copy
from collections.abc import Iterable, Mapping
from typing import Any

import yaml

from wbc.errors import InvalidInputError
from wbc.scenario import Scenario, parse
from wbc.yaml_io import load_text

__all__ = ["apply", "format_value", "parse_assignment", "split_assignment", "with_overrides"]


def split_assignment(text: str, option: str = "--set") -> tuple[str, str]:
    """``"a.b.0=1.5"`` -> ``("a.b.0", "1.5")``.

    Raises:
        InvalidInputError: No ``=`` or an empty path (or path segment).
    """
    path, sep, value = str(text).partition("=")
    path = path.strip()
    if not sep or not path or any(not part for part in path.split(".")):
        raise InvalidInputError(f"{option} {text!r}: expected PATH=VALUE with a dotted PATH, "
                                f"e.g. world.objects.box_1.pose.0=9.02")
    return path, value


def parse_assignment(text: str, option: str = "--set") -> tuple[str, Any]:
    """``"a.b.0=1.5"`` -> ``("a.b.0", 1.5)``.

    Raises:
        InvalidInputError: No ``=``, an empty path, or a value that is not YAML.
    """
    path, value = split_assignment(text, option)
    if not value.strip():
        return path, None

    def fail(message: str) -> InvalidInputError:
        return InvalidInputError(f"{option} {text!r}: the value is {message}")

    return path, load_text(value, fail)


def format_value(value: Any) -> str:
    """The text of a value as ``--set`` reads it back exactly (floats round-trip)."""
    if isinstance(value, float):
        return repr(value)
    return yaml.safe_dump(value, default_flow_style=True, width=10_000).strip().removesuffix(
        "\n...").removesuffix("...").strip()


def apply(raw: Mapping[str, Any], overrides: Iterable[tuple[str, Any]]) -> dict[str, Any]:
    """A deep copy of a scenario document with each ``(path, value)`` set.

    Raises:
        InvalidInputError: A path through a scalar, an index beyond a list or an unknown name.
    """
    doc = copy.deepcopy(dict(raw))
    for path, value in overrides:
        parts = path.split(".")
        node: Any = doc
        for depth, part in enumerate(parts):
            last = depth == len(parts) - 1
            where = ".".join(parts[:depth + 1])
            if isinstance(node, dict):
                if last:
                    node[part] = value
                elif node.get(part) is None:
                    node[part] = {}
                node = node[part] if not last else node
            elif isinstance(node, list):
                k = _list_index(node, part, path, where)
                if last:
                    node[k] = value
                else:
                    node = node[k]
            else:
                raise InvalidInputError(f"override {path!r}: {'.'.join(parts[:depth])} is a "
                                        f"value ({node!r}), not a mapping or a list")
    return doc


def _list_index(items: list, part: str, path: str, where: str) -> int:
    if part.lstrip("-").isdigit():
        k = int(part)
        if not -len(items) <= k < len(items):
            raise InvalidInputError(f"override {path!r}: {where}: index {k} is beyond the list "
                                    f"of {len(items)}")
        return k % len(items)
    names = [x.get("name") for x in items if isinstance(x, dict)]
    for k, x in enumerate(items):
        if isinstance(x, dict) and x.get("name") == part:
            return k
    raise InvalidInputError(f"override {path!r}: {where}: no list element named {part!r} "
                            f"(names: {', '.join(str(n) for n in names if n) or 'none'}; or "
                            f"give an index)")


def with_overrides(scenario: Scenario, overrides: Iterable[tuple[str, Any]]) -> Scenario:
    """The scenario re-validated with the overrides applied to its document.

    Raises:
        InvalidInputError: A bad path; :class:`~wbc.scenario.ScenarioError` an invalid result.
    """
    overrides = list(overrides)
    if not overrides:
        return scenario
    return parse(apply(scenario.raw, overrides), str(scenario.path),
                 base_dir=scenario.path.parent)
