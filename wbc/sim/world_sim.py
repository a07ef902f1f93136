"""The simulated world the task acts on: objects that move, fingers that touch them.

:class:`SimulatedWorld` joins the robot's simulator to the world's objects. It is what the task
layer sees as its world interface (:class:`wbc.task.context.WorldInterface`): ``attach`` a
grasped object (it then rides with the gripper and loads the arm with its inertia), ``detach``
it (it falls), ask whether the pads touch an object, why not, whether anything still falls.

Finger-object contact (quasi-static, every simulation step while an object lies between the
pads and is not yet held). The object's surface along the closing axis, ``[s_min, s_max]`` in
gripper_link's y, is recomputed from the object's current pose and shape
(:func:`wbc.sim.fingers.span_along_closing_axis`); the right pad's face is at
``y_r = offset + q_r``, the left's at ``y_l = -(offset + q_l)``:

* neither pad touches: the fingers move freely;
* one pad touches: it pushes the object ahead of it along the closing axis (the object slides on
  its support, moved so its surface stays on the pad's face: ``Delta = s_max - y_r`` toward -y
  for the right pad), the finger is not stopped. An off-centre object thus moves with the first
  pad until the second touches, toward the gripper's centre;
* both pads touch: each finger's lower position bound becomes the object's surface,
  ``q_r >= s_max - offset``, ``q_l >= -s_min - offset``, so the simulator's inelastic hard stop
  is the contact and the finger motor presses with its saturated effort (the squeeze force).

Held, the object keeps its pose relative to the gripper (:mod:`wbc.sim.objects`), so the pads
stay on its surface through any rotation of the gripper. The stops are put in place as a pad is
about to arrive (within the distance it closes in two steps), so the hard stop catches it on the
surface; a pushing pad is inside the object for one step at most, by the distance it moved in
that step, before the object is moved out of its way. The tests check every logged frame
against coal's exact distances. The grasp is lost only for a named reason:
friction (:func:`wbc.grasp.grasp_check`), the object leaving the pads, or a release.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import replace

import coal
import numpy as np
import pinocchio as pin

from wbc.collision.world_parts import object_shape
from wbc.configuration import Configuration
from wbc.grasp import gripper_links, pad_gap
from wbc.sim.faults import FaultInjector
from wbc.sim.fingers import PadSpan, pad_grid, span_along_closing_axis
from wbc.sim.objects import ObjectMotion
from wbc.sim.simulator import Simulator
from wbc.world import World, WorldObject

__all__ = ["SimulatedWorld"]

TOUCH = 1e-4  # [m] a pad within this of the object's surface touches it
TOUCH_SENSE = 1e-3  # [m] the gripper feels an object this close (its contact sensing)
NEAR = 0.25  # [m] objects farther than this from the gripper are not looked at


class SimulatedWorld:
    """The world's objects under the simulated robot.

    Args:
        world: The world (object poses are updated in place).
        sim: The robot's simulator (its payload and finger stops are set here).
        conf: The configuration the runner keeps at the simulator's state (read only here).
        payload_listeners: Objects with ``set_payload(frame, inertia, T_frame_payload)`` and
            ``clear_payload()`` told of a grasped object's nominal inertia (the arm controller).
        faults: Perception error and true payload masses (None: exact).

    Attributes:
        contact_with: The object both pads rest on, or None.
        candidate: The object between the pads the contact model follows step by step.
    """

    def __init__(self, world: World, sim: Simulator, conf: Configuration,
                 payload_listeners: Iterable = (), faults: FaultInjector | None = None):
        self.world = world
        self.faults = faults
        self.sim = sim
        self.conf = conf
        self.robot = sim.robot
        self.objects = ObjectMotion(world)
        self.listeners = tuple(payload_listeners)
        spec = self.robot.gripper
        model = self.robot.model
        # (the finger closing from +y, the one from -y), by where the URDF puts them
        self.fingers = tuple(sorted(spec.fingers, key=lambda f: -model.jointPlacements[
            model.getJointId(f)].translation[1])) if spec is not None else ()
        self._offset = spec.finger_pad_offset if spec is not None else 0.0
        self._pad_size = spec.pad_size if spec is not None else (0.0, 0.0)
        self._lines = pad_grid(self._pad_size)
        self._iq = [self.robot.joint_q(f).start for f in self.fingers]
        self._iv = [self.robot.joint_v(f).start for f in self.fingers]
        self._stops: tuple[float, float] | None = None
        self.contact_with: str | None = None
        self.candidate: str | None = None
        self._data = self.robot.model.createData()
        self._fid = self.robot.model.getFrameId(self.robot.end_effector)
        links = gripper_links(self.robot)
        self._distance_request = coal.DistanceRequest()
        self._grip_shapes = [(g.parentJoint, g.placement, g.geometry)  # placement in its joint
                             for g in self.robot.geometry[1].geometryObjects
                             if model.frames[g.parentFrame].name in links]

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
        true = obj.inertia() if self.faults is None else self.faults.true_inertia(obj)
        self.sim.set_payload(ee, true, T)
        for listener in self.listeners:  # they know the declared mass
            listener.set_payload(ee, obj.inertia(), T)

    def detach(self) -> str | None:
        """Let go of the held object (it falls); returns its name."""
        name = self.objects.release()
        self.sim.clear_payload()
        for listener in self.listeners:
            listener.clear_payload()
        self._set_stops(None)
        self.contact_with = self.candidate = None
        return name

    def in_zone(self, name: str) -> str | None:
        """The drop zone ``name`` lies in, or None: never while held or falling; at rest, the
        zone that holds it (:meth:`wbc.world.World.zone_of`)."""
        if name == self.objects.held or name in self.objects.falling:
            return None
        return self.world.zone_of(name)

    def true_object(self, name: str) -> WorldObject:
        """Object ``name`` with its true mass (the declared one without a mass fault)."""
        obj = self.world.objects[name]
        if self.faults is None:
            return obj
        return replace(obj, mass=obj.mass * self.faults.mass_factor(name))

    def perceive(self, name: str) -> pin.SE3:
        """``T_world_object`` of ``name`` as perception sees it now (the truth without faults)."""
        obj = self.world.objects[name]
        return obj.T_world_object if self.faults is None else self.faults.perceive(obj)

    def in_contact(self, name: str) -> bool:
        """True when both pads rest on ``name``'s surface."""
        if self.contact_with != name:
            return False
        clearance = self.pad_clearance(name)
        return clearance is not None and clearance <= 5 * TOUCH

    def pad_clearance(self, name: str) -> float | None:
        """How far the farther pad is from ``name``'s surface along the closing axis [m] (<= 0:
        both touch or press), at the configuration ``conf``; None when the pads' closing lines
        miss the object."""
        span = self._span(name, self.conf.frame_placement(self.robot.end_effector))
        if span is None:
            return None
        y_r, y_l = self._pads(self.conf.q)
        return max(y_r - span.s_max, span.s_min - y_l)

    def touching(self, name: str) -> bool:
        """True when a part of the gripper (palm, fingers: their collision shapes) is within
        ``TOUCH_SENSE`` of ``name``'s surface at the true state: what the gripper's contact
        sensing (the wrist's force, the fingers' efforts) reports."""
        return self._grip_contact(name)[0] <= TOUCH_SENSE

    def _grip_contact(self, name: str) -> tuple[float, np.ndarray]:
        """(signed distance [m], unit normal from the gripper to the object in the world frame)
        of the gripper part closest to object ``name`` (coal's exact distance)."""
        obj = self.world.objects[name]
        T = obj.T_world_object
        tf_obj = coal.Transform3s(T.rotation, T.translation)
        shape = object_shape(obj)
        best, normal = np.inf, np.zeros(3)
        for joint, placement, geometry in self._grip_shapes:
            T_g = self.conf.data.oMi[joint] * placement
            result = coal.DistanceResult()
            d = coal.distance(geometry, coal.Transform3s(T_g.rotation, T_g.translation),
                              shape, tf_obj, self._distance_request, result)
            if d < best:
                best, normal = d, np.array(result.normal)
        return best, normal

    def contact_problem(self, name: str) -> str:
        """Why the pads do not both rest on ``name``: what a user would change."""
        T_world_gripper = self.conf.frame_placement(self.robot.end_effector)
        obj = self.world.objects[name]
        p = T_world_gripper.actInv(obj.T_world_object.translation)
        x, y, z = (int(round(1e3 * c)) for c in p)
        where = f"its centre is at (x, y, z) = ({x}, {y}, {z}) mm in {self.robot.end_effector}"
        span = self._span(name, T_world_gripper)
        gap = pad_gap(self.robot, self.conf.q)
        if span is None:
            lx, lz = self._pad_size
            return (f"the pads' faces ({1e3 * lx:.0f} x {1e3 * lz:.0f} mm) miss {name!r}: {where} "
                    "(the grasp target or the arm's tracking is off)")
        if span.width > 2 * self._offset + 2 * max(self.robot.position_limits[1][self._iq]):
            return (f"{name!r} is {span.width:.3f} m across the closing axis, wider than the "
                    f"fully open gap")
        return (f"the fingers stopped at a gap of {gap:.4f} m without both pads on {name!r} "
                f"({span.width:.4f} m across the closing axis; {where})")

    # ------------------------------------------------------------------ simulation
    def follow_gripper(self) -> None:
        """The held object moves with the gripper (``conf`` at the new state)."""
        if self.objects.held is not None:
            self.objects.carry(self.conf.frame_placement(self.robot.end_effector))

    def step(self, dt: float) -> None:
        """After each simulation step dt [s]: falling objects fall; the pads meet the object
        between them at the simulator's new state."""
        if self.objects.falling:
            self.objects.step(dt)
        if self.candidate is not None and self.objects.held is None:
            state = self.sim.state
            pin.forwardKinematics(self.robot.model, self._data, state.q)
            T_world_gripper = pin.updateFramePlacement(self.robot.model, self._data, self._fid)
            self._contact(self.candidate, T_world_gripper, state.q, state.v)

    def update_contacts(self) -> None:
        """At a control tick (``conf`` at the new state): find the object between the pads and
        apply the contact to it."""
        if not self.fingers:
            return
        T_world_gripper = self.conf.frame_placement(self.robot.end_effector)
        if self.objects.held is None:
            self._push_out(T_world_gripper.translation)
        q = self.conf.q
        name = self.objects.held or self._between_pads(T_world_gripper, q)
        self.candidate = name
        if name is None:
            self._set_stops(None)
            self.contact_with = None
            return
        self._contact(name, T_world_gripper, q, self.sim.state.v)

    # ------------------------------------------------------------------ contact model
    def _pads(self, q: np.ndarray) -> tuple[float, float]:
        """(y_r, y_l): the pads' faces on the closing axis [m]."""
        return self._offset + q[self._iq[0]], -(self._offset + q[self._iq[1]])

    def _span(self, name: str, T_world_gripper: pin.SE3) -> PadSpan | None:
        return span_along_closing_axis(self.world.objects[name], T_world_gripper, self._lines)

    def _between_pads(self, T_world_gripper: pin.SE3, q: np.ndarray) -> str | None:
        """The nearest object whose surface lies between the pads' faces (1 mm of penetration
        allowed), or None."""
        y_r, y_l = self._pads(q)
        p_gripper = T_world_gripper.translation
        for name in self.world.objects_near(p_gripper, NEAR):  # cost independent of the rest
            obj = self.world.objects[name]
            if name in self.objects.falling:
                continue
            if np.linalg.norm(obj.T_world_object.translation - p_gripper) > NEAR:
                continue
            span = self._span(name, T_world_gripper)
            if span is not None and span.s_max <= y_r + 1e-3 and span.s_min >= y_l - 1e-3:
                return name
        return None

    def _contact(self, name: str, T_world_gripper: pin.SE3, q: np.ndarray,
                 v: np.ndarray) -> None:
        """The contact of the module docstring for object ``name`` at (T_world_gripper, q, v).

        A pad "touches" from TOUCH away, or from as far as it closes in the next two steps: the
        stops are then in place before the pads arrive, and the simulator's hard stop catches
        each pad on the surface within the step it gets there."""
        span = self._span(name, T_world_gripper)
        if span is None:
            self._set_stops(None)
            self.contact_with = None
            return
        y_r, y_l = self._pads(q)
        press_r, press_l = span.s_max - y_r, y_l - span.s_min  # > 0: the pad is inside
        reach = 2.0 * self.sim.dt
        touch_r = press_r >= -(TOUCH + reach * max(0.0, -v[self._iv[0]]))
        touch_l = press_l >= -(TOUCH + reach * max(0.0, -v[self._iv[1]]))
        if self.objects.held == name or (touch_r and touch_l):
            self._set_stops((span.s_max - self._offset, -span.s_min - self._offset))
            self.contact_with = name
            return
        self._set_stops(None)
        self.contact_with = None
        if touch_r and press_r > 0.0:
            self._push(name, T_world_gripper, -press_r)
        elif touch_l and press_l > 0.0:
            self._push(name, T_world_gripper, press_l)

    def _push(self, name: str, T_world_gripper: pin.SE3, ds: float) -> None:
        """Slide the object on its support so its coordinate along the closing axis changes by
        ds [m]: along the axis' horizontal part (the whole axis if it is nearly vertical)."""
        axis = T_world_gripper.rotation[:, 1]
        horizontal = np.array([axis[0], axis[1], 0.0])
        along = float(horizontal @ axis)
        direction, scale = (horizontal, ds / along) if along > 0.25 else (axis, ds)
        T = self.world.objects[name].T_world_object
        self.world.set_object_pose(name, pin.SE3(T.rotation, T.translation + scale * direction))

    def _push_out(self, p_world_gripper: np.ndarray) -> None:
        """Objects the gripper's parts entered (the palm or a finger's tip or back, which the
        pads' contact does not model) slide on their support out of the way, along the
        horizontal part of the contact normal, by the depth (the object pushed, not passed
        through). A contact whose normal is nearly vertical moves nothing (the object cannot
        go into its support)."""
        for name in self.world.objects_near(p_world_gripper, NEAR):
            if name in self.objects.falling or name == self.contact_with:
                continue
            d, normal = self._grip_contact(name)
            if d >= -TOUCH:
                continue
            horizontal = np.array([normal[0], normal[1], 0.0])
            along = float(np.linalg.norm(horizontal))
            if along < 0.25:
                continue
            T = self.world.objects[name].T_world_object
            shift = (-d / along) * horizontal / along
            self.world.set_object_pose(name, pin.SE3(T.rotation, T.translation + shift))

    def _set_stops(self, lower: tuple[float, float] | None) -> None:
        """The fingers' lower bounds [m] (None: their URDF limits)."""
        if lower is not None:
            lo, hi = self.robot.position_limits
            i_r, i_l = self._iq
            lower = (float(np.clip(lower[0], lo[i_r], hi[i_r])),
                     float(np.clip(lower[1], lo[i_l], hi[i_l])))
        if lower == self._stops:
            return
        for k, finger in enumerate(self.fingers):
            self.sim.set_joint_bounds(finger, lower=None if lower is None else lower[k])
        self._stops = lower
