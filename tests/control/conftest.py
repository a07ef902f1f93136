"""Fixtures of the controller tests (helpers to import are in control_fixtures.py)."""

from __future__ import annotations

import pytest

import wbc


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")
