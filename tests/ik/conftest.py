"""Fixtures of the IK tests: the Fetch arm (our model), the Panda arm, seeded targets."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.ik import get_chain

SHARED = Path(__file__).resolve().parents[2].parent / "shared"
FETCH_ARM = ("torso_lift_link", "gripper_link")
PANDA_ARM = ("panda_link0", "panda_link8")
EPS = 1e-5


def panda_urdf() -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if str(f).endswith("panda_description/urdf/panda.urdf"):
            return Path(dist.locate_file(f))
    pytest.skip("example-robot-data has no panda.urdf")


@pytest.fixture(scope="session")
def fetch():
    return wbc.load_robot("fetch")


@pytest.fixture(scope="session")
def panda_model() -> pin.Model:
    return pin.buildModelFromUrdf(str(panda_urdf()))


def random_targets(chain, n: int, seed: int):
    """n (q_true, T_base_target) pairs with q_true uniform within the limits."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        q = chain.random(rng)
        out.append((q, chain.fk(q)))
    return out


def assert_solution(chain, result, T_base_target, eps=EPS, tolerances=None):
    """The result is a success, within limits, continuous joints wrapped, and passes FK."""
    assert result.success, result
    q = result.q
    assert q.shape == (chain.n,)
    assert chain.within_limits(q)
    c = chain.continuous
    assert np.all(q[c] >= -np.pi) and np.all(q[c] < np.pi)
    e = chain.error_twist(q, T_base_target)
    if tolerances is not None:
        e = np.where(np.abs(e) <= np.asarray(tolerances), 0.0, e)
    assert np.max(np.abs(e)) <= eps, e


@pytest.fixture(scope="session")
def fetch_chain(fetch):
    return get_chain(fetch, *FETCH_ARM)


# Tests bound the solvers by iterations, not wall time: an answer must not depend on how loaded
# the machine is (the benchmark measures the 5 ms budget). The timeout is a safety net only.
BUDGET = {"timeout": 30.0, "max_iterations": 10_000}
