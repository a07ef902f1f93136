"""The racing solver and wbc.ik.solve: the first valid answer wins and names its solver."""

from __future__ import annotations

import numpy as np
from conftest import BUDGET, FETCH_ARM, assert_solution, random_targets

import wbc.ik
from wbc.ik import IKResult, PseudoinverseOptions, RacingIK


def test_solve_function_returns_a_checked_result(fetch):
    chain = wbc.ik.get_chain(fetch, *FETCH_ARM)
    for _, T in random_targets(chain, 30, seed=31):
        result = wbc.ik.solve(fetch, *FETCH_ARM, T, **BUDGET)
        assert isinstance(result, IKResult)
        assert result.solver in ("pseudoinverse", "sqp")
        assert_solution(chain, result, T)
        again = wbc.ik.solve(fetch.model, *FETCH_ARM, T, **BUDGET)  # a Model works too
        assert np.array_equal(result.q, again.q)


def test_result_is_frozen_and_q_read_only(fetch):
    chain = wbc.ik.get_chain(fetch, *FETCH_ARM)
    (_, T), = random_targets(chain, 1, seed=32)
    result = wbc.ik.solve(fetch, *FETCH_ARM, T)
    try:
        result.q[0] = 1.0
    except ValueError:
        pass
    else:
        raise AssertionError("q should be read-only")
    try:
        result.success = False
    except AttributeError:
        pass
    else:
        raise AssertionError("IKResult should be frozen")


def test_winner_is_named_and_both_solvers_can_win(fetch):
    """With the pseudoinverse crippled (a stall window of 1 and a huge required decrease
    restarts it after almost every step) and many SQP iterations per round, the SQP wins
    targets; with the defaults the pseudoinverse wins most. Every answer passes FK."""
    crippled = RacingIK(fetch, *FETCH_ARM, pi_lead=0, pi_burst=1, sqp_burst=20,
                        pi_options=PseudoinverseOptions(stall_window=1, rho=1e-6))
    default = RacingIK(fetch, *FETCH_ARM)
    winners = {"crippled": [], "default": []}
    for _, T in random_targets(default.chain, 40, seed=33):
        for key, ik in (("crippled", crippled), ("default", default)):
            result = ik.solve(T, **BUDGET)
            assert_solution(ik.chain, result, T)
            winners[key].append(result.solver)
    assert winners["crippled"].count("sqp") > 20
    assert winners["default"].count("pseudoinverse") > 30


def test_sqp_burst_zero_runs_the_pseudoinverse_alone(fetch):
    ik = RacingIK(fetch, *FETCH_ARM, sqp_burst=0)
    for _, T in random_targets(ik.chain, 20, seed=34):
        result = ik.solve(T, **BUDGET)
        assert result.solver == "pseudoinverse"
        assert_solution(ik.chain, result, T)


def test_racing_matches_the_pseudoinverse_when_it_wins_before_the_sqp_joins(fetch):
    """Interleaving is deterministic: a target the pseudoinverse solves before the SQP joins
    gets exactly the pseudoinverse solver's answer."""
    racing = RacingIK(fetch, *FETCH_ARM)
    alone = wbc.ik.PseudoinverseIK(fetch, *FETCH_ARM)
    same = 0
    for _, T in random_targets(racing.chain, 30, seed=35):
        a = alone.solve(T, **BUDGET)
        r = racing.solve(T, **BUDGET)
        if a.success and a.iterations <= racing.pi_lead:
            assert r.solver == "pseudoinverse"
            assert np.array_equal(a.q, r.q)
            same += 1
    assert same > 10
