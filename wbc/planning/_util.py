"""Input checks shared by the trajectory modules (private)."""

from __future__ import annotations

import numpy as np

from wbc.errors import InvalidInputError


def sample_times(t) -> tuple[np.ndarray, bool]:
    """The times a ``sample(t)`` call asks for: ``(t as a 1-D float array [s], t was a scalar)``.

    Raises:
        InvalidInputError: ``t`` is not a finite time or a 1-D array of finite times.
    """
    try:
        t_arr = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"t must be a time [s] or times, got {t!r:.60}") from None
    scalar = t_arr.ndim == 0
    t_arr = np.atleast_1d(t_arr)
    if t_arr.ndim != 1 or not np.all(np.isfinite(t_arr)):
        raise InvalidInputError("t must be a finite time or a 1-D array of finite times")
    return t_arr, scalar
