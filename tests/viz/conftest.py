"""Fixtures for the viz tests (the data comes from viz_fixtures.py)."""

from __future__ import annotations

import pytest
from viz_fixtures import make_run

import wbc


@pytest.fixture(scope="session")
def robot():
    return wbc.load_robot("fetch")


@pytest.fixture(scope="session")
def run(robot):
    return make_run(robot)
