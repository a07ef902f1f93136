"""RateLimited (200 Hz command stream) and Hold references."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wbc.control.rate_limited import RateLimited
from wbc.errors import InvalidInputError
from wbc.references import Hold


class Cubic:
    """q = t^3 per joint (times a scale); vectorised like JointTrajectory."""

    def __init__(self, scale=(1.0, 2.0)):
        self.scale = np.asarray(scale)
        self.calls = 0

    def sample(self, t):
        self.calls += 1
        t = np.asarray(t, dtype=float)
        if t.ndim == 0:
            return self.scale * t**3, self.scale * 3 * t**2, self.scale * 6 * t
        return (t[:, None] ** 3 * self.scale, 3 * t[:, None] ** 2 * self.scale,
                6 * t[:, None] * self.scale)


class ScalarOnly(Cubic):
    def sample(self, t):
        if np.ndim(t) != 0:
            raise TypeError("scalar times only")
        return super().sample(t)


def test_hold_mode_keeps_the_tick_sample():
    ref = RateLimited(Cubic(), rate_hz=200.0, mode="hold")
    q0 = ref.sample(0.010)[0].copy()
    for t in (0.011, 0.012, 0.0149):
        np.testing.assert_array_equal(ref.sample(t)[0], q0)
    assert not np.allclose(ref.sample(0.015)[0], q0)
    np.testing.assert_allclose(ref.sample(0.0151)[0], Cubic().sample(0.015)[0])


def test_extrapolate_mode_uses_the_sample_derivatives():
    ref = RateLimited(Cubic(), rate_hz=200.0, mode="extrapolate")
    s = 0.003
    q, v, a = ref.sample(0.010 + s)
    q0, v0, a0 = Cubic().sample(0.010)
    np.testing.assert_allclose(q, q0 + v0 * s + 0.5 * a0 * s * s)
    np.testing.assert_allclose(v, v0 + a0 * s)
    np.testing.assert_allclose(a, a0)
    # the error is third order: jerk s^3 / 6
    exact = Cubic().sample(0.010 + s)[0]
    np.testing.assert_allclose(q - exact, -np.array([1.0, 2.0]) * s**3, rtol=1e-9)


def test_prefetch_gives_the_same_samples_with_fewer_calls():
    fast, slow = Cubic(), ScalarOnly()
    a = RateLimited(fast, 200.0, "extrapolate", prefetch=32)
    b = RateLimited(slow, 200.0, "extrapolate")
    for k in range(400):
        t = k * 1e-3
        for x, y in zip(a.sample(t), b.sample(t), strict=True):
            np.testing.assert_allclose(x, y, rtol=1e-12, atol=1e-15)
    assert fast.calls <= 400 * 200e-3 / 32 + 2  # one call per block of 32 ticks
    assert slow.calls >= 80


def test_infinite_rate_passes_through_and_validation():
    ref = RateLimited(Cubic(), rate_hz=math.inf)
    np.testing.assert_allclose(ref.sample(0.0123)[0], Cubic().sample(0.0123)[0])
    with pytest.raises(InvalidInputError, match="valid modes"):
        RateLimited(Cubic(), mode="linear")
    with pytest.raises(InvalidInputError, match="rate_hz"):
        RateLimited(Cubic(), rate_hz=0.0)
    with pytest.raises(InvalidInputError, match="sample"):
        RateLimited(object())


def test_hold_reference():
    h = Hold([0.1, -0.2])
    q, v, a = h.sample(123.0)
    np.testing.assert_array_equal(q, [0.1, -0.2])
    assert not v.any() and not a.any()
    with pytest.raises(InvalidInputError):
        Hold([np.nan])
