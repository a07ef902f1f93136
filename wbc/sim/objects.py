"""How the world's objects move: carried rigidly by the gripper, falling when released.

A quasi-static object model ("kinematic attachment"): while a grasp holds, the held object keeps
its pose relative to the gripper, ``T_world_object = T_world_gripper * T_gripper_object``; its
inertia loads the arm through the simulator's payload (:mod:`wbc.payload`), not through contact
dynamics. Released, it turns upright (keeping its yaw) and falls straight down under gravity,
``v += g dt, z -= v dt``, until its bottom reaches the highest surface under its footprint
(:meth:`wbc.world.World.support_below`: shelf boards, a bin's floor, or the rim of a bin wall
it straddles, obstacles' tops, the floor), where it stops: it never enters a wall or a solid.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from wbc.errors import InvalidInputError
from wbc.world import GRAVITY, World

__all__ = ["ObjectMotion"]


class ObjectMotion:
    """The moving state of a :class:`~wbc.world.World`'s objects.

    Args:
        world: The world whose object poses this updates (in place).

    Attributes:
        held: Name of the object the gripper carries, or None.
        T_gripper_object: Pose of the held object in the gripper frame.
        falling: Name -> downward speed [m/s] of each released object still falling.
    """

    def __init__(self, world: World):
        self.world = world
        self.held: str | None = None
        self.T_gripper_object: pin.SE3 | None = None
        self.falling: dict[str, float] = {}

    def attach(self, name: str, T_world_gripper: pin.SE3) -> None:
        """Start carrying object ``name``: it keeps its pose relative to the gripper."""
        if name not in self.world.objects:
            raise InvalidInputError(f"unknown object {name!r}; objects: "
                                    f"{sorted(self.world.objects)}")
        self.held = name
        self.T_gripper_object = (T_world_gripper.inverse()
                                 * self.world.objects[name].T_world_object)
        self.falling.pop(name, None)

    def carry(self, T_world_gripper: pin.SE3) -> None:
        """Move the held object with the gripper."""
        if self.held is not None:
            self.world.set_object_pose(self.held, T_world_gripper * self.T_gripper_object)

    def release(self) -> str | None:
        """Let go of the held object: it turns upright and starts to fall (see :meth:`step`).

        Returns:
            The released object's name, or None if nothing was held.
        """
        name = self.held
        if name is None:
            return None
        T = self.world.objects[name].T_world_object
        R = pin.utils.rpyToMatrix(0.0, 0.0, _yaw_of(T.rotation))
        self.world.set_object_pose(name, pin.SE3(R, T.translation))
        self.held = None
        self.T_gripper_object = None
        self.falling[name] = 0.0
        self.step(0.0)
        return name

    def step(self, dt: float) -> None:
        """Advance falling objects by dt [s]."""
        world = self.world
        for name in list(self.falling):
            obj = world.objects[name]
            speed = self.falling[name] + GRAVITY * dt
            p = obj.T_world_object.translation.copy()
            surface = world.support_below(obj)
            p[2] -= speed * dt
            if p[2] - obj.half_height <= surface:
                p[2] = surface + obj.half_height
                del self.falling[name]
            else:
                self.falling[name] = speed
            world.set_object_pose(name, pin.SE3(obj.T_world_object.rotation, p))


def _yaw_of(R: np.ndarray) -> float:
    """Yaw of the object's upright axis frame: the heading of its local x projected on the
    floor (of its local y if x is vertical)."""
    x = R[:, 0] if abs(R[2, 0]) < 0.9 else R[:, 1]
    return float(np.arctan2(x[1], x[0]))
