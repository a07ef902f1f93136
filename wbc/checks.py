"""Argument checks at the edges of the public API (one implementation, shared).

Each check converts an argument to the type the code below it needs, or raises
:class:`~wbc.errors.InvalidInputError` whose message names the argument and says what was
expected, e.g. ``q must have shape (23,), got (3,)`` or ``yaw must be finite, got inf``. Callers
pass the argument's name as the user sees it (``"Simulator.step: tau"``, ``"center_xy"``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from wbc.errors import InvalidInputError

__all__ = ["finite_scalar", "finite_vector", "instance_of", "name"]


def finite_scalar(name: str, value: Any, lo: float = -math.inf, hi: float = math.inf) -> float:
    """``value`` as a finite float in ``[lo, hi]``.

    Raises:
        InvalidInputError: Not a number (booleans and strings included), NaN/inf, out of range.
    """
    if isinstance(value, (bool, np.bool_, str, bytes)):
        raise InvalidInputError(f"{name} must be a number, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"{name} must be a number, got {_short(value)}") from None
    if not math.isfinite(x):
        raise InvalidInputError(f"{name} must be finite, got {x}")
    if not lo <= x <= hi:
        raise InvalidInputError(f"{name} must be in [{lo:g}, {hi:g}], got {x:g}")
    return x


def finite_vector(name: str, value: Any, n: int | None = None) -> np.ndarray:
    """``value`` as a new 1-D float array of finite entries (of length ``n`` when given).

    Raises:
        InvalidInputError: Not numbers, the wrong shape, or NaN/inf entries.
    """
    if isinstance(value, (str, bytes)):
        raise InvalidInputError(f"{name} must be numbers, got {_short(value)}")
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError):
        raise InvalidInputError(f"{name} must be numbers, got {_short(value)}") from None
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        want = f"({n},)" if n is not None else "(n,)"
        raise InvalidInputError(f"{name} must have shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        bad = np.flatnonzero(~np.isfinite(arr))
        raise InvalidInputError(f"{name} has NaN or infinite entries (at index "
                                f"{', '.join(map(str, bad[:5]))})")
    return arr


def instance_of(name: str, value: Any, cls: type | tuple[type, ...], hint: str = "") -> Any:
    """``value`` itself when it is an instance of ``cls``."""
    if not isinstance(value, cls):
        kinds = cls if isinstance(cls, tuple) else (cls,)
        expected = " or ".join(k.__name__ for k in kinds)
        raise InvalidInputError(f"{name} must be a {expected}{hint}, got "
                                f"{type(value).__name__}")
    return value


def name(kind: str, value: Any) -> str:
    """``value`` when it is a string (a joint, frame, group... name)."""
    if not isinstance(value, str):
        raise InvalidInputError(f"{kind} must be a name (str), got {type(value).__name__} "
                                f"{_short(value)}")
    return value


def _short(value: Any, limit: int = 60) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."
