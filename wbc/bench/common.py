"""What every benchmark writes besides its figures: the machine entry and the JSON file."""

from __future__ import annotations

import importlib
import importlib.metadata
import json
import os
import platform
from collections.abc import Iterable
from pathlib import Path

__all__ = ["machine_info", "package_version", "write_json"]


def package_version(name: str) -> str | None:
    """Version of an installed package: the module's ``__version__``, else its distribution's
    metadata (same name); None when it is not installed."""
    try:
        module = importlib.import_module(name)
    except ImportError:
        return None
    version = getattr(module, "__version__", None)
    if version is None:
        try:
            version = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            return None
    return str(version)


def machine_info(packages: Iterable[str] = ()) -> dict:
    """The "machine" entry of a benchmark's JSON.

    Args:
        packages: Import names whose versions to record (each None when not installed), e.g.
            ``("numpy", "numba", "pinocchio")``.

    Returns:
        ``{"platform", "processor" (platform.processor(), else platform.machine()), "machine",
        "cpu_count", "python", <package>: version...}``.
    """
    info = {
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "python": platform.python_version(),
    }
    for name in packages:
        info[name] = package_version(name)
    return info


def write_json(path: Path, data: dict) -> None:
    """Write ``data`` to ``path`` as indented JSON with a final newline, creating the folder."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data, indent=2) + "\n")
