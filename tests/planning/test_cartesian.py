"""Gripper paths: positions follow the segments, twists are their derivatives, smooth starts."""

import numpy as np
import pinocchio as pin
import pytest

from wbc.errors import InvalidInputError
from wbc.planning.cartesian import GripperPath, Segment


def _path():
    T0 = pin.SE3(pin.exp3(np.array([0.1, 0.2, 0.3])), np.array([1.0, 2.0, 0.8]))
    segs = [Segment(end=(4.0, 2.0, 0.8)), Segment(end=(4.0, 3.0, 0.8)),
            Segment(center=(3.5, 3.0, 0.8), angle=np.pi / 2)]
    return T0, GripperPath(T0, segs, speed=0.2, ramp=1.0, t0=0.5)


def test_path_reaches_each_corner_at_rest_and_keeps_orientation():
    T0, path = _path()
    assert path.duration > (3.0 + 1.0 + 0.5 * np.pi / 2) / 0.2
    T_end, twist = path.sample(path.t_end + 1.0)
    np.testing.assert_allclose(T_end.translation, [3.5, 3.5, 0.8], atol=1e-12)
    np.testing.assert_allclose(twist, 0.0)
    for t in np.linspace(0.0, path.t_end, 50):
        np.testing.assert_allclose(path.sample(t)[0].rotation, T0.rotation)


def test_twist_is_the_derivative_of_the_position_and_cruises_at_the_speed():
    _, path = _path()
    eps = 1e-6
    speeds = []
    for t in np.linspace(0.5, path.t_end, 400):
        T, tw = path.sample(t)
        dp = (path.sample(t + eps)[0].translation - T.translation) / eps
        np.testing.assert_allclose(tw[:3], dp, atol=1e-5)
        speeds.append(np.linalg.norm(tw[:3]))
    assert max(speeds) <= 0.2 + 1e-9 and max(speeds) > 0.2 - 1e-9


def test_acceleration_is_continuous():
    _, path = _path()
    dt = 1e-3
    ts = np.arange(0.4, path.t_end + 0.1, dt)
    v = np.array([path.sample(t)[1][:3] for t in ts])
    a = np.diff(v, axis=0) / dt
    assert np.max(np.abs(np.diff(a, axis=0))) < 0.2 * dt * 100  # no jump in acceleration


def test_quintic_line_is_rest_to_rest_c2_with_the_peak_speed():
    """The straight motions of the pick-and-place: s = L sigma(t / T), T = 1.875 L / V, so
    position, velocity and acceleration are continuous, zero speed and acceleration at both
    ends, the peak speed exactly V (at mid-time), the peak acceleration 5.77 L / T^2."""
    T_a = pin.SE3(pin.exp3(np.array([0.0, 0.3, 0.0])), np.array([1.0, 0.5, 0.8]))
    T_b = pin.SE3(T_a.rotation, np.array([1.1, 0.5, 0.85]))
    L = np.linalg.norm(T_b.translation - T_a.translation)
    path = GripperPath.line(T_a, T_b, speed=0.1, t0=2.0, min_duration=0.5)
    T = 1.875 * L / 0.1
    assert path.duration == pytest.approx(T) and path.t_end == pytest.approx(2.0 + T)
    np.testing.assert_allclose(path.position(2.0), T_a.translation, atol=1e-15)
    np.testing.assert_allclose(path.position(path.t_end), T_b.translation, atol=1e-12)
    for t in (2.0, path.t_end):
        assert np.linalg.norm(path.velocity(t)) < 1e-12
        assert np.linalg.norm(path.acceleration(t)) < 1e-12
    assert np.linalg.norm(path.velocity(2.0 + T / 2)) == pytest.approx(0.1, rel=1e-12)
    t = np.linspace(1.9, path.t_end + 0.1, 4001)
    h = 1e-6
    dp = (path.position(t + h) - path.position(t - h)) / (2 * h)
    dv = (path.velocity(t + h) - path.velocity(t - h)) / (2 * h)
    np.testing.assert_allclose(dp, path.velocity(t), atol=1e-8)
    np.testing.assert_allclose(dv, path.acceleration(t), atol=1e-6)
    a = np.linalg.norm(path.acceleration(t), axis=1)
    assert a.max() == pytest.approx(10 / np.sqrt(3) * L / T**2, rel=1e-3)
    # Continuous acceleration: over a step it changes by at most jerk_max * step.
    jerk_max = 60 * L / T**3
    assert np.abs(np.diff(path.acceleration(t), axis=0)).max() <= jerk_max * (t[1] - t[0]) * 1.01
    assert np.allclose(path.pose(2.0 + T / 3).rotation, T_b.rotation)
    # A short motion takes at least min_duration.
    short = GripperPath.line(T_a, pin.SE3(T_a.rotation, T_a.translation + [0, 0, 0.001]), 0.1)
    assert short.duration == pytest.approx(0.5)


def test_arc_acceleration_is_the_derivative_of_the_velocity():
    _, path = _path()
    t = np.linspace(path.t_end - 4.0, path.t_end, 801)
    h = 1e-6
    dv = (path.velocity(t + h) - path.velocity(t - h)) / (2 * h)
    np.testing.assert_allclose(dv, path.acceleration(t), atol=1e-6)


def test_short_ramp_segments_are_slowed_and_bad_arguments_refused():
    T0 = pin.SE3(np.eye(3), np.zeros(3))
    path = GripperPath(T0, [Segment(end=(0.1, 0.0, 0.0))], speed=0.2, ramp=1.0)
    assert path.duration == pytest.approx(2.0)  # V = L / T_r = 0.1 m/s: T = L / V + T_r
    assert np.linalg.norm(path.velocity(1.0)) == pytest.approx(0.1)
    with pytest.raises(InvalidInputError, match="speed"):
        GripperPath(T0, [Segment(end=(1.0, 0.0, 0.0))], speed=0.0)
    with pytest.raises(InvalidInputError, match="timing"):
        GripperPath(T0, [Segment(end=(1.0, 0.0, 0.0))], timing="cubic")
    with pytest.raises(InvalidInputError, match="centre"):
        GripperPath(T0, [Segment(center=(0.0, 0.0, 0.0), angle=1.0)])
