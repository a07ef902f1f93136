"""wbc.viz.keyframes: thinned tracks reproduce every dropped key within the tolerance."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from hypothesis import given, settings
from hypothesis import strategies as st

from wbc.viz import keyframes as kf


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), n=st.integers(2, 120),
       tol=st.sampled_from([1e-4, 1e-3, 1e-2]))
def test_reduced_keys_reproduce_every_dropped_key(seed, n, tol):
    rng = np.random.default_rng(seed)
    steps = rng.normal(0, 3 * tol, (n, 3)) * (rng.random((n, 1)) < 0.4)
    values = np.cumsum(steps, axis=0)
    keep = kf.reduce_keys(values, tol)
    assert keep[0] == 0 and keep[-1] == n - 1 and np.all(np.diff(keep) > 0)
    for a, c in zip(keep[:-1], keep[1:], strict=True):
        if c - a > 1:
            assert kf.lerp_error(values, a, c) <= tol + 1e-12
    # rotations: a random walk of unit quaternions
    axis_angle = np.cumsum(rng.normal(0, 5 * tol, (n, 3)), axis=0)
    quats = np.array([pin.Quaternion(pin.exp3(w)).coeffs() for w in axis_angle])
    keep = kf.reduce_keys(quats, tol, rotation=True)
    for a, c in zip(keep[:-1], keep[1:], strict=True):
        for i in range(a + 1, c):
            s = (i - a) / (c - a)
            approx = kf.slerp(quats[a], quats[c], np.array([s]))[0]
            angle = 2 * np.arccos(min(1.0, abs(float(approx @ quats[i]))))
            assert angle <= tol + 1e-9


def test_constant_and_linear_tracks_collapse_to_their_ends():
    line = np.outer(np.arange(50.0), [0.1, -0.2, 0.05])
    assert kf.reduce_keys(line, 1e-6).tolist() == [0, 49]
    assert kf.reduce_keys(np.ones((30, 4)), 1e-6, rotation=True).tolist() == [0, 29]
    assert kf.reduce_keys(np.zeros((1, 3)), 1e-3).tolist() == [0]
