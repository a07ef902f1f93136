"""Input checks shared by the trajectory modules (private)."""

from __future__ import annotations

import math

import numpy as np

from wbc.errors import InvalidInputError


def finite_scalar(name: str, value) -> float:
    """``value`` as a finite float; :class:`InvalidInputError` naming ``name`` otherwise."""
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a number, got {value!r}") from exc
    if not math.isfinite(x):
        raise InvalidInputError(f"{name} must be finite, got {x}")
    return x


def sample_times(t) -> tuple[np.ndarray, bool]:
    """The times a ``sample(t)`` call asks for: ``(t as a 1-D float array [s], t was a scalar)``.

    Raises:
        InvalidInputError: ``t`` is not a finite time or a 1-D array of finite times.
    """
    t_arr = np.asarray(t, dtype=float)
    scalar = t_arr.ndim == 0
    t_arr = np.atleast_1d(t_arr)
    if t_arr.ndim != 1 or not np.all(np.isfinite(t_arr)):
        raise InvalidInputError("t must be a finite time or a 1-D array of finite times")
    return t_arr, scalar
