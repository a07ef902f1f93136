"""A straight gripper path followed by the arm's joints (differential IK): on the path at every
sample and between them, at rest at both ends, with continuous joint accelerations."""

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.configuration import Configuration
from wbc.planning.cartesian import GripperPath
from wbc.planning.path_tracking import PathTrackingError, joint_trajectory_along
from wbc.task import targets


@pytest.fixture(scope="module")
def setup():
    robot = wbc.load_robot("fetch")
    q = robot.with_base_pose(robot.pose("ready"), 1.0, 2.0, 0.3)
    robot.set_joint(q, "torso_lift_joint", 0.2)
    T_a = Configuration(robot, q).frame_placement(robot.end_effector)
    return robot, q, T_a


def test_the_joints_follow_a_straight_line_smoothly(setup):
    robot, q, T_a = setup
    T_b = targets.offset(T_a, [0.15, 0.0, 0.05])
    path = GripperPath.line(T_a, T_b, speed=0.15, t0=1.0)
    joints = robot.tracked_joints
    traj = joint_trajectory_along(robot, q, joints, robot.groups["arm"].joints,
                                  robot.end_effector, path)
    assert traj.t0 == pytest.approx(1.0) and traj.t_end == pytest.approx(path.t_end)
    t = np.linspace(path.t0, path.t_end, 301)
    qs, vs, a_s = traj.sample(t)
    conf = Configuration(robot, q)
    for tk, row in zip(t, qs, strict=True):
        qk = np.array(q)
        for j, value in zip(joints, row, strict=True):
            robot.set_joint(qk, j, float(value))
        conf.update(qk)
        e = pin.log6(path.pose(tk).actInv(conf.frame_placement(robot.end_effector))).vector
        assert np.linalg.norm(e[:3]) < 2e-4 and np.linalg.norm(e[3:]) < 2e-3  # on the path
    # The torso and the head (not in the chain) stay; the ends are at rest.
    k = joints.index("torso_lift_joint")
    assert np.ptp(qs[:, k]) < 1e-12
    for end in (path.t0, path.t_end):
        _, v, a = traj.sample(end)
        assert np.abs(v).max() < 1e-9 and np.abs(a).max() < 1e-6
    # Velocity is the derivative of position and the acceleration is continuous (no via
    # point where it drops to zero: it follows the path's quintic time scaling).
    h = 1e-6
    dq = (traj.sample(t[1:-1] + h)[0] - traj.sample(t[1:-1] - h)[0]) / (2 * h)
    np.testing.assert_allclose(dq, vs[1:-1], atol=1e-6)
    fine = np.arange(path.t0, path.t_end, 1e-3)
    acc = traj.sample(fine)[2]
    assert np.abs(np.diff(acc, axis=0)).max() < 0.02  # [rad/s^2] per ms: no jump
    # No oscillation: each joint's acceleration changes sign a few times, not at every sample.
    for col in range(acc.shape[1]):
        big = acc[np.abs(acc[:, col]) > 0.05 * max(np.abs(acc[:, col]).max(), 1e-9), col]
        assert np.count_nonzero(np.diff(np.sign(big))) <= 4


def test_a_path_out_of_reach_is_refused_naming_where(setup):
    robot, q, T_a = setup
    T_far = targets.offset(T_a, [1.0, 0.0, 0.0])
    path = GripperPath.line(T_a, T_far, speed=0.2)
    with pytest.raises(PathTrackingError) as err:
        joint_trajectory_along(robot, q, robot.tracked_joints, robot.groups["arm"].joints,
                               robot.end_effector, path)
    assert 0.0 < err.value.s < 1.0 and "s = " in str(err.value)
