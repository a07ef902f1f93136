"""Configuration: FK once per q, frame poses and Jacobians in nu, checked by finite differences."""

import pickle

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError, UnknownNameError


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


def _random_q(robot, rng):
    q = robot.random_configuration(rng)
    return robot.with_base_pose(q, *rng.uniform(-3.0, 3.0, 2), rng.uniform(-np.pi, np.pi))


@pytest.mark.parametrize("frame", ["gripper_link", "torso_lift_link", "head_camera_link"])
def test_jacobian_in_nu_matches_finite_differences_of_the_pose(robot, frame):
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = _random_q(robot, rng)
        conf = Configuration(robot, q)
        J_nu = conf.frame_jacobian_nu(frame)  # LOCAL_WORLD_ALIGNED: (linear, angular)
        assert J_nu.shape == (6, conf.reduced.n)
        nu = rng.normal(size=conf.reduced.n)
        eps = 1e-6
        T0 = conf.frame_placement(frame)
        T1 = Configuration(robot, pin.integrate(robot.model, q, conf.S @ nu * eps)
                           ).frame_placement(frame)
        lin = (T1.translation - T0.translation) / eps
        ang = pin.log3(T1.rotation @ T0.rotation.T) / eps  # world-axes rotation rate
        np.testing.assert_allclose(J_nu @ nu, np.r_[lin, ang], atol=2e-5)


def test_base_columns_cannot_move_the_wheels_contact_line_sideways(robot):
    rng = np.random.default_rng(5)
    conf = Configuration(robot, _random_q(robot, rng))
    J_base = conf.frame_jacobian_nu("base_link", pin.ReferenceFrame.LOCAL)
    # Any nu: base_link's velocity along its own y is -d omega (rows: linear x, y, z), so the
    # contact line d ahead of it does not slide.
    d = robot.base.axle_offset
    assert d > 1e-3
    np.testing.assert_allclose(J_base[1, :2], [0.0, -d], atol=1e-12)
    assert np.abs(J_base[1, 2:]).max() < 1e-12
    np.testing.assert_allclose(J_base[0, :2], [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(J_base[5, :2], [0.0, 1.0], atol=1e-12)


def test_poses_agree_with_pinocchio_and_transform_is_relative(robot):
    rng = np.random.default_rng(1)
    q = _random_q(robot, rng)
    conf = Configuration(robot, q)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    for frame in ("gripper_link", "shoulder_pan_link", "base_link"):
        T = conf.frame_placement(frame)
        np.testing.assert_allclose(T.homogeneous,
                                   data.oMf[robot.model.getFrameId(frame)].homogeneous,
                                   atol=1e-14)
    T_torso_gripper = conf.transform("torso_lift_link", "gripper_link")
    np.testing.assert_allclose(
        (conf.frame_placement("torso_lift_link") * T_torso_gripper).homogeneous,
        conf.frame_placement("gripper_link").homogeneous, atol=1e-14)


def test_update_moves_every_answer_and_q_is_read_only(robot):
    conf = Configuration(robot, robot.pose("tuck"))
    T_tuck = conf.frame_placement("gripper_link")
    J_tuck = conf.frame_jacobian("gripper_link")
    with pytest.raises(ValueError):
        conf.q[0] = 1.0
    returned = conf.frame_placement("gripper_link")
    returned.translation = np.zeros(3)  # a copy: the cache is not touched
    assert np.allclose(conf.frame_placement("gripper_link").translation, T_tuck.translation)
    conf.update(robot.pose("ready"))
    ready = Configuration(robot, robot.pose("ready"))
    np.testing.assert_allclose(conf.frame_placement("gripper_link").homogeneous,
                               ready.frame_placement("gripper_link").homogeneous)
    assert not np.allclose(conf.frame_placement("gripper_link").translation, T_tuck.translation)
    assert not np.allclose(conf.frame_jacobian("gripper_link"), J_tuck)


def test_pickles_for_worker_processes(robot):
    conf = Configuration(robot, robot.pose("ready"), np.ones(robot.nv))
    clone = pickle.loads(pickle.dumps(conf))
    np.testing.assert_array_equal(clone.q, conf.q)
    np.testing.assert_array_equal(clone.v, conf.v)
    assert clone.data is not conf.data
    np.testing.assert_allclose(clone.frame_placement("gripper_link").homogeneous,
                               conf.frame_placement("gripper_link").homogeneous)


def test_bad_input_is_refused_with_the_argument_named(robot):
    with pytest.raises(InvalidInputError, match=r"q must have shape \(23,\)"):
        Configuration(robot, np.zeros(3))
    q = robot.neutral()
    q[5] = np.nan
    with pytest.raises(InvalidInputError, match="q has NaN"):
        Configuration(robot, q)
    with pytest.raises(InvalidInputError, match="v must"):
        Configuration(robot, robot.neutral(), v="fast")
    with pytest.raises(UnknownNameError, match="gripper_link"):
        Configuration(robot, robot.neutral()).frame_placement("hand")
