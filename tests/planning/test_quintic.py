"""Quintic joint trajectories: coefficients, time optimality, limits, via points, input checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbc.errors import InvalidInputError
from wbc.planning.quintic import (
    JointTrajectory,
    min_duration,
    quintic_coefficients,
    quintic_coefficients_closed_form,
    quintic_peaks,
    rest_to_rest_coefficients,
    rest_to_rest_min_duration,
)

NAMES3 = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_flex_joint")
DT = 1e-3  # 1 kHz


def _polyval(c: np.ndarray, t: float, der: int = 0) -> np.ndarray:
    """Evaluate (6, n) ascending coefficients (or their der-th derivative) at t."""
    c = np.asarray(c, dtype=float)
    out = np.zeros(c.shape[1:])
    for k in range(der, 6):
        out = out + c[k] * math.perm(k, der) * t ** (k - der)
    return out


def _samples(traj: JointTrajectory):
    t = np.arange(traj.t0, traj.t_end + 0.5 * DT, DT)
    return t, traj.sample(t, derivatives=3)


# ---------------------------------------------------------------------------- coefficients


def test_six_by_six_solve_equals_closed_forms():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q0, v0, a0, q1, v1, a1 = rng.normal(size=(6, 7))
        T = rng.uniform(0.2, 5.0)
        c_solve = quintic_coefficients(q0, v0, a0, q1, v1, a1, T)
        c_closed = quintic_coefficients_closed_form(q0, v0, a0, q1, v1, a1, T)
        scale = np.abs(c_closed).max(axis=0) + 1.0
        assert c_solve.shape == (6, 7)
        np.testing.assert_array_less(np.abs(c_solve - c_closed) / scale, 1e-12)
        c_rr = rest_to_rest_coefficients(q0, q1, T)
        c_rr_solve = quintic_coefficients(q0, 0.0, 0.0, q1, 0.0, 0.0, T)
        np.testing.assert_allclose(c_rr, c_rr_solve, rtol=0, atol=1e-12 * (np.abs(c_rr).max() + 1))


def test_coefficients_meet_boundary_conditions_exactly():
    rng = np.random.default_rng(1)
    q0, v0, a0, q1, v1, a1 = rng.normal(size=(6, 4))
    T = 1.7
    for c in (
        quintic_coefficients(q0, v0, a0, q1, v1, a1, T),
        quintic_coefficients_closed_form(q0, v0, a0, q1, v1, a1, T),
    ):
        for val, want in (
            (_polyval(c, 0.0, 0), q0),
            (_polyval(c, 0.0, 1), v0),
            (_polyval(c, 0.0, 2), a0),
            (_polyval(c, T, 0), q1),
            (_polyval(c, T, 1), v1),
            (_polyval(c, T, 2), a1),
        ):
            np.testing.assert_allclose(val, want, rtol=0, atol=1e-12)


def test_rest_to_rest_shape_function():
    q0, q1, T = 0.3, -1.2, 2.5
    c = rest_to_rest_coefficients(q0, q1, T)
    for s in np.linspace(0, 1, 11):
        want = q0 + (q1 - q0) * (10 * s**3 - 15 * s**4 + 6 * s**5)
        assert abs(_polyval(c[:, None], s * T)[0] - want) < 1e-14


def test_scalar_inputs_give_flat_coefficients():
    c = quintic_coefficients(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0)
    assert c.shape == (6,)
    np.testing.assert_allclose(c, [0, 0, 0, 10, -15, 6], atol=1e-12)


def test_peaks_match_closed_form_rest_to_rest():
    dq, T = np.array([0.7, -2.0]), 1.3
    pv, pa, pj = quintic_peaks(rest_to_rest_coefficients(np.zeros(2), dq, T), T)
    np.testing.assert_allclose(pv, 15 / 8 * np.abs(dq) / T, rtol=1e-12)
    np.testing.assert_allclose(pa, 10 / math.sqrt(3) * np.abs(dq) / T**2, rtol=1e-12)
    np.testing.assert_allclose(pj, 60 * np.abs(dq) / T**3, rtol=1e-12)


# ---------------------------------------------------------------------------- rest to rest


@pytest.mark.parametrize(
    "v_max, a_max, j_max, binding",
    [
        (0.5, 10.0, None, "v"),  # slow joints: velocity binds
        (10.0, 0.5, None, "a"),  # weak motors: acceleration binds
        (10.0, 10.0, 2.0, "j"),  # jerk binds
    ],
)
def test_rest_to_rest_time_optimal_and_within_limits(v_max, a_max, j_max, binding):
    q0 = np.array([0.1, -0.4, 1.0])
    q1 = np.array([1.3, 0.2, 0.9])
    traj = JointTrajectory.quintic(NAMES3, q0, q1, v_max, a_max, j_max=j_max)
    dq = np.abs(q1 - q0)
    T_expected = {
        "v": 15 / 8 * dq.max() / v_max,
        "a": math.sqrt(10 / math.sqrt(3) * dq.max() / a_max),
        "j": (60 * dq.max() / (j_max or 1.0)) ** (1 / 3),
    }[binding]
    assert traj.duration == pytest.approx(T_expected, rel=1e-12)
    _, (q, v, a, j) = _samples(traj)
    ratios = {
        "v": np.abs(v).max() / v_max,
        "a": np.abs(a).max() / a_max,
        "j": np.abs(j).max() / (j_max if j_max else np.inf),
    }
    for r in ratios.values():
        assert r <= 1.0 + 1e-9
    assert ratios[binding] >= 0.99  # time-optimal: the binding limit is reached
    # Synchronised: every joint arrives at the same time, exactly.
    np.testing.assert_allclose(traj.sample(traj.t_end)[0], q1, rtol=0, atol=1e-12)


def test_boundary_states_exact_and_clamped():
    q0 = np.array([0.1, -0.4, 1.0])
    q1 = np.array([1.3, 0.2, 0.9])
    traj = JointTrajectory.quintic(NAMES3, q0, q1, 1.0, 2.0, t0=3.0)
    q, v, a = traj.sample(3.0)
    np.testing.assert_allclose(q, q0, atol=1e-12)
    np.testing.assert_allclose(v, 0.0, atol=1e-12)
    np.testing.assert_allclose(a, 0.0, atol=1e-12)
    c = traj.coefficients[0]
    T = traj.duration
    np.testing.assert_allclose(_polyval(c, T), q1, atol=1e-12)
    np.testing.assert_allclose(_polyval(c, T, 1), 0.0, atol=1e-12)
    np.testing.assert_allclose(_polyval(c, T, 2), 0.0, atol=1e-12)
    q, v, a, j = traj.sample([0.0, 2.999, traj.t_end + 5.0], derivatives=3)
    np.testing.assert_array_equal(q[0], q0)
    np.testing.assert_array_equal(q[2], q1)
    assert not np.any(v[[0, 2]]) and not np.any(a[[0, 2]]) and not np.any(j[[0, 2]])


def test_scale_slows_down_exactly():
    q0, q1 = np.zeros(3), np.array([1.0, -0.5, 0.2])
    fast = JointTrajectory.quintic(NAMES3, q0, q1, 1.0, 1.0, j_max=5.0)
    slow = JointTrajectory.quintic(NAMES3, q0, q1, 1.0, 1.0, j_max=5.0, scale=0.4)
    assert slow.duration == pytest.approx(fast.duration / 0.4, rel=1e-12)


def test_per_joint_limits():
    q0, q1 = np.zeros(3), np.array([1.0, 1.0, 1.0])
    traj = JointTrajectory.quintic(NAMES3, q0, q1, v_max=[1.0, 0.25, 1.0], a_max=100.0)
    assert traj.duration == pytest.approx(15 / 8 / 0.25, rel=1e-12)
    pv, _, _ = traj.peaks()
    assert pv[1] == pytest.approx(0.25, rel=1e-12)


def test_no_motion_is_zero_duration():
    q0 = np.array([0.1, 0.2, 0.3])
    traj = JointTrajectory.quintic(NAMES3, q0, q0, 1.0, 1.0)
    assert traj.duration == 0.0
    q, v, a = traj.sample(np.array([-1.0, 0.0, 1.0]))
    np.testing.assert_array_equal(q, np.tile(q0, (3, 1)))
    assert not v.any() and not a.any()


# ---------------------------------------------------------------------------- general


def test_general_boundary_values_time_optimal():
    q0 = np.array([0.0, 0.5, -0.2])
    q1 = np.array([1.0, 0.4, 0.6])
    kw = dict(v0=[0.4, -0.2, 0.0], a0=[0.0, 0.3, 0.0], v1=[0.2, 0.0, -0.1], a1=[0.1, 0.0, 0.0])
    v_max, a_max, j_max = 1.0, 1.5, 6.0
    traj = JointTrajectory.quintic(NAMES3, q0, q1, v_max, a_max, j_max=j_max, t0=1.0, **kw)
    q, v, a = traj.sample(traj.t0)
    np.testing.assert_allclose(q, q0, atol=1e-12)
    np.testing.assert_allclose(v, kw["v0"], atol=1e-12)
    np.testing.assert_allclose(a, kw["a0"], atol=1e-12)
    c, T = traj.coefficients[0], traj.duration
    np.testing.assert_allclose(_polyval(c, T), q1, atol=1e-12)
    np.testing.assert_allclose(_polyval(c, T, 1), kw["v1"], atol=1e-12)
    np.testing.assert_allclose(_polyval(c, T, 2), kw["a1"], atol=1e-12)
    _, (q, v, a, j) = _samples(traj)
    ratios = [np.abs(v).max() / v_max, np.abs(a).max() / a_max, np.abs(j).max() / j_max]
    assert max(ratios) <= 1.0 + 1e-9
    exact = [p.max() / lim for p, lim in zip(traj.peaks(), (v_max, a_max, j_max), strict=True)]
    assert max(exact) == pytest.approx(1.0, abs=1e-9)  # a limit is exactly active
    assert max(ratios) >= 0.99
    # No shorter duration on a 0.5 % grid below is feasible.
    B = [q0, kw["v0"], kw["a0"], q1, kw["v1"], kw["a1"]]
    for Ts in np.linspace(0.5 * T, 0.995 * T, 40):
        pk = quintic_peaks(quintic_coefficients(*B, Ts), Ts)
        worst = max(p.max() / lim for p, lim in zip(pk, (v_max, a_max, j_max), strict=True))
        assert worst > 1.0


def test_feasibility_not_monotone_with_boundary_acceleration():
    # With a0 != 0 the velocity grows like a0 T: long segments break the velocity limit.
    kw = dict(v_max=1.0, a_max=1.0, v0=0.0, a0=0.9, v1=0.0, a1=0.0)
    T = min_duration([0.0], [0.2], **kw)
    c = quintic_coefficients(0.0, 0.0, 0.9, 0.2, 0.0, 0.0, T)
    pv, pa, _ = quintic_peaks(c, T)
    assert pv <= 1.0 + 1e-9 and pa <= 1.0 + 1e-9
    T_long = 50.0 * T
    c = quintic_coefficients(0.0, 0.0, 0.9, 0.2, 0.0, 0.0, T_long)
    assert quintic_peaks(c, T_long)[0] > 1.0


def test_boundary_velocity_above_limit_raises():
    with pytest.raises(InvalidInputError, match="v0"):
        JointTrajectory.quintic(["j"], [0.0], [1.0], 1.0, 1.0, v0=[1.5])


def test_scaled_limits_apply_to_boundary_values():
    with pytest.raises(InvalidInputError, match="exceeds"):
        JointTrajectory.quintic(["j"], [0.0], [1.0], 1.0, 1.0, v0=[0.8], scale=0.5)


# ---------------------------------------------------------------------------- via points


WAYPOINTS = np.array(
    [
        [0.0, 0.0, 0.0],
        [0.6, 0.5, -0.3],
        [1.2, 0.2, -0.6],  # joint 1 reverses here
        [1.5, 0.9, -0.6],  # joint 2 holds still after this
        [2.0, 1.0, -0.6],
    ]
)


def test_through_passes_waypoints_with_continuity():
    traj = JointTrajectory.through(NAMES3, WAYPOINTS, v_max=1.0, a_max=2.0, j_max=10.0, t0=0.5)
    assert traj.coefficients.shape[0] == len(WAYPOINTS) - 1
    times = traj.waypoint_times
    for k, tk in enumerate(times):
        np.testing.assert_allclose(traj.sample(tk)[0], WAYPOINTS[k], rtol=0, atol=1e-12)
    for k in range(1, len(WAYPOINTS) - 1):
        c_prev, c_next = traj.coefficients[k - 1], traj.coefficients[k]
        T_prev = traj.breaks[k] - traj.breaks[k - 1]
        for der in range(3):
            np.testing.assert_allclose(
                _polyval(c_prev, T_prev, der), _polyval(c_next, 0.0, der), rtol=0, atol=1e-10
            )
    # Direction reversal of joint 1 at waypoint 2 and joint 2 holding still: zero velocity.
    v2 = traj.sample(times[2])[1]
    assert v2[1] == 0.0 and v2[2] == 0.0
    assert v2[0] > 0.0  # joint 0 keeps moving through the via point
    q, v, a = traj.sample(traj.t_end + 1.0)
    np.testing.assert_array_equal(q, WAYPOINTS[-1])
    assert not v.any() and not a.any()


def test_through_within_limits_and_each_segment_tight():
    v_max, a_max, j_max = 1.0, 2.0, 10.0
    traj = JointTrajectory.through(NAMES3, WAYPOINTS, v_max, a_max, j_max=j_max)
    _, (q, v, a, j) = _samples(traj)
    assert np.abs(v).max() <= v_max * (1 + 1e-9)
    assert np.abs(a).max() <= a_max * (1 + 1e-9)
    assert np.abs(j).max() <= j_max * (1 + 1e-9)
    lims = (v_max, a_max, j_max)
    for k in range(traj.coefficients.shape[0]):
        T = traj.breaks[k + 1] - traj.breaks[k]
        pk = quintic_peaks(traj.coefficients[k], T)
        assert max(p.max() / lim for p, lim in zip(pk, lims, strict=True)) == pytest.approx(
            1.0, abs=1e-9
        )


def test_through_is_faster_than_stopping_at_every_waypoint():
    v_max, a_max = 1.0, 2.0
    traj = JointTrajectory.through(NAMES3, WAYPOINTS, v_max, a_max)
    stop_and_go = sum(
        rest_to_rest_min_duration(d, v_max, a_max) for d in np.diff(WAYPOINTS, axis=0)
    )
    assert traj.duration < stop_and_go


def test_through_merges_duplicate_waypoints():
    W = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [2.0, 0.0]])
    traj = JointTrajectory.through(("a", "b"), W, 1.0, 1.0)
    assert traj.coefficients.shape[0] == 2


# ---------------------------------------------------------------------------- sampling


def test_vectorised_sample_equals_scalar():
    traj = JointTrajectory.through(NAMES3, WAYPOINTS, 1.0, 2.0, j_max=10.0, t0=-0.3)
    rng = np.random.default_rng(2)
    t = np.concatenate(
        [rng.uniform(traj.t0 - 1, traj.t_end + 1, 50), traj.waypoint_times, [traj.t_end]]
    )
    Q, V, A, J = traj.sample(t, derivatives=3)
    assert Q.shape == (len(t), 3)
    for i, ti in enumerate(t):
        q, v, a, j = traj.sample(float(ti), derivatives=3)
        assert q.shape == (3,)
        np.testing.assert_array_equal(Q[i], q)
        np.testing.assert_array_equal(V[i], v)
        np.testing.assert_array_equal(A[i], a)
        np.testing.assert_array_equal(J[i], j)
    np.testing.assert_array_equal(traj.sample_jerk(t), J)


def test_sampled_derivatives_are_consistent():
    traj = JointTrajectory.through(NAMES3, WAYPOINTS, 1.0, 2.0, j_max=10.0)
    t = np.linspace(traj.t0 + 0.01, traj.t_end - 0.01, 300)
    h = 1e-6
    q_p, v_p, a_p = traj.sample(t + h)
    q_m, v_m, a_m = traj.sample(t - h)
    q, v, a, j = traj.sample(t, derivatives=3)
    np.testing.assert_allclose((q_p - q_m) / (2 * h), v, atol=1e-7)
    np.testing.assert_allclose((v_p - v_m) / (2 * h), a, atol=1e-6)
    np.testing.assert_allclose((a_p - a_m) / (2 * h), j, atol=1e-4)


# ---------------------------------------------------------------------------- bad input


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(q1=[1.0, 2.0]), "q1 has 2 entries but there are 3 joints"),
        (dict(v_max=0.0), "v_max must be positive"),
        (dict(a_max=[1.0, -1.0, 1.0]), "a_max must be positive"),
        (dict(j_max=-3.0), "j_max must be positive"),
        (dict(q0=[0.0, np.nan, 0.0]), "q0 must be finite"),
        (dict(v_max=np.inf), "v_max must be finite"),
        (dict(scale=0.0), r"scale must be in \(0, 1\]"),
        (dict(scale=1.5), r"scale must be in \(0, 1\]"),
        (dict(joint_names=("a", "a", "b")), "unique"),
        (dict(joint_names="abc"), "sequence of names"),
        (dict(v0=[0.0, 0.0]), "v0 has 2 entries"),
    ],
)
def test_bad_input_raises(kwargs, match):
    args = dict(joint_names=NAMES3, q0=[0.0, 0.0, 0.0], q1=[1.0, 1.0, 1.0], v_max=1.0, a_max=1.0)
    args.update(kwargs)
    with pytest.raises(InvalidInputError, match=match):
        JointTrajectory.quintic(**args)


def test_bad_waypoints_and_times_raise():
    with pytest.raises(InvalidInputError, match="shape"):
        JointTrajectory.through(NAMES3, np.zeros((3, 2)), 1.0, 1.0)
    with pytest.raises(InvalidInputError, match="shape"):
        JointTrajectory.through(NAMES3, np.zeros((1, 3)), 1.0, 1.0)
    with pytest.raises(InvalidInputError, match="finite"):
        JointTrajectory.through(NAMES3, [[0, 0, 0], [1, np.nan, 0]], 1.0, 1.0)
    traj = JointTrajectory.quintic(NAMES3, np.zeros(3), np.ones(3), 1.0, 1.0)
    with pytest.raises(InvalidInputError, match="finite"):
        traj.sample(np.nan)
    with pytest.raises(InvalidInputError, match="derivatives"):
        traj.sample(0.0, derivatives=4)
    with pytest.raises(InvalidInputError, match="duration T must be positive"):
        quintic_coefficients(0, 0, 0, 1, 0, 0, 0.0)
    with pytest.raises(InvalidInputError, match="mismatched shapes"):
        quintic_coefficients([0, 1], 0, 0, [1, 2, 3], 0, 0, 1.0)
    with pytest.raises(InvalidInputError, match="finite"):
        quintic_coefficients(0, np.nan, 0, 1, 0, 0, 1.0)


def test_infeasible_boundary_values_raise_with_the_joint():
    # Moving fast away from the target while accelerating further away: no quintic fits.
    with pytest.raises(InvalidInputError, match="joint 1 alone exceeds a limit"):
        JointTrajectory.quintic(
            ("a", "b"), [0.0, 0.0], [0.1, 1.0], 1.0, 1.0, v0=[0.0, -0.9], a0=[0.0, -0.9]
        )
