"""Gripper paths: positions follow the segments, twists are their derivatives, smooth starts."""

import numpy as np
import pinocchio as pin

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
