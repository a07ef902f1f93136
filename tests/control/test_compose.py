"""compose(): controllers over disjoint joints add up."""

from __future__ import annotations

import numpy as np
import pytest

from wbc.control.compose import compose
from wbc.errors import InvalidInputError
from wbc.state import State


class Const:
    def __init__(self, idx, value, nv=5):
        self.idx_v = np.array(idx)
        self.value, self.nv, self.resets = value, nv, 0

    def command(self, t, state):
        tau = np.zeros(self.nv)
        tau[self.idx_v] = self.value
        return tau

    def reset(self):
        self.resets += 1


def test_sum_of_disjoint_controllers():
    a, b = Const([0, 1], 1.0), Const([3], 2.0)
    c = compose(a, b)
    tau = c.command(0.0, State(0.0, np.zeros(5), np.zeros(5)))
    np.testing.assert_array_equal(tau, [1, 1, 0, 2, 0])
    np.testing.assert_array_equal(c.idx_v, [0, 1, 3])
    c.reset()
    assert a.resets == b.resets == 1


def test_overlapping_joints_are_refused():
    with pytest.raises(InvalidInputError, match="disjoint"):
        compose(Const([0, 1], 1.0), Const([1, 2], 1.0))
    with pytest.raises(InvalidInputError, match="command"):
        compose(object())
    with pytest.raises(InvalidInputError):
        compose()
