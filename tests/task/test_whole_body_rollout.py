"""The pre-check of whole-body motions by a rollout of the QP itself: straight gripper motions
that no differential IK of the arm (or torso and arm) follows are checked before they run."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.collision import KINDS, CollisionChecker
from wbc.collision.replay import robot_steps
from wbc.configuration import Configuration
from wbc.control.build import build_controller
from wbc.planning.cartesian import GripperPath
from wbc.planning.path_tracking import PathTrackingError, joint_trajectory_along
from wbc.references import BaseReference, FrameReference, JointReference
from wbc.scenario import load
from wbc.state import State
from wbc.task import motion_check, targets
from wbc.task.context import StaticWorld, TaskContext
from wbc.wholebody.rollout import WholeBodyRollout

SCENARIO = Path(__file__).resolve().parents[2] / "scenarios" / "warehouse_pick_whole_body.yaml"
BASE = (9.0, 6.4, np.pi / 2)  # 0.95 m before shelf_a's open face (y = 7.35), facing it
REACH = 0.45  # [m] straight into the shelf: beyond the arm's reach from BASE


def _context(z: float, collision_avoidance: bool = True):
    """A whole-body task context (the scenario's QP options) with the gripper 0.2 m before
    shelf_a's face at height z [m], the torso at 0.3 m, nothing on the shelves."""
    scenario = load(SCENARIO)
    world = scenario.world()
    world.objects.clear()
    robot = wbc.load_robot("fetch")
    q = robot.with_base_pose(robot.pose("ready"), *BASE)
    robot.set_joint(q, "torso_lift_joint", 0.3)
    joints = robot.tracked_joints
    arm_ref = JointReference(joints, np.array([robot.get_joint(q, j) for j in joints]))
    base_ref = BaseReference(np.array(BASE))
    checker = CollisionChecker(robot, world)
    ee_ref = FrameReference()
    options = replace(scenario.control.whole_body, collision_avoidance=collision_avoidance)
    controller = build_controller(robot, arm_ref, base_ref, None, arm="whole_body",
                                  rate_hz=scenario.control.rate_hz, whole_body=options,
                                  ee_ref=ee_ref, collision=checker).arm
    ctx = TaskContext(robot=robot, scenario=scenario, env=StaticWorld(world), grid=None,
                      arm_joints=joints, arm_ref=arm_ref, base_ref=base_ref, gripper=None,
                      rng=np.random.default_rng(7), conf=Configuration(robot, q),
                      state=State(0.0, q, np.zeros(robot.nv)), collision=checker,
                      ee_ref=ee_ref, rollout=WholeBodyRollout(controller))
    start = ctx.solve_ik(targets.grasp_frame(np.array([9.0, 7.15, z]), np.array([0.0, 1.0])))
    assert start.success
    goal = ctx.chain_goal(start.q)
    q_ref = np.array([goal.get(j, v) for j, v in zip(joints, arm_ref.q_final, strict=True)])
    arm_ref.hold(q_ref)
    ctx.observe(State(0.0, ctx.q_plan(q_ref), np.zeros(robot.nv)))
    return ctx


def _into_the_shelf(ctx) -> pin.SE3:
    T0 = ctx.T_world(ctx.robot.end_effector)
    return pin.SE3(T0.rotation, T0.translation + np.array([0.0, REACH, 0.0]))


def _old_predictions_fail(ctx, T_target: pin.SE3) -> None:
    """Neither the arm's nor the torso and arm's differential IK follows the line: the old
    pre-check left such a motion to the QP's dampers, unchecked."""
    robot = ctx.robot
    path = GripperPath.line(ctx.T_world(robot.end_effector), T_target, 0.25, t0=0.0)
    chain = tuple(robot.groups["arm"].joints)
    for moving in (chain, ("torso_lift_joint", *chain)):
        with pytest.raises(PathTrackingError):
            joint_trajectory_along(robot, np.array(ctx.state.q), ctx.arm_joints, moving,
                                   robot.end_effector, path)


def test_a_reach_only_the_whole_body_qp_can_follow_is_checked_and_passes():
    """0.45 m into the shelf between its boards: the base must drive; the rollout follows the
    line (the base on the way in) and every predicted configuration is clear."""
    ctx = _context(z=0.95)
    T_target = _into_the_shelf(ctx)
    _old_predictions_fail(ctx, T_target)
    path = ctx.straight_motion(0.0, T_target, 0.25, label="inside", settle=0.25)
    assert isinstance(path, GripperPath) and ctx.ee_ref.path is path
    assert any("rollout" in text and "collision free" in text for _, text in ctx.events)
    pred = ctx.rollout.predict(ctx.state.q, 0.0, path.t_end + 0.25, path)
    assert pred.position_error.max() < 0.002
    assert pred.q[-1][1] - pred.q[0][1] > 0.3  # the base drove toward the shelf
    clear = [ctx.collision.clearance(q).distance for q in pred.q[::5]]
    assert min(clear) > 0.0


def test_the_rollout_names_the_board_the_old_predictions_missed():
    """The same reach at the 0.75 m board's height: the old predictions could not say; the
    rollout's distance dampers hold the fingers off the board, far off the path, and the
    motion is refused naming the board (a blocked motion: the pick tries another placement)."""
    ctx = _context(z=0.74)
    T_target = _into_the_shelf(ctx)
    _old_predictions_fail(ctx, T_target)
    why = ctx.straight_motion(0.0, T_target, 0.25, label="inside", settle=0.25)
    assert isinstance(why, str)
    assert "shelf_a board@0.75 blocks the" in why and "rollout" in why, why
    assert ctx.ee_ref.path is None  # nothing handed to the controller


def test_without_dampers_the_rollout_runs_into_the_board_and_the_check_catches_it():
    ctx = _context(z=0.74, collision_avoidance=False)
    why = ctx.straight_motion(0.0, _into_the_shelf(ctx), 0.25, label="inside", settle=0.25)
    assert isinstance(why, str)
    assert why.startswith("no collision-free straight motion to the inside pose: "
                          "shelf_a board@0.75 blocks the"), why
    assert ctx.ee_ref.path is None


class _Recording:
    """The real checker, every checked configuration recorded."""

    def __init__(self, checker):
        self.checker, self.q = checker, []

    def colliding(self, conf, margin=0.0, kinds=KINDS):
        self.q.append(np.array(conf.q))
        return self.checker.colliding(conf, margin, kinds)


def test_a_rollout_is_checked_at_a_centimetre_and_a_degree():
    """Three configurations far apart (the base driving and turning, the arm swinging) and
    many close together: the checked samples are <= 1 cm / 1 deg apart, ends included."""
    robot = wbc.load_robot("fetch")
    world = load(SCENARIO).world()
    q0 = robot.with_base_pose(robot.pose("ready"), 2.0, 2.0, 0.0)
    q1 = robot.with_base_pose(robot.pose("ready"), 2.3, 2.1, 0.3)
    q2 = robot.with_base_pose(robot.pose("ready"), 2.3, 2.1, 0.3)
    robot.set_joint(q2, "shoulder_pan_joint", robot.get_joint(q2, "shoulder_pan_joint") + 0.4)
    fine = np.array([pin.interpolate(robot.model, q1, q2, u) for u in np.linspace(0, 1, 400)])
    q = np.vstack([q0, fine])
    t = np.arange(len(q)) * 0.005
    rec = _Recording(CollisionChecker(robot, world))
    assert motion_check.first_collision_along(rec, robot, t, q) is None
    checked = np.array(rec.q)
    assert np.allclose(checked[0], q0) and np.allclose(checked[-1], q2)
    point, _, angle = robot_steps(robot, checked)
    assert point.max() <= motion_check.STEP_M * (1 + 1e-6)
    assert angle.max() <= motion_check.STEP_RAD * (1 + 1e-6)
    total = robot_steps(robot, q)[0].sum()
    assert len(checked) <= total / motion_check.STEP_M + len(q) // 100 + 3  # not every tick
