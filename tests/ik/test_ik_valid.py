"""A validity test (a collision check) refuses answers of every solver and of the race."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import BUDGET, FETCH_ARM, assert_solution, random_targets

import wbc
from wbc.collision import CollisionChecker
from wbc.configuration import Configuration
from wbc.ik import SQPIK, PseudoinverseIK, RacingIK
from wbc.world import Shelf, World

SOLVERS = [PseudoinverseIK, SQPIK, RacingIK]


@pytest.mark.parametrize("solver_cls", SOLVERS, ids=lambda c: c.name)
def test_refused_answers_are_not_solutions(fetch, solver_cls):
    """Refuse every answer with the elbow bent positively: each solution found has it negative
    (the redundant arm has both), and a refusing test never yields a success."""
    ik = solver_cls(fetch, *FETCH_ARM)
    elbow = 3  # elbow_flex_joint in the chain
    found = 0
    for _, T in random_targets(ik.chain, 40, seed=5):
        result = ik.solve(T, **BUDGET, valid=lambda q: q[elbow] < 0.0)
        if result.success:
            found += 1
            assert result.q[elbow] < 0.0
            assert_solution(ik.chain, result, T)
        never = ik.solve(T, timeout=30.0, max_iterations=500, valid=lambda q: False)
        assert not never.success
    assert found >= 20


def test_a_collision_checker_as_the_test_gives_collision_free_answers():
    """Targets 8 cm above a board in a shelf: with the checker as the test, every answer keeps
    the whole robot 5 mm clear of the shelf and of itself."""
    robot = wbc.load_robot("fetch")
    shelf = Shelf("s", (0.9, 0.0), np.pi, (0.5, 1.2, 1.6), (0.6,))
    world = World(size_xy=(4.0, 4.0), origin_xy=(-2.0, -2.0), shelves={"s": shelf})
    checker = CollisionChecker(robot, world)
    q_base = robot.pose("ready")
    T_world_base = Configuration(robot, q_base).frame_placement(robot.arm_base)
    arm = robot.groups["arm"].joints

    def full(q_chain):
        return robot.configuration(dict(zip(arm, q_chain, strict=True)), q_base)

    def valid(q_chain):
        return checker.is_clear(full(q_chain), margin=0.005)

    ik = RacingIK(robot, robot.arm_base, robot.end_effector)
    rng = np.random.default_rng(0)
    checked = 0
    for _ in range(15):
        p = np.array([rng.uniform(0.55, 0.75), rng.uniform(-0.3, 0.3), 0.68])
        T = T_world_base.inverse() * pin.SE3(np.eye(3), p)
        result = ik.solve(T, **BUDGET, valid=valid, seed=int(rng.integers(1000)))
        if result.success:
            checked += 1
            assert checker.clearance(full(result.q)).distance >= 0.005
    assert checked >= 5
