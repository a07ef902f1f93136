"""Every Python package of the source tree is listed in pyproject.toml, so a wheel (not only
an editable install) carries all of wbc."""

from pathlib import Path

import pytest

tomllib = pytest.importorskip("tomllib")  # Python >= 3.11

ROOT = Path(__file__).resolve().parents[1]


def test_every_package_is_listed_in_pyproject():
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    found = {".".join(p.parent.relative_to(ROOT).parts)
             for p in (ROOT / "wbc").rglob("__init__.py")}
    assert found - listed == set()
    for package, folder in config["package-dir"].items():
        assert package in listed and (ROOT / folder).is_dir()
