"""Angles: the one wrapping convention of wbc.

Every angle difference that is measured (a yaw error, a continuous joint's error) is wrapped to
[-pi, pi): ``wrap_angle(a) = a + pi mod 2 pi - pi``. The function is compiled with numba so the
numba kernels (IK, joint controllers) call the same code as Python does.
"""

from __future__ import annotations

import numbers

import numba
import numpy as np

__all__ = ["unwrap_near", "wrap_angle"]


@numba.njit(cache=True)
def _wrap(angle):
    return np.mod(angle + np.pi, 2.0 * np.pi) - np.pi


def wrap_angle(angle):
    """``angle`` [rad] wrapped to [-pi, pi): a float for a number, an array for an array."""
    if isinstance(angle, numbers.Real):
        return float(_wrap(float(angle)))
    return _wrap(np.asarray(angle, dtype=float))


def unwrap_near(angle: float, near: float) -> float:
    """The angle ``angle + 2 pi k`` closest to ``near`` [rad]."""
    return float(near + wrap_angle(angle - near))


kernel_wrap = _wrap  # for numba kernels: the same function, callable from nopython code
