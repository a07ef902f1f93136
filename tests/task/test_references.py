"""Switchable references: holds, trajectories, vectorised samples, and swaps seen at once by a
prefetching sampler."""

import numpy as np

from wbc.control.rate_limited import RateLimited
from wbc.planning.quintic import JointTrajectory
from wbc.references import BaseReference, JointReference

NAMES = ("a", "b")


def test_hold_then_trajectory_then_its_end():
    ref = JointReference(NAMES, np.array([0.1, 0.2]))
    q, v, a = ref.sample(3.0)
    assert np.allclose(q, [0.1, 0.2]) and not v.any() and not a.any()
    qs, vs, _ = ref.sample(np.array([0.0, 1.0, 2.0]))
    assert qs.shape == (3, 2) and np.allclose(qs, [0.1, 0.2]) and not vs.any()
    traj = JointTrajectory.quintic(NAMES, [0.1, 0.2], [0.5, -0.2], 1.0, 2.0, t0=1.0)
    ref.set(traj)
    assert np.allclose(ref.sample(1.0)[0], [0.1, 0.2])
    assert np.allclose(ref.sample(traj.t_end + 5.0)[0], [0.5, -0.2])
    assert np.allclose(ref.q_final, [0.5, -0.2])


def test_a_prefetching_sampler_sees_a_swap_on_its_next_tick():
    ref = JointReference(NAMES, np.zeros(2))
    sampler = RateLimited(ref, rate_hz=200.0, mode="hold", prefetch=64)
    assert np.allclose(sampler.sample(0.0)[0], 0.0)  # prefetches 64 ticks of the hold
    ref.hold(np.array([1.0, -1.0]))
    assert np.allclose(sampler.sample(0.005)[0], [1.0, -1.0])  # not the stale block
    traj = JointTrajectory.quintic(NAMES, [1.0, -1.0], [0.0, 0.0], 1.0, 2.0, t0=0.01)
    ref.set(traj)
    q, _, _ = sampler.sample(0.5)
    assert np.allclose(q, traj.sample(0.5)[0])


def test_base_reference_holds_and_vectorises():
    ref = BaseReference(np.array([1.0, 2.0, 0.5]))
    assert ref.sample(0.0) == (1.0, 2.0, 0.5, 0.0, 0.0)
    x, y, yaw, v, w = ref.sample(np.array([0.0, 1.0]))
    assert np.allclose(x, 1.0) and np.allclose(yaw, 0.5) and not v.any() and not w.any()
    version = ref.version
    ref.hold(np.array([0.0, 0.0, 0.0]))
    assert ref.version == version + 1 and not ref.moving
