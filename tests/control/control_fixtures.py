"""Helpers of the controller tests, imported by name (``from control_fixtures import Still``):
pytest puts this folder on sys.path for its test modules, as tests/viz does with viz_fixtures."""

from __future__ import annotations


class Still:
    """A base reference standing still at ``pose`` = (x, y, yaw): ``sample(t) = (x, y, yaw, 0,
    0)``."""

    def __init__(self, pose):
        self.value = (*pose, 0.0, 0.0)

    def sample(self, t):
        return self.value
