"""Scenario files shipped with wbc (installed as the package ``wbc.scenarios``).

Each ``*.yaml`` here is a scenario (``scenarios/warehouse_pick.yaml`` documents every field);
``maps/`` holds the ROS maps (``map.yaml`` + image) the scenarios and examples use. A scenario is
asked for by its file name without ``.yaml``: ``wbc run warehouse_pick``.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

from wbc.errors import UnknownNameError


def scenarios_dir() -> Path:
    """Folder of the shipped scenarios (``scenarios/`` in a clone)."""
    return Path(str(importlib.resources.files("wbc.scenarios")))


def available() -> list[str]:
    """Names of the shipped scenarios, sorted."""
    return sorted(p.stem for p in scenarios_dir().glob("*.yaml"))


def resolve(name_or_path: str | Path) -> Path:
    """The scenario file for a path or a shipped scenario's name.

    Args:
        name_or_path: An existing file, or a name from :func:`available` (``.yaml`` optional).

    Raises:
        UnknownNameError: Neither a file nor a shipped scenario; lists the shipped ones.
    """
    p = Path(name_or_path)
    if p.is_file():
        return p
    name = p.name[:-5] if p.name.endswith(".yaml") else p.name
    candidate = scenarios_dir() / f"{name}.yaml"
    if p.parent == Path(".") and candidate.is_file():
        return candidate
    raise UnknownNameError("scenario", str(name_or_path), available())
