"""RRT-Connect ends on a budget of validity tests, not on the clock: the same inputs and seed
give the same path however slow the validity test is, and a budget too small to find one gives
None every time."""

import time

import numpy as np

from wbc.planning.joint_space import plan_joint_path

LO, HI = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
START, GOAL = np.array([-0.8, 0.0]), np.array([0.8, 0.0])


def _wall(x: np.ndarray) -> bool:
    """Valid outside a wall across x = 0 with one gap near the top (y > 0.7)."""
    return not (abs(x[0]) < 0.1 and x[1] < 0.7)


def _slow_wall(x: np.ndarray) -> bool:
    t_end = time.perf_counter() + 2e-5  # a validity test 20 us slower, as under load
    while time.perf_counter() < t_end:
        pass
    return _wall(x)


def test_same_seed_same_path_whatever_the_speed_of_the_test():
    fast = plan_joint_path(_wall, START, GOAL, LO, HI, seed=4, max_checks=20_000)
    slow = plan_joint_path(_slow_wall, START, GOAL, LO, HI, seed=4, max_checks=20_000)
    assert fast is not None and slow is not None
    assert np.array_equal(fast.waypoints, slow.waypoints)
    assert fast.states_checked == slow.states_checked
    assert all(_wall(x) for x in fast.waypoints)
    assert np.max(fast.waypoints[:, 1]) > 0.7  # through the gap


def test_a_budget_too_small_fails_every_time():
    for _ in range(3):
        assert plan_joint_path(_wall, START, GOAL, LO, HI, seed=4, max_checks=5) is None


def test_other_seeds_differ():
    a = plan_joint_path(_wall, START, GOAL, LO, HI, seed=1)
    b = plan_joint_path(_wall, START, GOAL, LO, HI, seed=2)
    assert a is not None and b is not None
    assert not np.array_equal(a.waypoints, b.waypoints)
