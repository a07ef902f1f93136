"""Keyframe reduction for animation tracks that a viewer interpolates linearly.

THREE.js plays a vector track by linear interpolation between keys and a quaternion track by
slerp. :func:`reduce_keys` picks the keys to keep so that this interpolation reproduces every
dropped key within a tolerance: a distance [m] for vectors, a rotation angle [rad] for unit
quaternions (any component order; q and -q are the same rotation).
"""

from __future__ import annotations

import numpy as np


def slerp(qa: np.ndarray, qb: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Row-wise slerp of unit quaternions (any component order) at fractions s in [0, 1]."""
    qa = np.atleast_2d(qa)
    qb = np.atleast_2d(qb).copy()
    s = np.asarray(s, dtype=float).reshape(-1, 1)
    dot = np.sum(qa * qb, axis=1, keepdims=True)
    qb[dot[:, 0] < 0] *= -1.0
    dot = np.abs(dot).clip(max=1.0)
    theta = np.arccos(dot)
    sin_t = np.sin(theta)
    small = sin_t[:, 0] < 1e-6
    wa = np.where(small[:, None], 1.0 - s, np.sin((1.0 - s) * theta) / np.where(small[:, None],
                                                                               1.0, sin_t))
    wb = np.where(small[:, None], s, np.sin(s * theta) / np.where(small[:, None], 1.0, sin_t))
    out = wa * qa + wb * qb
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def lerp_error(values: np.ndarray, a: int, c: int) -> float:
    """Largest distance between keys a+1..c-1 and the line from key a to key c."""
    s = np.arange(1, c - a) / (c - a)
    approx = values[a] + s[:, None] * (values[c] - values[a])
    diff = approx - values[a + 1:c]
    return float(np.sqrt(np.max(np.einsum("ij,ij->i", diff, diff))))


def slerp_error(values: np.ndarray, a: int, c: int) -> float:
    """Largest rotation angle [rad] between keys a+1..c-1 and the slerp from key a to key c."""
    qa, qb = values[a], values[c]
    d = float(qa @ qb)
    if d < 0.0:
        qb, d = -qb, -d
    theta = np.arccos(min(d, 1.0))
    s = np.arange(1, c - a) / (c - a)
    if theta < 1e-6:
        approx = qa + s[:, None] * (qb - qa)
        approx /= np.linalg.norm(approx, axis=1, keepdims=True)
    else:
        approx = (np.sin((1.0 - s) * theta)[:, None] * qa
                  + np.sin(s * theta)[:, None] * qb) / np.sin(theta)
    dots = np.abs(np.einsum("ij,ij->i", approx, values[a + 1:c]))
    return float(2.0 * np.arccos(min(float(dots.min()), 1.0)))


def reduce_keys(values: np.ndarray, tolerance: float, rotation: bool = False) -> np.ndarray:
    """Indices of the keys to keep so that interpolating between kept keys (lerp, or slerp
    when ``rotation``) reproduces every dropped key within ``tolerance`` (m or rad).

    Greedy: from the last kept key a, find a long segment [a, c] whose inner keys are all
    reproduced (doubling its length while it fits, then bisecting between the last fit and the
    first misfit), keep c, repeat. Every segment is checked, so the bound holds; the first and
    last keys are always kept. Cost O(n log n) per track.
    """
    n = len(values)
    if n <= 2:
        return np.arange(n)
    error = slerp_error if rotation else lerp_error

    def fits(a: int, c: int) -> bool:
        return c - a < 2 or error(values, a, c) <= tolerance

    keep = [0]
    a = 0
    while a < n - 1:
        good, step = a + 1, 1
        while good < n - 1:  # gallop
            c = min(a + 2 * step, n - 1)
            if not fits(a, c):
                bad = c
                break
            good, step = c, 2 * step
        else:
            bad = None
        if bad is not None:
            while bad - good > 1:  # bisect between the last fit and the first misfit
                mid = (good + bad) // 2
                if fits(a, mid):
                    good = mid
                else:
                    bad = mid
        keep.append(good)
        a = good
    return np.array(keep)
