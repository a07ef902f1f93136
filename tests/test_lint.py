"""The code base stays `ruff check` clean and type-checks under mypy (the configuration of both is
in pyproject.toml; ``make lint`` runs the same two commands)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _tool(name: str) -> str | None:
    """The tool installed next to this interpreter (the .venv), else the one on PATH."""
    return shutil.which(name, path=str(Path(sys.executable).parent)) or shutil.which(name)


def test_ruff_check_is_clean():
    ruff = _tool("ruff")
    if ruff is None:
        pytest.skip("ruff is not installed (pip install -e '.[dev]')")
    result = subprocess.run([ruff, "check", "wbc", "viz", "tests", "examples"], cwd=ROOT,
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_mypy_is_clean():
    # mypy is in the test extra (and so in dev): a missing mypy is a broken environment, not a
    # reason to skip.
    mypy = _tool("mypy")
    assert mypy is not None, "mypy is not installed: pip install -e '.[test]'"
    result = subprocess.run([mypy, "wbc", "viz"], cwd=ROOT, capture_output=True, text=True,
                            timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
