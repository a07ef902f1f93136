"""The world's objects in motion: carried by the gripper, falling under gravity when released."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.sim.objects import ObjectMotion
from wbc.world import DropZone, Obstacle, Shelf, World, WorldObject


def make_world():
    shelf = Shelf("s", (2.0, 0.0), 0.0, (0.5, 1.0, 1.5), (0.4, 0.8))
    box = WorldObject("box", "box", (0.06, 0.06, 0.16), 0.5, 0.6,
                      pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.88])))
    zone = DropZone("bin", (0.0, 2.0, 0.45), (0.4, 0.4), 0.15)
    return World((5.0, 5.0), shelves={"s": shelf}, objects={"box": box}, zones={"bin": zone})


def test_surfaces_below_points():
    w = make_world()
    assert w.surface_below(np.array([2.0, 0.0, 0.85])) == pytest.approx(0.8)
    assert w.surface_below(np.array([2.0, 0.0, 0.79])) == pytest.approx(0.4)
    assert w.surface_below(np.array([0.0, 2.0, 1.0])) == pytest.approx(0.45)
    assert w.surface_below(np.array([4.0, 4.0, 1.0])) == 0.0


def test_carried_object_keeps_its_pose_in_the_gripper():
    w = make_world()
    motion = ObjectMotion(w)
    T_world_gripper = pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.88]))
    motion.attach("box", T_world_gripper)
    T_new = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.3, 1.0), np.array([1.0, 1.0, 1.2]))
    motion.carry(T_new)
    assert np.allclose(w.objects["box"].T_world_object.homogeneous, T_new.homogeneous)


def test_released_object_falls_with_gravity_and_lands_in_the_bin():
    w = make_world()
    motion = ObjectMotion(w)
    motion.attach("box", pin.SE3(np.eye(3), np.array([2.0, 0.0, 0.88])))
    tilted = pin.SE3(pin.utils.rpyToMatrix(0.1, 0.0, 0.5), np.array([0.0, 2.0, 0.80]))
    motion.carry(tilted)
    assert motion.release() == "box" and motion.held is None
    dt, t = 0.001, 0.0
    while motion.falling:
        motion.step(dt)
        t += dt
        assert t < 1.0
    obj = w.objects["box"]
    # Dropped from a bottom height of 0.72 m onto the 0.45 m bin floor: 0.27 m in about
    # sqrt(2 h / g) = 0.235 s, upright, same heading.
    assert t == pytest.approx(np.sqrt(2 * 0.27 / 9.81), abs=0.01)
    assert obj.T_world_object.translation[2] == pytest.approx(0.45 + 0.08)
    assert np.allclose(obj.T_world_object.rotation[:, 2], [0, 0, 1])
    assert pin.rpy.matrixToRpy(obj.T_world_object.rotation)[2] == pytest.approx(0.5, abs=1e-9)
    assert w.zone_of("box") == "bin"


def test_object_geometry():
    box = make_world().objects["box"]
    assert box.half_height == pytest.approx(0.08)
    inertia = box.inertia()
    assert inertia.mass == pytest.approx(0.5)
    assert inertia.inertia[2, 2] == pytest.approx(0.5 * (0.06**2 + 0.06**2) / 12)


def _box_at(w, x, y, z_bottom, yaw=0.0):
    w.set_object_pose("box", pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw),
                                     np.array([x, y, z_bottom + 0.08])))
    return w.objects["box"]


def test_a_zone_holds_an_object_inside_its_walls_between_floor_and_rim():
    """The bin: inside 0.4 x 0.4 m around (0, 2), floor 0.45 m, rim 0.60 m."""
    w = make_world()
    zone = w.zones["bin"]
    assert zone.holds(_box_at(w, 0.0, 2.0, 0.45)) and w.zone_of("box") == "bin"
    assert zone.holds(_box_at(w, 0.16, 1.84, 0.45, yaw=0.0))  # 1 cm from two walls
    assert not zone.holds(_box_at(w, 0.165, 2.0, 0.45, yaw=0.5))  # turned: a corner in the wall
    assert not zone.holds(_box_at(w, 0.19, 2.0, 0.45))  # straddles the wall
    assert not zone.holds(_box_at(w, 0.0, 2.0, 0.65))  # above the rim (e.g. still held)
    assert w.zone_of("box") is None
    assert not zone.holds(_box_at(w, 0.0, 2.0, 0.40))  # below the floor


def test_a_released_object_straddling_a_wall_lands_on_the_rim_not_in_the_wall():
    w = make_world()
    motion = ObjectMotion(w)
    motion.attach("box", w.objects["box"].T_world_object)  # held at its centre
    motion.carry(pin.SE3(np.eye(3), np.array([0.2, 2.0, 0.9])))  # over the +x wall
    motion.release()
    for _ in range(2000):
        if not motion.falling:
            break
        motion.step(1e-3)
    obj = w.objects["box"]
    assert not motion.falling
    assert obj.T_world_object.translation[2] - obj.half_height == pytest.approx(0.60)
    assert w.zone_of("box") is None


def test_a_released_object_lands_on_an_obstacle_top_and_beside_it_on_the_floor():
    w = make_world()
    w.obstacles.append(Obstacle("rectangle", (3.0, 3.0), size_xy=(1.0, 1.0), height=0.3))
    motion = ObjectMotion(w)
    for x, z in ((3.0, 0.3), (3.6, 0.0)):
        motion.attach("box", w.objects["box"].T_world_object)
        motion.carry(pin.SE3(np.eye(3), np.array([x, 3.0, 1.0])))
        motion.release()
        while motion.falling:
            motion.step(1e-3)
        bottom = w.objects["box"].T_world_object.translation[2] - 0.08
        assert bottom == pytest.approx(z)
