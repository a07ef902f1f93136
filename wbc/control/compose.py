"""Composition of controllers that drive disjoint joints: their efforts add.

``compose(arm_ct, head_pid, base_tracker)`` is a controller whose ``command(t, state)`` is the
sum of the parts' (each part writes only its own joints' entries and zeros elsewhere, so the sum
is the concatenation). Parts that expose ``idx_v`` (the v indices they drive) are checked for
overlap at construction.

Speed (the sum runs every simulation step): a part with ``add_command(t, state, tau)`` adds its
effort into the one output array in place (wbc's controllers do); any other part's
``command(t, state)`` is added to it.
"""

from __future__ import annotations

from collections.abc import Callable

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
        self._adders = tuple(_adder(c) for c in controllers)

    def command(self, t: float, state: State) -> np.ndarray:
        """The sum of the parts' efforts (nv,) [N m | N] at time t [s]."""
        tau = np.zeros(state.v.shape[0])
        for add in self._adders:
            add(t, state, tau)
        return tau

    def add_command(self, t: float, state: State, tau: np.ndarray) -> None:
        """Add the sum of the parts' efforts to ``tau`` (nv,) in place."""
        for add in self._adders:
            add(t, state, tau)

    def reset(self) -> None:
        """Reset every part that has a ``reset()`` (integrators, filters, held samples)."""
        for c in self.controllers:
            if callable(getattr(c, "reset", None)):
                c.reset()


def _adder(controller) -> Callable[[float, State, np.ndarray], None]:
    """``add(t, state, tau)``: the part's ``add_command``, or its ``command`` added to tau."""
    add = getattr(controller, "add_command", None)
    if callable(add):
        return add

    def add_returned(t: float, state: State, tau: np.ndarray) -> None:
        tau += controller.command(t, state)

    return add_returned


def compose(*controllers) -> Composite:
    """A controller that sums ``controllers`` (disjoint joints); see :class:`Composite`."""
    return Composite(*controllers)
