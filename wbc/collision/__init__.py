"""Collision geometry of the robot, the world and the held object; distances and checks.

* :mod:`wbc.collision.world_parts`: the world's solids as named coal shapes;
* :mod:`wbc.collision.checker`: :class:`CollisionChecker` (minimum distance, closest pair,
  margin checks) on Pinocchio GeometryModels;
* :mod:`wbc.collision.allowed_pairs`: the self-collision pairs robot.yaml allows (generated);
* :mod:`wbc.collision.motion`: checks of whole motions at a bounded resolution.

A model-layer package: it imports no solver, planner or simulator.
"""

from wbc.collision.checker import KINDS, Clearance, CollisionChecker
from wbc.collision.world_parts import WorldPart, world_parts

__all__ = ["KINDS", "Clearance", "CollisionChecker", "WorldPart", "world_parts"]
