"""Fixtures of the whole-body tests."""

from __future__ import annotations

import pytest

import wbc


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")
