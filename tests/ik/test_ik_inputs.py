"""Bad input raises clear ValueError subclasses naming the problem."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import BUDGET, FETCH_ARM

import wbc.ik
from wbc.errors import InvalidInputError, UnknownNameError
from wbc.ik import SQPIK, PseudoinverseIK, PseudoinverseOptions, RacingIK, SQPOptions


@pytest.fixture(scope="module")
def ik(fetch):
    return RacingIK(fetch, *FETCH_ARM)


@pytest.fixture(scope="module")
def T_ok(ik):
    return ik.chain.fk(ik.chain.middle())


def test_nan_pose(ik, T_ok):
    T = T_ok.homogeneous.copy()
    T[0, 3] = np.nan
    with pytest.raises(InvalidInputError, match="NaN"):
        ik.solve(T)
    M = pin.SE3(T_ok)
    M.translation = np.array([np.nan, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match="NaN"):
        ik.solve(M)


@pytest.mark.parametrize("bad, match", [
    (np.eye(3), "4x4"),
    ("a pose", "4x4"),
    (np.diag([1.0, 1.0, 2.0, 1.0]), "not a rotation"),
    (np.diag([1.0, 1.0, -1.0, 1.0]), "not a rotation"),
    (np.array([[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1.0]]), "last row"),
])
def test_malformed_pose(ik, bad, match):
    with pytest.raises(InvalidInputError, match=match):
        ik.solve(bad)


def test_seed_of_wrong_length_names_the_joints(ik, T_ok):
    with pytest.raises(InvalidInputError, match="7") as info:
        ik.solve(T_ok, np.zeros(6))
    assert "shoulder_pan_joint" in str(info.value)
    with pytest.raises(InvalidInputError, match="NaN"):
        ik.solve(T_ok, np.full(7, np.nan))


def test_unknown_frames_list_the_valid_names(fetch):
    with pytest.raises(UnknownNameError) as info:
        wbc.ik.solve(fetch, "torso_lift_link", "gripper", np.eye(4))
    message = str(info.value)
    assert "'gripper'" in message
    for name in ("gripper_link", "torso_lift_link", "wrist_roll_link"):
        assert name in message
    with pytest.raises(ValueError):
        PseudoinverseIK(fetch, "nowhere", "gripper_link")


def test_bad_options_and_arguments(ik, T_ok):
    with pytest.raises(UnknownNameError, match="distance"):
        ik.solve(T_ok, mode="fastest")
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(InvalidInputError, match="timeout"):
            ik.solve(T_ok, timeout=bad)
        with pytest.raises(InvalidInputError, match="eps"):
            ik.solve(T_ok, eps=bad)
    with pytest.raises(InvalidInputError, match="6 numbers"):
        ik.solve(T_ok, tolerances=[0.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match=">= 0"):
        ik.solve(T_ok, tolerances=[0.0, 0.0, 0.0, -1.0, 0.0, 0.0])
    with pytest.raises(InvalidInputError, match="max_iterations"):
        ik.solve(T_ok, max_iterations=0)
    with pytest.raises(InvalidInputError):
        PseudoinverseOptions(rho=0.0)
    with pytest.raises(InvalidInputError):
        SQPOptions(initial_guess="psychic")
    with pytest.raises(InvalidInputError):
        RacingIK(ik.chain.model, *FETCH_ARM, pi_burst=0)


def test_seed_outside_the_limits_is_clamped(fetch, T_ok):
    ik = SQPIK(fetch, *FETCH_ARM)
    q_seed = np.full(7, 10.0)
    result = ik.solve(T_ok, q_seed, **BUDGET)
    assert result.success
    assert ik.chain.within_limits(result.q)
