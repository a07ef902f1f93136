"""The simulated world the task acts on: objects that move, fingers that touch them.

:class:`SimulatedWorld` joins the robot's simulator to the world's objects. It is what the task
layer sees as its world interface (:class:`wbc.task.context.WorldInterface`): ``attach`` a
grasped object (it then rides with the gripper and loads the arm with its inertia), ``detach``
it (it falls), ask whether the pads touch an object, whether anything is still falling.

Finger-object contact. While an object lies between the pads (:data:`wbc.grasp.GRASP_REGION`),
each finger's lower position bound becomes the object's half width (the pads meet at q = 0), so
the simulator's inelastic hard stop is the contact; the finger motor then presses with its
saturated effort.
"""

from __future__ import annotations

from collections.abc import Iterable

from wbc.configuration import Configuration
from wbc.grasp import GRASP_REGION, pad_gap
from wbc.sim.objects import ObjectMotion
from wbc.sim.simulator import Simulator
from wbc.world import World

__all__ = ["SimulatedWorld"]


class SimulatedWorld:
    """The world's objects under the simulated robot.

    Args:
        world: The world (object poses are updated in place).
        sim: The robot's simulator (its payload and finger stops are set here).
        conf: The configuration the runner keeps at the simulator's state (read only here).
        payload_listeners: Objects with ``set_payload(frame, inertia, T_frame_payload)`` and
            ``clear_payload()`` told of a grasped object's nominal inertia (the arm controller).
    """

    def __init__(self, world: World, sim: Simulator, conf: Configuration,
                 payload_listeners: Iterable = ()):
        self.world = world
        self.sim = sim
        self.conf = conf
        self.robot = sim.robot
        self.objects = ObjectMotion(world)
        self.listeners = tuple(payload_listeners)
        self.fingers = self.robot.gripper.fingers if self.robot.gripper is not None else ()
        self.contact_with: str | None = None

    # ------------------------------------------------------------------ task interface
    @property
    def held(self) -> str | None:
        """The object the gripper carries, or None."""
        return self.objects.held

    @property
    def settling(self) -> bool:
        """True while a released object is still falling."""
        return bool(self.objects.falling)

    def attach(self, name: str) -> None:
        """Start carrying ``name``: it rides with the gripper and loads the arm."""
        ee = self.robot.end_effector
        self.objects.attach(name, self.conf.frame_placement(ee))
        obj = self.world.objects[name]
        T = self.objects.T_gripper_object
        self.sim.set_payload(ee, obj.inertia(), T)
        for listener in self.listeners:
            listener.set_payload(ee, obj.inertia(), T)

    def detach(self) -> str | None:
        """Let go of the held object (it falls); returns its name."""
        name = self.objects.release()
        self.sim.clear_payload()
        for listener in self.listeners:
            listener.clear_payload()
        return name

    def in_contact(self, name: str) -> bool:
        """True when both pads rest on ``name``'s surface."""
        if self.contact_with != name:
            return False
        q = self.conf.q
        return all(q[self.robot.joint_q(f).start] <= self.sim.joint_bounds(f)[0] + 2e-3
                   for f in self.fingers)

    # ------------------------------------------------------------------ simulation
    def follow_gripper(self) -> None:
        """The held object moves with the gripper (``conf`` at the new state)."""
        if self.objects.held is not None:
            self.objects.carry(self.conf.frame_placement(self.robot.end_effector))

    def step(self, dt: float) -> None:
        """Advance the falling objects by one simulation step dt [s]."""
        if self.objects.falling:
            self.objects.step(dt)

    def _half_width_between_pads(self, name: str) -> float | None:
        """Half width of the object if its centre is between the pads, else None."""
        T_world_gripper = self.conf.frame_placement(self.robot.end_effector)
        obj = self.world.objects[name]
        p = T_world_gripper.actInv(obj.T_world_object.translation)
        half = 0.5 * obj.width_across(T_world_gripper.rotation[:, 1])
        gap = pad_gap(self.robot, self.conf.q)
        ok = (abs(p[0]) <= GRASP_REGION[0] and abs(p[2]) <= GRASP_REGION[1]
              and abs(p[1]) + half <= 0.5 * gap + GRASP_REGION[2])
        return half if ok else None

    def update_contacts(self) -> None:
        """The finger stops follow the object between the pads (``conf`` at the new state)."""
        if not self.fingers:
            return
        candidate = self.objects.held
        if candidate is None:
            candidate = next((n for n in self.world.objects
                              if self._half_width_between_pads(n) is not None), None)
        half = None
        if candidate is not None:
            axis = self.conf.frame_placement(self.robot.end_effector).rotation[:, 1]
            half = 0.5 * self.world.objects[candidate].width_across(axis)
        if half is not None and pad_gap(self.robot, self.conf.q) >= 2 * half - 1e-4:
            if self.contact_with != candidate:
                for f in self.fingers:
                    self.sim.set_joint_bounds(f, lower=half)
                self.contact_with = candidate
        elif self.contact_with is not None:
            for f in self.fingers:
                self.sim.set_joint_bounds(f)
            self.contact_with = None
