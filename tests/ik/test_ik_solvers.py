"""Each solver on seeded random targets: solutions pass FK, respect limits; failures are clean."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import BUDGET, FETCH_ARM, PANDA_ARM, assert_solution, random_targets

from wbc.ik import SQPIK, PseudoinverseIK, RacingIK, get_chain

SOLVERS = [PseudoinverseIK, SQPIK, RacingIK]


@pytest.mark.parametrize("solver_cls", SOLVERS, ids=lambda c: c.name)
def test_fetch_arm_random_targets(fetch, solver_cls):
    ik = solver_cls(fetch, *FETCH_ARM)
    targets = random_targets(ik.chain, 300, seed=11)
    failures = 0
    for _, T in targets:
        result = ik.solve(T, **BUDGET)
        if result.success:
            assert_solution(ik.chain, result, T)
            assert result.error_pos_m <= np.sqrt(3) * 1e-5
            assert result.error_rot_rad <= np.sqrt(3) * 1e-5
        else:
            failures += 1
            assert ik.chain.within_limits(result.q)
    assert failures <= 3, f"{failures} of {len(targets)} reachable targets failed"


@pytest.mark.parametrize("solver_cls", SOLVERS, ids=lambda c: c.name)
def test_panda_arm_random_targets(panda_model, solver_cls):
    ik = solver_cls(panda_model, *PANDA_ARM)
    assert ik.n == 7 and not ik.chain.continuous.any()
    targets = random_targets(ik.chain, 150, seed=12)
    failures = 0
    for _, T in targets:
        result = ik.solve(T.homogeneous, **BUDGET)  # 4x4 input
        if result.success:
            assert_solution(ik.chain, result, T)
        else:
            failures += 1
    assert failures <= 2, f"{failures} of {len(targets)} reachable targets failed"


@pytest.mark.parametrize("solver_cls", SOLVERS, ids=lambda c: c.name)
def test_unreachable_target_fails_cleanly(fetch, solver_cls):
    ik = solver_cls(fetch, *FETCH_ARM)
    T = pin.SE3(np.eye(3), np.array([5.0, 0.0, 0.5]))  # 5 m away: the arm reaches ~1 m
    result = ik.solve(T, timeout=30.0, max_iterations=2000)
    assert not result.success
    assert result.iterations > 0 and result.restarts > 0
    assert ik.chain.within_limits(result.q)
    assert np.all(np.isfinite(result.q))
    # the best iterate: the arm stretched toward the target, about 4 m short
    assert 3.5 < result.error_pos_m < 5.0
    assert result.error_pos_m == pytest.approx(
        np.linalg.norm(ik.chain.fk(result.q).translation - T.translation), rel=1e-9)


@pytest.mark.parametrize("solver_cls", SOLVERS, ids=lambda c: c.name)
def test_free_rotation_about_target_x(fetch, solver_cls):
    """A cylinder grasp: rotation about the gripper's x axis is free, the rest within eps."""
    ik = solver_cls(fetch, *FETCH_ARM)
    tol = [0.0, 0.0, 0.0, np.inf, 0.0, 0.0]
    rng = np.random.default_rng(13)
    free_errors = []
    for _, T in random_targets(ik.chain, 30, seed=14):
        T_spun = T * pin.SE3(pin.exp3(np.array([rng.uniform(-3, 3), 0.0, 0.0])), np.zeros(3))
        result = ik.solve(T_spun, **BUDGET, tolerances=tol)
        assert_solution(ik.chain, result, T_spun, tolerances=tol)
        assert result.error_rot_rad <= np.sqrt(2) * 1e-5  # after the tolerances: ry, rz only
        free_errors.append(abs(ik.chain.error_twist(result.q, T_spun)[3]))
    # the free axis was used: solutions did not all bother to match the spin
    assert max(free_errors) > 1e-3


@pytest.mark.parametrize("solver_cls", SOLVERS, ids=lambda c: c.name)
def test_finite_tolerance_counts_as_zero_inside_the_band(fetch, solver_cls):
    ik = solver_cls(fetch, *FETCH_ARM)
    tol = [0.01, 0.01, 0.01, 0.05, 0.05, 0.05]
    for _, T in random_targets(ik.chain, 20, seed=15):
        T_off = T * pin.SE3(pin.exp3(np.array([0.0, 0.0, 0.03])), np.array([0.0, 0.005, 0.0]))
        result = ik.solve(T_off, **BUDGET, tolerances=tol)
        assert_solution(ik.chain, result, T_off, tolerances=tol)
        e = ik.chain.error_twist(result.q, T_off)
        assert np.all((np.abs(e) <= np.asarray(tol)) | (np.abs(e) <= 1e-5))


@pytest.mark.parametrize("solver_cls", SOLVERS, ids=lambda c: c.name)
def test_same_inputs_and_seed_give_the_same_answer(fetch, solver_cls):
    ik = solver_cls(fetch, *FETCH_ARM)
    chain = ik.chain
    for _, T in random_targets(chain, 15, seed=16):
        a = ik.solve(T, **BUDGET, seed=3)
        b = ik.solve(T, **BUDGET, seed=3)
        assert a.success and b.success
        assert np.array_equal(a.q, b.q)
        assert (a.iterations, a.restarts, a.solver) == (b.iterations, b.restarts, b.solver)


@pytest.mark.parametrize("solver_cls", SOLVERS, ids=lambda c: c.name)
def test_seed_at_a_solution_returns_it(fetch, solver_cls):
    ik = solver_cls(fetch, *FETCH_ARM)
    for q_true, T in random_targets(ik.chain, 10, seed=17):
        for mode in ("speed", "distance"):
            result = ik.solve(T, q_true, timeout=30.0, max_iterations=50, mode=mode)
            assert_solution(ik.chain, result, T)
            assert np.linalg.norm(ik.chain.difference(result.q, q_true)) < 1e-4


@pytest.mark.parametrize("solver_cls", SOLVERS, ids=lambda c: c.name)
def test_distance_mode_prefers_solutions_near_the_seed(fetch, solver_cls):
    """From a seed near a known solution, distance mode's answer is near it too, and no
    farther from the seed than speed mode's answer."""
    ik = solver_cls(fetch, *FETCH_ARM)
    chain = ik.chain
    rng = np.random.default_rng(18)
    for q_true, T in random_targets(chain, 10, seed=19):
        q_seed = np.clip(chain.wrap(q_true + rng.normal(scale=0.2, size=chain.n)),
                         chain.lower, chain.upper)
        fast = ik.solve(T, q_seed, timeout=30.0, max_iterations=3000)
        best = ik.solve(T, q_seed, timeout=30.0, mode="distance", max_iterations=3000)
        assert_solution(chain, best, T)
        d_best = np.linalg.norm(chain.difference(best.q, q_seed))
        d_fast = np.linalg.norm(chain.difference(fast.q, q_seed))
        assert d_best <= d_fast + 1e-9


def test_torso_and_arm_chain(fetch):
    """base_link -> gripper_link: 8 joints including the prismatic torso."""
    ik = RacingIK(fetch, "base_link", "gripper_link")
    assert ik.n == 8
    for _, T in random_targets(ik.chain, 50, seed=20):
        assert_solution(ik.chain, ik.solve(T, **BUDGET), T)


def test_chain_with_a_moving_base_frame(fetch):
    """The base frame hangs on chain-external joints (the head): they stay at neutral."""
    ik = RacingIK(fetch, "head_camera_link", "gripper_link")
    assert get_chain(fetch, "head_camera_link", "gripper_link").n == 7
    for _, T in random_targets(ik.chain, 20, seed=21):
        assert_solution(ik.chain, ik.solve(T, **BUDGET), T)
