"""The contract of a whole-body limit: linear inequalities on the reduced velocities nu.

A limit states what the robot must not do as ``G nu <= h`` (G: (m, n_nu), h: (m,)) at a
configuration, for a control period dt [s]. Most limits bound a quantity g(q) or its rate:
then G is g's Jacobian along the admissible motion (``dg/dt = G nu``) and h what may still be
spent of the margin. Each row has a name (:attr:`Limit.rows`, e.g. ``"q_max[elbow_flex_joint]"``)
so that an infeasible QP can say which constraints conflict.

Adding a limit (e.g. a distance between collision pairs, ``-J_d nu <= gain (d - d_min)``):
subclass :class:`Limit`, name its rows in :attr:`rows` (fixed at construction: the QP keeps its
shape every tick) and return ``(G, h)`` from :meth:`inequalities`. A row that does not bind
this tick keeps its place with a large h.
"""

from __future__ import annotations

import abc

import numpy as np

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError

__all__ = ["Limit", "check_scale"]


def check_scale(owner: str, scale: float) -> float:
    """A limit's ``scale``, the fraction of the robot's limit it uses, checked to lie in (0, 1].

    Raises:
        InvalidInputError: naming ``owner``'s scale and what was given.
    """
    if not (isinstance(scale, (int, float, np.floating)) and not isinstance(scale, bool)
            and np.isfinite(scale) and 0 < scale <= 1):
        raise InvalidInputError(f"{owner}.scale: expected a number in (0, 1], got {scale!r}")
    return float(scale)


class Limit(abc.ABC):
    """A set of inequalities ``G nu <= h`` with named rows (module docstring)."""

    @property
    @abc.abstractmethod
    def rows(self) -> tuple[str, ...]:
        """One name per inequality, in the order of G's rows."""

    @abc.abstractmethod
    def inequalities(self, conf: Configuration, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """``(G (m, n_nu), h (m,))`` at the configuration, for a period dt [s]."""
