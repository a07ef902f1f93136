"""The chain between two frames: joints, limits, fast model vs full model, kernels vs pinocchio."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import FETCH_ARM, SHARED

from wbc.errors import InvalidInputError, UnknownNameError
from wbc.ik import ChainError, get_chain
from wbc.ik import _kernels as K

ARM_JOINTS = (
    "shoulder_pan_joint", "shoulder_lift_joint", "upperarm_roll_joint", "elbow_flex_joint",
    "forearm_roll_joint", "wrist_flex_joint", "wrist_roll_joint",
)


def test_fetch_arm_chain_joints_and_limits(fetch, fetch_chain):
    assert fetch_chain.joint_names == ARM_JOINTS
    assert fetch_chain.continuous.tolist() == [False, False, True, False, True, False, True]
    assert np.all(np.isinf(fetch_chain.lower[fetch_chain.continuous]))
    m = fetch.model
    for name, lo, hi, cont in zip(ARM_JOINTS, fetch_chain.lower, fetch_chain.upper,  # noqa: B905
                                  fetch_chain.continuous):
        if not cont:
            iq = m.joints[m.getJointId(name)].idx_q
            assert (lo, hi) == (m.lowerPositionLimit[iq], m.upperPositionLimit[iq])
    mid = fetch_chain.middle()
    assert mid[fetch_chain.continuous].tolist() == [0.0, 0.0, 0.0]
    assert mid[1] == pytest.approx(0.5 * (fetch_chain.lower[1] + fetch_chain.upper[1]))


def test_chain_accepts_robot_or_model_and_is_cached(fetch):
    assert get_chain(fetch, *FETCH_ARM) is get_chain(fetch.model, *FETCH_ARM)
    torso_arm = get_chain(fetch, "base_link", "gripper_link")
    assert torso_arm.joint_names == ("torso_lift_joint",) + ARM_JOINTS


@pytest.mark.parametrize("base, tip", [
    FETCH_ARM, ("base_link", "gripper_link"), ("head_camera_link", "gripper_link"),
])
def test_fast_model_matches_full_model_fk(fetch, base, tip):
    chain = get_chain(fetch, base, tip)
    data = chain.fast_model.createData()
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = chain.random(rng)
        pin.framesForwardKinematics(chain.fast_model, data, q)
        T_fast = data.oMf[chain.fast_tip_id]
        T_full = chain.fk(q)
        assert np.allclose(T_fast.homogeneous, T_full.homogeneous, atol=1e-12)


def test_full_configuration_round_trip(fetch_chain):
    rng = np.random.default_rng(4)
    q = fetch_chain.random(rng)
    q_full = fetch_chain.to_full(q)
    assert q_full.shape == (fetch_chain.model.nq,)
    assert np.allclose(fetch_chain.from_full(q_full), fetch_chain.wrap(q), atol=1e-12)
    assert np.allclose(fetch_chain.wrap(q + 2 * np.pi * fetch_chain.continuous),
                       fetch_chain.wrap(q), atol=1e-12)


def test_log3_kernel_matches_pinocchio_including_near_0_and_pi():
    rng = np.random.default_rng(5)
    angles = [0.0, 1e-7, 1e-3, 0.5, 2.0, np.pi - 1e-2, np.pi - 1e-4, np.pi - 1e-7]
    for th in angles:
        for _ in range(5):
            axis = rng.normal(size=3)
            axis /= np.linalg.norm(axis)
            R = pin.exp3(th * axis)
            w = np.empty(3)
            assert K.log3(np.asfortranarray(R), w) == pytest.approx(th, abs=1e-6)
            assert np.allclose(w, th * axis, atol=2e-6), (th, w, th * axis)


def test_error_jacobian_matches_finite_differences(fetch_chain):
    """The kernel's d e / d q (with Jlog3) against central differences of the error twist."""
    chain = fetch_chain
    data = chain.fast_model.createData()
    rng = np.random.default_rng(6)
    for _ in range(5):
        q = chain.random(rng)
        T_target = chain.fk(chain.random(rng))
        RtT = np.ascontiguousarray(T_target.rotation.T)
        pt = np.array(T_target.translation)
        J = pin.computeFrameJacobian(chain.fast_model, data, q, chain.fast_tip_id,
                                     pin.LOCAL_WORLD_ALIGNED)
        T = pin.updateFramePlacement(chain.fast_model, data, chain.fast_tip_id)
        e = np.empty(6)
        w = np.empty(3)
        th = K.raw_error(T.rotation, T.translation, RtT, pt, e, w)
        if th > 3.0:  # log3 is not smooth at pi
            continue
        Jt = np.empty((6, chain.n))
        K.target_jacobian(J, T.rotation, RtT, w, th, np.ones(6), Jt)
        h = 1e-6
        J_fd = np.empty_like(Jt)
        for j in range(chain.n):
            dq = np.zeros(chain.n)
            dq[j] = h
            J_fd[:, j] = (chain.error_twist(q + dq, T_target)
                          - chain.error_twist(q - dq, T_target)) / (2 * h)
        assert np.allclose(Jt, J_fd, atol=1e-6), np.abs(Jt - J_fd).max()


def test_unknown_frame_lists_valid_frames(fetch):
    with pytest.raises(UnknownNameError) as info:
        get_chain(fetch, "torso_lift_link", "no_such_link")
    assert "no_such_link" in str(info.value)
    assert "gripper_link" in info.value.valid
    assert "torso_lift_link" in str(info.value)
    assert isinstance(info.value, ValueError)


def test_chain_without_joints_is_refused(fetch):
    with pytest.raises(ChainError, match="no joint moves"):
        get_chain(fetch, "gripper_link", "torso_lift_link")
    with pytest.raises(InvalidInputError):
        get_chain(object(), *FETCH_ARM)


@pytest.mark.skipif(not (SHARED / "reference" / "fetch.urdf").exists(),
                    reason="needs ../shared/reference/fetch.urdf")
def test_our_fetch_arm_has_the_reference_kinematics(fetch_chain):
    reference = pin.buildModelFromUrdf(str(SHARED / "reference" / "fetch.urdf"))
    ref_chain = get_chain(reference, *FETCH_ARM)
    assert ref_chain.joint_names == fetch_chain.joint_names
    rng = np.random.default_rng(7)
    for _ in range(20):
        q = fetch_chain.random(rng)
        assert np.allclose(fetch_chain.fk(q).homogeneous, ref_chain.fk(q).homogeneous,
                           atol=1e-9)
