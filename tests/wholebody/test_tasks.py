"""Whole-body tasks: Jacobians by finite differences, feed-forward, fulfilled tasks ask nothing."""

import numpy as np
import pinocchio as pin
import pytest
from wholebody_fd import EPS, FD_ATOL, moved, random_conf

from wbc.errors import InvalidInputError, UnknownNameError
from wbc.wholebody.tasks import BaseTask, FrameTask, JointCenteringTask, PostureTask


def _tasks(robot, conf, rng):
    frame = FrameTask("gripper_link")
    T = conf.frame_placement("gripper_link")
    frame.set_target(T * pin.exp6(rng.normal(scale=0.3, size=6)))
    base = BaseTask(robot)
    base.set_target(conf.base_pose() + rng.normal(scale=0.5, size=3))
    posture = PostureTask(robot)
    posture.set_target(robot.pose("ready")[[robot.joint_q(j).start for j in posture.joints]])
    return [frame, base, posture, JointCenteringTask(robot)]


def test_every_task_jacobian_matches_finite_differences(robot):
    rng = np.random.default_rng(11)
    for _ in range(8):
        conf = random_conf(robot, rng)
        for task in _tasks(robot, conf, rng):
            nu = rng.normal(size=conf.reduced.n)
            J = task.jacobian(conf)
            assert J.shape == (len(task.error(conf)), conf.reduced.n)
            de = (task.error(moved(conf, nu)) - task.error(conf)) / EPS
            np.testing.assert_allclose(J @ nu, de, atol=FD_ATOL, err_msg=type(task).__name__)


def test_frame_task_feedforward_follows_a_moving_target(robot):
    """de/dt = J nu - f when the target moves with its twist: J nu = f keeps e constant."""
    rng = np.random.default_rng(5)
    for _ in range(5):
        conf = random_conf(robot, rng)
        task = FrameTask("gripper_link")
        T_t = conf.frame_placement("gripper_link") * pin.exp6(rng.normal(scale=0.2, size=6))
        twist = rng.normal(size=6)  # world axes at the target's origin
        task.set_target(T_t, twist)
        nu = rng.normal(size=conf.reduced.n)
        e0, J, f = task.error(conf), task.jacobian(conf), task.feedforward(conf)
        # the target after EPS: translate by v dt, rotate by w dt about its origin (world axes)
        T_next = pin.SE3(pin.exp3(twist[3:] * EPS) @ T_t.rotation,
                         T_t.translation + twist[:3] * EPS)
        task.set_target(T_next, twist)
        de = (task.error(moved(conf, nu)) - e0) / EPS
        np.testing.assert_allclose(de, J @ nu - f, atol=FD_ATOL)


def test_base_task_feedforward_is_the_target_rates(robot):
    rng = np.random.default_rng(2)
    conf = random_conf(robot, rng)
    task = BaseTask(robot)
    pose = conf.base_pose()
    task.set_target_from_twist(pose, 0.4, -0.3)
    np.testing.assert_allclose(task.feedforward(conf),
                               [0.4 * np.cos(pose[2]), 0.4 * np.sin(pose[2]), -0.3])
    np.testing.assert_allclose(task.error(conf), 0.0, atol=1e-12)


def test_a_fulfilled_task_asks_for_zero_velocity(robot):
    """At the target (static), every task's least-squares term is zero, so is its solution."""
    rng = np.random.default_rng(4)
    conf = random_conf(robot, rng)
    frame = FrameTask("gripper_link")
    frame.set_target_from_configuration(conf)
    base = BaseTask(robot)
    base.set_target(conf.base_pose())
    posture = PostureTask(robot)
    posture.set_target_from_configuration(conf)
    for task in (frame, base, posture):
        A, b = task.residual(conf)
        np.testing.assert_allclose(b, 0.0, atol=1e-12)
        nu = np.linalg.solve(A.T @ A + 1e-6 * np.eye(A.shape[1]), A.T @ b)
        np.testing.assert_allclose(nu, 0.0, atol=1e-12)


def test_a_task_with_an_error_asks_for_motion_that_reduces_it(robot):
    rng = np.random.default_rng(8)
    conf = random_conf(robot, rng)
    task = FrameTask("gripper_link", gain=5.0)
    task.set_target(conf.frame_placement("gripper_link") * pin.exp6(0.05 * np.ones(6)))
    A, b = task.residual(conf)
    nu = np.linalg.lstsq(A, b, rcond=None)[0]
    e = task.error(conf)
    de = task.jacobian(conf) @ nu
    np.testing.assert_allclose(de, -5.0 * e, atol=1e-9)  # full rank arm: exact


def test_joint_centering_is_zero_in_the_middle_and_one_at_a_limit(robot):
    task = JointCenteringTask(robot)
    assert "upperarm_roll_joint" not in task.joints  # continuous: no middle
    lo, hi = robot.position_limits
    q = robot.neutral()
    for j in task.joints:
        i = robot.joint_q(j).start
        q[i] = 0.5 * (lo[i] + hi[i])
    from wbc.configuration import Configuration
    np.testing.assert_allclose(task.error(Configuration(robot, q)), 0.0, atol=1e-12)
    i = robot.joint_q("elbow_flex_joint").start
    q[i] = hi[i]
    e = task.error(Configuration(robot, q))
    assert e[task.joints.index("elbow_flex_joint")] == pytest.approx(1.0)


def test_bad_gains_weights_and_names_are_refused(robot):
    with pytest.raises(InvalidInputError, match="gain"):
        FrameTask("gripper_link", gain=-1.0)
    with pytest.raises(InvalidInputError, match="weight"):
        PostureTask(robot, weight=np.nan)
    with pytest.raises(UnknownNameError, match="valid joints"):
        PostureTask(robot, joints=["elbow"])
    with pytest.raises(InvalidInputError, match="no target"):
        FrameTask("gripper_link").error(random_conf(robot, np.random.default_rng(0)))
