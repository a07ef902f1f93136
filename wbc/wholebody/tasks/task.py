"""The contract of a whole-body task: an error and its Jacobian in the reduced velocities nu.

A task names a quantity that should vanish, the error e(q) (m,), and its rate along the robot's
admissible motion, ``de/dt = J(q) nu + e_t`` where nu = (v, omega, joint rates) and e_t is the
rate the target's own motion adds (the feed-forward). At velocity level the task asks for

    J nu = -gain e + f,        f = -e_t (the feed-forward, :meth:`Task.feedforward`)

so that the error decays as ``e_dot = -gain e`` (time constant 1 / gain [s]), and its cost in the
QP is ``weight^2 ||J nu + gain e - f||^2``. A fulfilled task (e = 0, a static target) asks for
J nu = 0. Subclasses implement :meth:`error` and :meth:`jacobian`; :meth:`feedforward` is zero
unless the target moves.
"""

from __future__ import annotations

import abc

import numpy as np

from wbc.configuration import Configuration
from wbc.errors import InvalidInputError

__all__ = ["Task", "check_gain_weight"]


def check_gain_weight(owner: str, gain: float, weight) -> tuple[float, np.ndarray | float]:
    """Validate a task's gain (finite, >= 0 [1/s]) and weight (finite, >= 0, scalar or per row).

    Raises:
        InvalidInputError: naming ``owner`` and the bad field.
    """
    if not (isinstance(gain, (int, float, np.floating)) and not isinstance(gain, bool)
            and np.isfinite(gain) and gain >= 0):
        raise InvalidInputError(f"{owner}.gain: expected a number >= 0 [1/s], got {gain!r}")
    w = np.array(weight, dtype=float)
    if w.ndim > 1 or not np.all(np.isfinite(w)) or np.any(w < 0):
        raise InvalidInputError(f"{owner}.weight: expected numbers >= 0 (a scalar or one per "
                                f"error row), got {weight!r}")
    return float(gain), (float(w) if w.ndim == 0 else w)


class Task(abc.ABC):
    """A task: error e(q), Jacobian J = de/dnu, gain [1/s] and weight (module docstring).

    Args:
        gain: Feedback gain [1/s]: the error decays as ``exp(-gain t)``.
        weight: Cost weight (scalar, or one per error row) [cost]/[unit of e].

    Raises:
        InvalidInputError: A negative or non-finite gain or weight.
    """

    def __init__(self, gain: float = 1.0, weight=1.0):
        self.gain, self.weight = check_gain_weight(type(self).__name__, gain, weight)

    @abc.abstractmethod
    def error(self, conf: Configuration) -> np.ndarray:
        """The error e(q) (m,) at the configuration, zero when the task is fulfilled."""

    @abc.abstractmethod
    def jacobian(self, conf: Configuration) -> np.ndarray:
        """J (m, n_nu): ``de/dt = J nu`` for a static target."""

    def feedforward(self, conf: Configuration) -> np.ndarray | None:
        """Feed-forward f (m,): the rate J nu must add to follow a moving target (None: zero)."""
        return None

    @property
    def active(self) -> bool:
        """Whether any weight is nonzero (a task weighted 0 adds nothing to a QP's cost)."""
        w = self.weight
        if isinstance(w, np.ndarray):
            return bool(w.any())
        return w != 0.0

    def terms(self, conf: Configuration) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        """``(e, J, f)`` at conf: :meth:`error`, :meth:`jacobian`, :meth:`feedforward` (a task
        whose three share work, e.g. a pose error's log, computes it once here)."""
        return self.error(conf), self.jacobian(conf), self.feedforward(conf)

    def residual(self, conf: Configuration) -> tuple[np.ndarray, np.ndarray]:
        """``(A, b)`` of the weighted least-squares term ``||A nu - b||^2`` of this task.

        ``A = W J``, ``b = W (f - gain e)`` with W the diagonal of weights.
        """
        e, J, f = self.terms(conf)
        b = -self.gain * e
        if f is not None:
            b += f
        w = self.weight
        if isinstance(w, np.ndarray) and w.ndim:
            return w[:, None] * J, w * b
        return w * J, w * b
