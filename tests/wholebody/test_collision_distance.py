"""The collision-distance limit: its rows are the distance rates (finite differences), inactive
beyond the influence distance, and a QP step under it never closes a pair faster than allowed."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.collision import CollisionChecker
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.scenario import load
from wbc.scenarios import __file__ as _scenarios
from wbc.wholebody.limits.collision_distance import INACTIVE, CollisionDistanceLimit

SCENARIO = Path(_scenarios).parent / "warehouse_pick.yaml"


@pytest.fixture(scope="module")
def setup():
    robot = wbc.load_robot("fetch")
    world = load(SCENARIO).world()
    return robot, CollisionChecker(robot, world)


def _near_shelf(robot, rng):
    q = robot.random_configuration(rng, "arm")
    robot.set_joint(q, "torso_lift_joint", rng.uniform(0.0, 0.38))
    return robot.with_base_pose(q, 9.0 + rng.uniform(-0.2, 0.2), rng.uniform(6.75, 6.95),
                                np.pi / 2 + rng.uniform(-0.2, 0.2))


def test_rows_are_the_distance_rates(setup):
    robot, checker = setup
    limit = CollisionDistanceLimit(checker)
    assert "distance[gripper_link]" in limit.rows and "distance[base_link]" not in limit.rows
    rng = np.random.default_rng(4)
    checked = 0
    for _ in range(60):
        conf = Configuration(robot, _near_shelf(robot, rng))
        G, h = limit.inequalities(conf, 0.005)
        found = checker.link_clearances(conf, limit.links, ("world",))
        nu = rng.normal(size=conf.reduced.n) * 0.2
        dt = 1e-3  # GJK answers carry ~1e-6 m of noise: a smaller step drowns the rate in it
        q2 = pin.integrate(robot.model, conf.q, conf.S @ nu * dt)
        after = checker.link_clearances(Configuration(robot, q2), limit.links, ("world",))
        for row, link in enumerate(limit.links):
            c = found[link]
            if h[row] >= INACTIVE:
                assert c.distance > limit.influence and not G[row].any()
                continue
            if c.distance <= 0.002 or after[link].pair != c.pair:
                continue  # touching, or the closest pair changed: no smooth rate to compare
            d_dot = (after[link].distance - c.distance) / dt
            assert -G[row] @ nu == pytest.approx(d_dot, rel=0.05, abs=3e-3), link
            assert h[row] == pytest.approx(max(limit.gain * (c.distance - limit.safety),
                                               -limit.recovery_speed), abs=1e-4)
            checked += 1
    assert checked >= 20


def test_bad_parameters_are_named(setup):
    _, checker = setup
    with pytest.raises(InvalidInputError, match="influence"):
        CollisionDistanceLimit(checker, safety=0.1, influence=0.05)


def test_a_held_object_on_its_support_is_kept_from_closing_not_pushed_off():
    """Grasped where it rests on the board (inside the safety distance): its row forbids it
    to come closer (h = 0), it does not ask for a jump off the board at recovery speed."""
    robot = wbc.load_robot("fetch")
    world = load(SCENARIO).world()
    checker = CollisionChecker(robot, world)
    q = robot.with_base_pose(robot.pose("ready"), 9.0, 6.8, np.pi / 2)
    conf = Configuration(robot, q)
    T_world_box = world.objects["box_1"].T_world_object
    checker.attach("box_1", conf.frame_placement(robot.end_effector).actInv(T_world_box))
    limit = CollisionDistanceLimit(checker, ("held box_1",))
    G, h = limit.inequalities(conf, 0.005)
    c = checker.link_clearances(conf, limit.links, ("world",))["held box_1"]
    assert c.pair[1].startswith("shelf_a board") and abs(c.distance) < 1e-3 < limit.safety
    assert h[0] == 0.0 and np.linalg.norm(G[0]) > 0.1
