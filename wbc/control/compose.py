"""Composition of controllers that drive disjoint joints: their efforts add.

``compose(arm_ct, head_pid, base_tracker)`` is a controller whose ``command(t, state)`` is the
sum of the parts' (each part writes only its own joints' entries and zeros elsewhere, so the sum
is the concatenation). Parts that expose ``idx_v`` (the v indices they drive) are checked for
overlap at construction.
"""

from __future__ import annotations

import numpy as np

from wbc.errors import InvalidInputError
from wbc.state import State

__all__ = ["Composite", "compose"]


class Composite:
    """Sum of controllers over disjoint joint sets.

    Args:
        *controllers: Objects with ``command(t, state) -> tau (nv,)``; ``reset()`` is called on
            those that have it.

    Raises:
        InvalidInputError: No controllers, an object without ``command``, or two controllers
            that declare (``idx_v``) the same joint.
    """

    def __init__(self, *controllers):
        if not controllers:
            raise InvalidInputError("compose: give at least one controller")
        owner: dict[int, int] = {}
        for k, c in enumerate(controllers):
            if not callable(getattr(c, "command", None)):
                raise InvalidInputError(f"compose: {c!r} has no command(t, state) method")
            for i in np.asarray(getattr(c, "idx_v", ()), dtype=int).tolist():
                if i in owner:
                    raise InvalidInputError(
                        f"compose: controllers {owner[i]} ({type(controllers[owner[i]]).__name__}) "
                        f"and {k} ({type(c).__name__}) both drive v index {i}; joint sets must "
                        "be disjoint")
                owner[i] = k
        self.controllers = tuple(controllers)
        self.idx_v = np.array(sorted(owner), dtype=np.int64)

    def command(self, t: float, state: State) -> np.ndarray:
        """The sum of the parts' efforts (nv,) [N m | N] at time t [s]."""
        first, *rest = self.controllers
        tau = np.array(first.command(t, state), dtype=float)
        for c in rest:
            tau += c.command(t, state)
        return tau

    def reset(self) -> None:
        """Reset every part that has a ``reset()`` (integrators, filters, held samples)."""
        for c in self.controllers:
            if callable(getattr(c, "reset", None)):
                c.reset()


def compose(*controllers) -> Composite:
    """A controller that sums ``controllers`` (disjoint joints); see :class:`Composite`."""
    return Composite(*controllers)
