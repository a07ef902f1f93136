"""place_base: the answer reaches the target within the joint limits with margin, from a free
footprint, without collision; the same seed gives the same answer; an unreachable target fails
saying why."""

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from wbc import scenario
from wbc.collision import CollisionChecker
from wbc.configuration import Configuration
from wbc.planning.placement import NO_GRIP, NoPlacementError, PlacementOptions, place_base
from wbc.planning.world_grid import grid_from_world
from wbc.robot import load_robot
from wbc.task import targets

DEMO = Path(__file__).resolve().parents[2] / "scenarios" / "warehouse_pick.yaml"
PRE, LIFT, RETREAT = 0.15, 0.05, 0.15  # [m] robots/fetch/robot.yaml manipulation


def _along(dx, dz=0.0):
    return pin.SE3(np.eye(3), np.array([dx, 0.0, dz]))


@pytest.fixture(scope="module")
def setup():
    s = scenario.load(DEMO)
    robot = load_robot("fetch")
    world = s.world()
    grid = grid_from_world(world, s.map.resolution, s.map.file)
    inflated = grid.inflate(robot.mobile_base().footprint_radius + s.planner.inflation)
    checker = CollisionChecker(robot, world)
    q_rest = robot.with_base_pose(robot.pose("tuck"), *s.robot.start)
    return robot, world, inflated, checker, q_rest, s


def _grasp(world, z=None):
    obj = world.objects["box_1"]
    shelf = world.shelves["shelf_a"]
    p = np.array(obj.T_world_object.translation)
    if z is not None:
        p[2] = z
    return targets.grasp_frame(p, -np.array([np.cos(shelf.yaw), np.sin(shelf.yaw)]))


def _place(setup, T, seed=0, **kw):
    robot, _, inflated, checker, q_rest, s = setup
    return place_base(robot, T, inflated, checker, before=(_along(-PRE),),
                      after=(_along(0.0, LIFT), _along(-RETREAT, LIFT)), q_rest=q_rest,
                      p_world_from=np.array(s.robot.start[:2]), seed=seed, **kw)


@pytest.mark.parametrize("board", [0.35, 0.75, 1.15])
def test_the_answer_reaches_within_limits_from_a_free_footprint_without_collision(setup, board):
    robot, world, inflated, checker, _, _ = setup
    T = _grasp(world, z=board + 0.08)
    pl = _place(setup, T)
    # the base pose: free on the inflated grid, its clearance as scored
    assert inflated.is_free_world(pl.pose[:2])
    ix, iy = inflated.world_to_cell(pl.pose[:2])
    assert pl.score.clearance_m == pytest.approx(inflated.distance_field()[iy, ix])
    assert np.allclose(robot.base_pose(pl.q), pl.pose)
    # the gripper at the target
    conf = Configuration(robot, pl.q)
    err = pin.log6(T.actInv(conf.frame_placement(robot.end_effector))).vector
    assert np.linalg.norm(err[:3]) < 1e-3 and np.linalg.norm(err[3:]) < 1e-3
    # every pose of the path: the same base and torso, within the limits with the margin
    lo, hi = robot.position_limits
    chain = ["torso_lift_joint", *robot.groups["arm"].joints]
    margins = []
    for q in pl.q_path:
        assert np.allclose(robot.base_pose(q), pl.pose)
        assert robot.get_joint(q, "torso_lift_joint") == pytest.approx(pl.torso)
        for j in chain:
            i = robot.joint_q(j).start
            if np.isfinite(lo[i]):
                margins.append(min(q[i] - lo[i], hi[i] - q[i]) / (hi[i] - lo[i]))
    assert min(margins) == pytest.approx(pl.score.joint_margin)
    assert pl.score.joint_margin >= PlacementOptions().min_joint_margin
    # collision free: the pre-grasp against everything, the grasp, lift, retreat with the
    # gripper allowed to touch the box it grasps
    margin = PlacementOptions().collision_margin - 1e-9
    assert checker.colliding(pl.q_path[0], margin) is None
    for q in pl.q_path[1:]:
        assert checker.colliding(q, margin, NO_GRIP) is None
    # the path's poses where they should be: pre-grasp back along x, lift up, retreat back
    for q, T_way in zip(pl.q_path, [_along(-PRE), _along(0.0), _along(0.0, LIFT),
                                    _along(-RETREAT, LIFT)], strict=True):
        p = Configuration(robot, q).frame_placement(robot.end_effector).translation
        assert np.allclose(p, (T * T_way).translation, atol=1e-3)
    assert pl.candidates == len(PlacementOptions().distances) * 5 * 3


def test_the_same_seed_gives_the_same_answer(setup):
    _, world, *_ = setup
    T = _grasp(world)
    a, b = _place(setup, T, seed=7), _place(setup, T, seed=7)
    assert np.array_equal(a.pose, b.pose) and np.array_equal(a.q, b.q)
    assert a.score == b.score and a.rejected == b.rejected


def test_a_place_above_a_bin_turns_the_approach_towards_the_base(setup):
    robot, world, inflated, checker, q_rest, _ = setup
    zone = world.zones["bin_1"]
    p = np.array([zone.center[0], zone.center[1], zone.center[2] + zone.wall_height + 0.13])
    T = targets.grasp_frame(p, np.array([1.0, 0.0]))
    pl = place_base(robot, T, inflated, checker, before=(_along(-PRE),),
                    after=(_along(-0.20),), yaw_free=True, q_rest=q_rest, seed=0)
    d = p[:2] - pl.pose[:2]
    x = pl.T_world_gripper.rotation[:2, 0]
    assert np.allclose(x, d / np.linalg.norm(d), atol=1e-9)  # approach from the base
    assert np.allclose(pl.T_world_gripper.translation, p)
    conf = Configuration(robot, pl.q)
    assert np.allclose(conf.frame_placement(robot.end_effector).translation, p, atol=1e-3)


def test_a_target_nobody_reaches_fails_saying_why(setup):
    _, world, *_ = setup
    T = _grasp(world, z=2.6)  # far above the top of the shelf and of the arm's reach
    with pytest.raises(NoPlacementError) as info:
        _place(setup, T)
    text = str(info.value)
    assert text.startswith("no base placement reaches the gripper pose at (9.00, 7.45, 2.60) m")
    assert "of 180 candidate base poses, 180 beyond the arm's reach" in text
    assert info.value.counts == {"beyond the arm's reach": 180}
    assert isinstance(info.value, ValueError)  # a task state reports it as a failure


def test_a_target_behind_a_wall_fails_naming_what_blocks(setup):
    """Inside the shelf's side panel region: reachable in principle, blocked by the shelf."""
    _, world, *_ = setup
    shelf = world.shelves["shelf_a"]
    p = np.array([shelf.center_xy[0], shelf.center_xy[1], 0.3])  # behind a board, low
    T = targets.grasp_frame(p, -np.array([np.cos(shelf.yaw), np.sin(shelf.yaw)]))
    with pytest.raises(NoPlacementError) as info:
        _place(setup, T)
    assert "blocks the" in str(info.value)
    assert sum(info.value.counts.values()) == 180
