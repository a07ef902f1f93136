"""The world's object index: objects_near agrees with a scan of every object, moves included;
a storage hall of boxes validates and adds nothing to what a run logs."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.bench.storage import storage_document
from wbc.scenario import parse
from wbc.world import World, WorldObject


def brute(world, p, radius):
    d = {n: float(np.hypot(*(o.T_world_object.translation[:2] - p[:2])))
         for n, o in world.objects.items()}
    return sorted((n for n in d if d[n] <= radius), key=lambda n: (d[n], n))


def test_objects_near_matches_a_full_scan_as_objects_move():
    rng = np.random.default_rng(0)
    objects = {}
    for k in range(3000):
        p = np.array([*rng.uniform(-5, 5, 2), 0.1])
        objects[f"o{k}"] = WorldObject(f"o{k}", "box", (0.1, 0.1, 0.2), 1.0, 0.5,
                                       pin.SE3(np.eye(3), p))
    world = World(size_xy=(10.0, 10.0), origin_xy=(-5.0, -5.0), objects=objects)
    for step in range(200):
        if step % 2:  # move one object, often into another cell
            name = f"o{rng.integers(3000)}"
            world.set_object_pose(name, pin.SE3(np.eye(3), np.array([*rng.uniform(-5, 5, 2),
                                                                     0.1])))
        p = np.array([*rng.uniform(-5.5, 5.5, 2), 0.8])
        radius = float(rng.uniform(0.05, 1.2))
        near = world.objects_near(p, radius)
        assert sorted(near) == sorted(brute(world, p, radius))
        dist = [np.hypot(*(world.objects[n].T_world_object.translation[:2] - p[:2]))
                for n in near]
        assert dist == sorted(dist)  # nearest first


def test_a_storage_hall_validates_and_only_the_task_object_is_logged():
    s = parse(storage_document(2000), "storage")
    assert len(s.objects) == 2001 and sum(n.name.startswith("stored_") for n in s.objects) == 2000
    assert s.movable_objects() == ["box_1"]


def test_a_seen_object_is_set_onto_the_surface_it_rests_on():
    """World.rested: a look up to ``within`` above or below a board puts the object on it;
    farther off (or resting on something the map does not hold), the look is kept."""
    from wbc.world import Shelf
    shelf = Shelf("s", (2.0, 1.0), 0.3, (0.4, 1.0, 1.6), (0.4, 0.8))
    box = WorldObject("b", "box", (0.05, 0.05, 0.1), 0.3, 0.6,
                      pin.SE3(np.eye(3), np.array([2.0, 1.0, 0.85])))
    world = World(size_xy=(5.0, 5.0), shelves={"s": shelf}, objects={"b": box})
    turned = pin.utils.rpyToMatrix(0.0, 0.0, 0.4)
    for dz in (-0.02, -0.004, 0.0, 0.013, 0.029):
        seen = pin.SE3(turned, np.array([2.01, 0.99, 0.85 + dz]))
        rested = world.rested("b", seen, 0.03)
        assert rested.translation == pytest.approx([2.01, 0.99, 0.85], abs=1e-12)
        assert np.array_equal(rested.rotation, turned)  # only the height changes
    for dz in (0.05, -0.045):  # beyond the tolerance: no surface within it
        seen = pin.SE3(turned, np.array([2.0, 1.0, 0.85 + dz]))
        assert world.rested("b", seen, 0.03).translation[2] == pytest.approx(0.85 + dz)
    on_the_floor = pin.SE3(np.eye(3), np.array([4.0, 4.0, 0.07]))
    assert world.rested("b", on_the_floor, 0.03).translation[2] == pytest.approx(0.05)
