"""The broad phase changes nothing: the checker's minimum distance and closest pair (per kind,
over all kinds, per link) and its margin tests equal the brute-force all-pairs answer, over
many random configurations, in the demo world and in random worlds, holding an object or not."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.collision import CollisionChecker
from wbc.configuration import Configuration
from wbc.scenario import load
from wbc.scenarios import __file__ as _scenarios
from wbc.world import DropZone, Obstacle, Shelf, World, WorldObject

DEMO = Path(_scenarios).parent / "warehouse_pick.yaml"
GJK = 1e-5  # [m] two GJK answers of one pair from different warm starts differ by less


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


def _random_world(rng) -> World:
    """Shelves, a bin, obstacles and objects at random around (0, 0), the robot's workspace."""
    shelves = {}
    for k in range(int(rng.integers(1, 4))):
        yaw = rng.uniform(-np.pi, np.pi)
        r = rng.uniform(0.7, 1.1)
        a = rng.uniform(-np.pi, np.pi)
        boards = tuple(sorted(rng.uniform(0.2, 1.4, size=int(rng.integers(1, 4)))))
        shelves[f"s{k}"] = Shelf(f"s{k}", (r * np.cos(a), r * np.sin(a)), yaw,
                                 (rng.uniform(0.3, 0.6), rng.uniform(0.5, 1.2), 1.6), boards)
    zones = {"bin": DropZone("bin", (rng.uniform(-1, 1), rng.uniform(-1, 1), 0.4), (0.4, 0.3),
                             wall_height=0.15)}
    obstacles = [Obstacle("circle", (rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5)),
                          radius=rng.uniform(0.05, 0.3), height=rng.uniform(0.3, 1.5)),
                 Obstacle("box", (rng.uniform(-1.5, 1.5), rng.uniform(-1.5, 1.5)),
                          size_xy=(0.3, 0.5), yaw=rng.uniform(-3, 3), height=1.0)]
    objects = {}
    for k in range(3):
        R = pin.utils.rpyToMatrix(*rng.uniform(-np.pi, np.pi, 3))
        T = pin.SE3(R, np.array([*rng.uniform(-1.0, 1.0, 2), rng.uniform(0.3, 1.3)]))
        shape, size = (("box", (0.06, 0.08, 0.12)) if k % 2 == 0 else ("cylinder", (0.04, 0.15)))
        objects[f"o{k}"] = WorldObject(f"o{k}", shape, size, 0.3, 0.8, T)
    return World(size_xy=(6.0, 6.0), origin_xy=(-3.0, -3.0), obstacles=obstacles,
                 shelves=shelves, objects=objects, zones=zones)


def _brute_force(ref: CollisionChecker, conf: Configuration):
    """Every pair's distance of a checker whose scene holds every part, by Pinocchio on a
    GeometryModel of the checker's moving shapes and parts and its pairs (independent of the
    checker's narrow phase): pair index -> distance."""
    ref.clearance(conf)  # places its scene: every part of the world
    assert ref._scene_all
    geom = pin.GeometryModel()
    for g in ref._geom.geometryObjects:  # the robot's shapes, the held object's
        geom.addGeometryObject(pin.GeometryObject(g))
    n_moving = len(ref._geom.geometryObjects)
    for part in ref._parts:
        geom.addGeometryObject(pin.GeometryObject(part.name, 0, 0, part.T_world_part,
                                                  part.shape))
    for k, (i, j) in enumerate(zip(ref._pa, ref._pb, strict=True)):
        geom.addCollisionPair(pin.CollisionPair(int(i), int(j) + (n_moving if k < ref._n_world
                                                                   else 0)))
    data = pin.GeometryData(geom)
    pin.updateGeometryPlacements(ref.robot.model, conf.data, geom, data)
    return np.array([pin.computeDistance(geom, data, k).min_distance
                     for k in range(len(geom.collisionPairs))])


def _assert_same(ref, got, d_all, pairs, what):
    """``got`` is the brute-force minimum of ``pairs`` (of ``ref``): the same distance, and the
    same pair unless another is within the GJK tolerance of it."""
    d = d_all[pairs]
    k = int(np.argmin(d))
    assert got.distance == pytest.approx(d[k], abs=GJK), what
    ties = {ref._pair_names[p] for p, dp in zip(pairs, d, strict=True) if dp <= d[k] + GJK}
    assert got.pair in ties, (what, got.pair, ties)


def _full(robot, world):
    """The reference: a checker whose scene is the whole world."""
    return CollisionChecker(robot, world, scene_margin=np.inf)


def _check(checker, ref, robot, q, rng, what):
    conf = Configuration(robot, q)
    d_all = _brute_force(ref, conf)
    names, kinds = ref._pair_names, ref._kind_of
    for kind, c in checker.clearances(conf).items():
        pairs = np.array([k for k in range(len(names)) if kinds[k] == kind])
        _assert_same(ref, c, d_all, pairs, f"{what} {kind}")
    every = np.arange(len(names))
    _assert_same(ref, checker.clearance(conf), d_all, every, f"{what} all")
    for margin in (0.0, 0.01, float(rng.uniform(0.0, 0.2))):
        assert checker.is_clear(conf, margin) == bool(d_all.min() >= margin), what
    links = ["gripper_link", "elbow_flex_link", "base_link"]
    found = checker.link_clearances(conf, links)
    near = checker.link_clearances(conf, links, max_distance=0.3)
    for link in links:
        pairs = np.array([k for k in range(ref._n_world)
                          if names[k][0] == link and kinds[k] != "held"])
        _assert_same(ref, found[link], d_all, pairs, f"{what} link {link}")
        if d_all[pairs].min() <= 0.3 - GJK:
            _assert_same(ref, near[link], d_all, pairs, f"{what} link {link} within 0.3 m")
        elif d_all[pairs].min() > 0.3 + GJK:
            assert link not in near, what


def test_the_demo_world_many_configurations(robot):
    world = load(DEMO).world()
    checker, ref = CollisionChecker(robot, world), _full(robot, world)
    shelf = world.shelves["shelf_a"]
    rng = np.random.default_rng(7)
    for i in range(150):
        q = robot.random_configuration(rng)
        q = robot.with_base_pose(q, shelf.center_xy[0] + rng.uniform(-0.3, 0.3),
                                 shelf.center_xy[1] - rng.uniform(0.5, 0.9),
                                 np.pi / 2 + rng.uniform(-0.5, 0.5))
        _check(checker, ref, robot, q, rng, f"demo {i}")


def test_random_worlds_holding_and_not(robot):
    rng = np.random.default_rng(11)
    for w in range(6):
        world = _random_world(rng)
        checker, ref = CollisionChecker(robot, world), _full(robot, world)
        for i in range(25):
            q = robot.with_base_pose(robot.random_configuration(rng), *rng.uniform(-0.3, 0.3, 2),
                                     rng.uniform(-np.pi, np.pi))
            if i == 12:  # hold o0 where it is relative to the gripper now
                checker.attach_at("o0", Configuration(robot, q))
                ref.attach_at("o0", Configuration(robot, q))
                assert ref.n_pairs["held"] > 0
            _check(checker, ref, robot, q, rng, f"world {w} conf {i}")


def test_objects_moved_in_place_are_where_the_world_says(robot):
    rng = np.random.default_rng(3)
    world = _random_world(rng)
    checker, ref = CollisionChecker(robot, world), _full(robot, world)
    q = robot.with_base_pose(robot.pose("ready"), 0.0, 0.0, 0.0)
    conf = Configuration(robot, q)
    checker.clearance(conf)
    ref.clearance(conf)
    T_world_gripper = conf.frame_placement("gripper_link")
    world.set_object_pose("o1", T_world_gripper * pin.SE3(np.eye(3), np.array([0.3, 0, 0])))
    assert checker.sync()
    assert ref.sync()
    _check(checker, ref, robot, q, rng, "moved")
    assert checker.clearances(conf)["grip"].pair[1] == "o1"


def test_a_wrong_q_is_refused_naming_what_was_expected(robot):
    from wbc.errors import InvalidInputError

    checker = CollisionChecker(robot, load(DEMO).world())
    with pytest.raises(InvalidInputError, match="q must be"):
        checker.clearance(np.zeros(3))
    with pytest.raises(InvalidInputError, match="finite"):
        checker.is_clear(np.full(robot.model.nq, np.nan))


def test_a_big_world_costs_what_is_near(robot):
    """A hall of 2,000 stored boxes: along a drive through it the local scene holds a small
    part of the world, and every answer is still the whole world's."""
    rng = np.random.default_rng(5)
    objects = {}
    for k in range(2000):
        x, y = -20.0 + 0.5 * (k % 80), 0.9 + 0.5 * (k // 80) * (1 if k % 2 else -1)
        objects[f"b{k}"] = WorldObject(f"b{k}", "box", (0.06, 0.06, 0.16), 0.5, 0.6,
                                       pin.SE3(np.eye(3), np.array([x, y, 0.3 + 0.4 * (k % 3)])))
    world = World(size_xy=(44.0, 30.0), origin_xy=(-22.0, -15.0), objects=objects)
    checker, ref = CollisionChecker(robot, world), _full(robot, world)
    for i, x in enumerate(np.linspace(-19.0, 19.0, 12)):
        q = robot.with_base_pose(robot.random_configuration(rng), x, rng.uniform(-0.2, 0.2),
                                 rng.uniform(-np.pi, np.pi))
        _check(checker, ref, robot, q, rng, f"hall {i}")
        assert sum(checker.n_pairs.values()) < 0.1 * sum(ref.n_pairs.values())
    far = world.objects["b0"].T_world_object  # an object moved into the scene is seen
    T_world_gripper = Configuration(robot, q).frame_placement("gripper_link")
    world.set_object_pose("b0", T_world_gripper * pin.SE3(np.eye(3), np.array([0.2, 0, 0])))
    checker.sync()
    ref.sync()
    assert checker.clearances(q)["grip"].pair[1] == "b0"
    _check(checker, ref, robot, q, rng, "b0 brought in")
    assert far is not world.objects["b0"].T_world_object
