"""Collision models: named poses free of self-collision, the world's parts, the held object."""

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.collision import CollisionChecker, world_parts
from wbc.collision.allowed_pairs import generate_allowed_pairs
from wbc.configuration import Configuration
from wbc.robot import RobotDescriptionError
from wbc.scenario import load
from wbc.scenarios import __file__ as _scenarios_init

SCENARIOS = __import__("pathlib").Path(_scenarios_init).parent


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


@pytest.fixture(scope="module")
def world():
    return load(SCENARIOS / "warehouse_pick.yaml").world()


@pytest.mark.parametrize("pose", ["tuck", "ready", "home"])
def test_named_poses_are_self_collision_free_with_a_centimetre(robot, world, pose):
    checker = CollisionChecker(robot, world)
    conf = Configuration(robot, robot.with_base_pose(robot.pose(pose), 1.5, 1.5, 0.0))
    c = checker.clearance(conf, ("self",))
    assert c.distance >= 0.01, c.describe()
    assert checker.is_clear(conf, margin=0.01, kinds=("self",))


def test_the_allowed_pairs_are_the_generated_ones_minus_the_reviewed_removals(robot):
    generated = {(a, b) for a, b, _ in generate_allowed_pairs(robot, samples=2000, seed=0)}
    adjacent = {(a, b) for a, b, why in generate_allowed_pairs(robot, samples=1, seed=0)
                if why == "adjacent"}
    assert adjacent <= robot.allowed_collisions           # every adjacent pair is skipped
    assert robot.allowed_collisions <= generated          # nothing allowed that ever met
    # the tuck folds the upper arm in front of the torso column: that pair stays checked
    assert ("shoulder_lift_link", "torso_lift_link") not in robot.allowed_collisions


def test_a_self_collision_is_found_with_the_pair_named(robot, world):
    checker = CollisionChecker(robot, world)
    q = robot.pose("tuck")
    robot.set_joint(q, "shoulder_lift_joint", 1.518)   # fold further down onto the base
    robot.set_joint(q, "elbow_flex_joint", 2.25)
    robot.set_joint(q, "shoulder_pan_joint", 0.0)
    conf = Configuration(robot, q)
    c = conf.clearance(checker, ("self",))
    assert c.distance < 0.0 and c.kind == "self"
    assert not checker.is_clear(conf, kinds=("self",))


def test_world_parts_name_boards_panels_bins_obstacles_objects(world):
    names = [p.name for p in world_parts(world)]
    assert "shelf_a board@1.15" in names and "shelf_a back" in names
    assert "shelf_a side +y" in names and "bin_1 stand" in names
    assert sum(n.startswith("bin_1 wall") for n in names) == 4
    assert sum(n.startswith("obstacle") for n in names) == len(world.obstacles)
    assert names[-1] == "box_1"
    assert len(names) == 3 * (3 + 3) + 5 + 3 + 1


def test_an_arm_through_a_board_reports_the_board_and_its_depth(robot, world):
    """Base in front of shelf_a (open side -y), the arm straight out level with the top of
    the middle board: the arm is inside the board."""
    checker = CollisionChecker(robot, world)
    q = robot.with_base_pose(robot.pose("home"), 9.0, 6.75, np.pi / 2)
    conf = Configuration(robot, q)
    z_shoulder = conf.frame_placement("shoulder_lift_link").translation[2]
    robot.set_joint(q, "torso_lift_joint", 0.74 - (z_shoulder - 0.0))
    conf.update(q)
    c = conf.clearance(checker, ("world",))
    assert c.pair[1] == "shelf_a board@0.75"
    assert -0.07 < c.distance < -0.03  # a 5 cm arm across a 2 cm board: 6 cm to get out
    # the same arm 1.25 m back is clear of everything
    far = Configuration(robot, robot.with_base_pose(q, 9.0, 5.5, np.pi / 2))
    assert far.min_distance(checker, ("world",)) > 0.25


def test_the_held_object_follows_the_gripper_and_is_checked_against_the_world(robot, world):
    world = load(SCENARIOS / "warehouse_pick.yaml").world()
    checker = CollisionChecker(robot, world)
    q = robot.with_base_pose(robot.pose("ready"), 5.0, 2.0, 0.0)
    conf = Configuration(robot, q)
    T_world_ee = conf.frame_placement(robot.end_effector)
    T_world_box = pin.SE3(np.eye(3), T_world_ee.translation - np.array([0.0, 0.0, 0.2]))
    world.set_object_pose("box_1", T_world_box)
    checker.sync()
    checker.attach_at("box_1", conf)
    assert checker.held == "box_1" and "held" in checker.n_pairs
    # put the box (20 cm below the gripper) into bin_1's wall by moving the base next to it
    zone = world.zones["bin_1"]
    wall_top = zone.center[2] + zone.wall_height
    p_box = T_world_box.translation
    # move the base so that the box centre lands on the +x wall, 3 cm below its top
    target = np.array([zone.center[0] + 0.5 * zone.size[0] + 0.005, zone.center[1],
                       wall_top - 0.03 + 0.08])
    x, y, yaw = robot.base_pose(q)
    q2 = robot.with_base_pose(q, x + target[0] - p_box[0], y + target[1] - p_box[1], yaw)
    robot.set_joint(q2, "torso_lift_joint",
                    robot.get_joint(q, "torso_lift_joint") + target[2] - p_box[2])
    c = checker.clearance(Configuration(robot, q2), ("held",))
    assert c.pair == ("held box_1", "bin_1 wall +x") and c.distance < -0.02
    checker.detach()
    assert "held" not in checker.n_pairs


def test_bad_allowed_pairs_name_the_field(tmp_path):
    src = SCENARIOS.parent / "robots" / "fetch"
    import wbc.robot as robot_mod

    src = robot_mod.robots_dir() / "fetch"
    text = (src / "robot.yaml").read_text().replace("[base_link, bellows_link, adjacent]",
                                                     "[base_link, no_such_link, adjacent]")
    (tmp_path / "robot.yaml").write_text(text.replace("urdf: fetch.urdf",
                                                      f"urdf: {src / 'fetch.urdf'}"))
    with pytest.raises(RobotDescriptionError, match="collision.allowed_pairs.*no_such_link"):
        wbc.load_robot(tmp_path / "robot.yaml")
