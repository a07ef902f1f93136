"""Collision-aware arm motions of the task: direct motions checked, free ones planned around
obstacles, blocked straight motions fail naming the blocking part."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin

import wbc
from wbc.collision import CollisionChecker
from wbc.configuration import Configuration
from wbc.planning.quintic import JointTrajectory
from wbc.references import BaseReference, JointReference
from wbc.scenario import load
from wbc.scenarios import __file__ as _scenarios
from wbc.state import State
from wbc.task import motion_check, targets
from wbc.task.context import StaticWorld, TaskContext

SCENARIO = Path(_scenarios).parent / "warehouse_pick.yaml"
BASE = (9.0, 6.8, np.pi / 2)  # in front of shelf_a (open side -y, front face at y = 7.35)


def _context(world, torso=0.3):
    robot = wbc.load_robot("fetch")
    scenario = load(SCENARIO)
    q = robot.with_base_pose(robot.pose("ready"), *BASE)
    robot.set_joint(q, "torso_lift_joint", torso)
    joints = robot.tracked_joints
    arm_ref = JointReference(joints, np.array([robot.get_joint(q, j) for j in joints]))
    return TaskContext(robot=robot, scenario=scenario, env=StaticWorld(world), grid=None,
                       arm_joints=joints, arm_ref=arm_ref, base_ref=BaseReference(np.array(BASE)),
                       gripper=None, rng=np.random.default_rng(7), conf=Configuration(robot, q),
                       state=State(0.0, q, np.zeros(robot.nv)),
                       collision=CollisionChecker(robot, world))


def _hold_at(ctx, q_chain):
    """Make the arm reference (and the observed state) sit at an arm-chain answer."""
    goal = ctx.chain_goal(q_chain)
    q_ref = ctx.arm_ref.q_final
    for k, j in enumerate(ctx.arm_joints):
        q_ref[k] = goal.get(j, q_ref[k])
    ctx.arm_ref.set(JointTrajectory.quintic(ctx.arm_joints, q_ref, q_ref, 1.0, 1.0))
    q = ctx.q_plan(q_ref)
    ctx.observe(State(0.0, q, np.zeros(ctx.robot.nv)))


def test_a_target_below_a_board_is_reached_around_it():
    """Gripper inside shelf_a above its 0.75 m board -> below it: the direct joint motion
    passes through the board; the planned one is clear all along at 1 deg / 1 cm."""
    world = load(SCENARIO).world()
    world.objects.clear()
    ctx = _context(world)
    approach = np.array([0.0, 1.0])
    above = ctx.solve_ik(targets.grasp_frame(np.array([9.0, 7.45, 0.92]), approach))
    below = ctx.solve_ik(targets.grasp_frame(np.array([9.0, 7.45, 0.55]), approach))
    assert above.success and below.success
    _hold_at(ctx, above.q)
    goal = ctx.chain_goal(below.q)
    q0 = ctx.arm_ref.q_final
    q1 = np.array([goal.get(j, q0[k]) for k, j in enumerate(ctx.arm_joints)])
    v, a = ctx.arm_limits(0.8)
    direct = JointTrajectory.quintic(ctx.arm_joints, q0, q1, v, a)
    hit = motion_check.first_collision(ctx.collision, ctx.q_plan, ctx.robot, direct)
    assert hit is not None and hit[1].pair[1].startswith("shelf_a")
    assert ctx.move_joints(0.0, goal, label="below") is None
    planned = ctx.arm_ref.trajectory
    assert planned is not direct and np.allclose(planned.sample(planned.t_end)[0], q1)
    assert motion_check.first_collision(ctx.collision, ctx.q_plan, ctx.robot, planned) is None
    times = motion_check.sample_times(ctx.robot, planned)
    clear = [ctx.collision.clearance(ctx.q_plan(q)).distance
             for q in planned.sample(times)[0]]
    assert min(clear) > -motion_check.PENETRATION_TOLERANCE
    assert any("planned around" in text for _, text in ctx.events)


def test_samples_of_a_motion_are_at_most_a_degree_and_a_centimetre_apart():
    robot = wbc.load_robot("fetch")
    joints = robot.tracked_joints
    q0 = np.array([robot.get_joint(robot.pose("tuck"), j) for j in joints])
    q1 = np.array([robot.get_joint(robot.pose("ready"), j) for j in joints])
    traj = JointTrajectory.quintic(joints, q0, q1, 1.0, 2.0)
    q = traj.sample(motion_check.sample_times(robot, traj))[0]
    dq = np.abs(np.diff(q, axis=0))
    assert dq.max() <= np.deg2rad(1.0) + 1e-9
    conf = Configuration(robot, robot.pose("tuck"))
    p = []
    for row in q:
        conf.update(robot.configuration(dict(zip(joints, row, strict=True))))
        p.append(conf.frame_placement("gripper_link").translation)
    assert np.max(np.linalg.norm(np.diff(p, axis=0), axis=1)) <= 0.01


def test_a_shelf_too_tight_for_the_wrist_fails_naming_the_board():
    """Boards 7 cm apart (5 cm between them): a 4 cm box fits, the 6 cm palm does not. The
    approach fails and the reason names the board that blocks it."""
    world = load(SCENARIO).world()
    tight = replace(world.shelves["shelf_a"], boards=(0.35, 0.75, 0.82))
    world.shelves["shelf_a"] = tight
    world.set_object_pose("box_1", pin.SE3(np.eye(3), np.array([9.0, 7.45, 0.77])))
    world.objects["box_1"] = replace(world.objects["box_1"], size=(0.04, 0.04, 0.04))
    ctx = _context(world, torso=0.3)
    approach = np.array([0.0, 1.0])
    T_grasp = targets.grasp_frame(world.objects["box_1"].T_world_object.translation, approach)
    T_pre = targets.offset(T_grasp, [-0.25, 0.0, 0.0])
    pre = ctx.solve_ik(T_pre)
    assert pre.success
    _hold_at(ctx, pre.q)
    reason = ctx.straight_motion(0.0, T_grasp, 0.15, label="grasp")
    assert isinstance(reason, str)
    assert "blocks the" in reason and ("shelf_a board@0.82" in reason
                                      or "shelf_a board@0.75" in reason), reason


def test_ready_to_tuck_brushes_the_torso_directly_and_is_planned_around_it():
    """Straight in joint space, ready -> tuck sweeps a finger through the torso column; the
    planned motion is free of self-collision at every 1 deg / 1 cm sample."""
    world = load(SCENARIO).world()
    ctx = _context(world)
    ctx.base_ref = BaseReference(np.array([1.5, 1.5, 0.0]))
    ctx.observe(State(0.0, ctx.robot.with_base_pose(ctx.state.q, 1.5, 1.5, 0.0),
                      np.zeros(ctx.robot.nv)))
    q0 = ctx.arm_ref.q_final
    goal = dict(ctx.robot.poses["tuck"])
    q1 = np.array([goal.get(j, q0[k]) for k, j in enumerate(ctx.arm_joints)])
    v, a = ctx.arm_limits(0.8)
    direct = JointTrajectory.quintic(ctx.arm_joints, q0, q1, v, a)
    hit = motion_check.first_collision(ctx.collision, ctx.q_plan, ctx.robot, direct)
    assert hit is not None and hit[1].kind == "self" and "torso_lift_link" in hit[1].pair
    assert ctx.move_joints(0.0, goal, label="tuck") is None
    planned = ctx.arm_ref.trajectory
    assert motion_check.first_collision(ctx.collision, ctx.q_plan, ctx.robot, planned) is None
    assert np.allclose(planned.sample(planned.t_end)[0], q1)
