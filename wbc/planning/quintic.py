"""Quintic joint-space trajectories: synchronised, time-optimal within limits, via points.

One segment of joint ``i`` over local time ``tau = t - t_start`` in ``[0, T]`` [s] is

    q_i(tau) = c0 + c1 tau + c2 tau^2 + c3 tau^3 + c4 tau^4 + c5 tau^5      [rad or m]

and the six coefficients follow from the six boundary conditions q, v, a at ``tau = 0`` and
``tau = T`` (the 6x6 linear system, :func:`quintic_coefficients`, or its closed form,
:func:`quintic_coefficients_closed_form`). Rest to rest (v = a = 0 at both ends) this is

    q(s) = q0 + dq (10 s^3 - 15 s^4 + 6 s^5),   s = tau / T,   dq = q1 - q0,

whose peaks are ``|v|max = 15/8 |dq|/T`` (at s = 1/2), ``|a|max = 10/sqrt(3) |dq|/T^2`` (at
s = 1/2 -+ sqrt(3)/6) and ``|j|max = 60 |dq|/T^3`` (at s = 0, 1), so the shortest duration
within the limits is closed form (:func:`rest_to_rest_min_duration`).

Synchronisation: every joint of a segment shares one duration, the shortest that keeps EVERY
joint within its velocity, acceleration and (optional) jerk limits.

General boundary values (:func:`min_duration`): the peaks of |v|, |a|, |j| over the segment are
exact (the polynomial at the ends and at the real roots of its derivative in [0, T]). Feasibility
is NOT monotone in T in general: with nonzero boundary accelerations the velocity grows like
``a T`` for long T (too slow is infeasible too), and windows can open and close. What is done:
a geometric scan of T with ratio 1.01 (upwards, in blocks) from the necessary lower bound
``max(|dq|/v_max, |v1 - v0|/a_max, |a1 - a0|/j_max)`` (mean-value theorem) up to 100 times a
characteristic time, then Brent's method on the worst peak/limit ratio (continuous in T) between
the last infeasible and the first feasible scan point. The result is always feasible and is the
smallest feasible T except when a feasible window narrower than 1 % of T lies below it.
Rest-to-rest segments use the closed form.

Scaling: ``scale`` in (0, 1] time-stretches the motion: the limits become ``scale v_max``,
``scale^2 a_max``, ``scale^3 j_max``, so a rest-to-rest duration is exactly ``T_min / scale``.

Via points (:meth:`JointTrajectory.through`): a piecewise quintic through waypoints with
continuous q, v and a. Heuristic for the unknown interior states: acceleration 0, velocity the
mean of the two adjacent segment slopes ``dq_k / T_k`` when they have the same sign and 0 where a
joint reverses or holds still; the durations start at the rest-to-rest optimum and are refined
three times (slopes -> velocities -> shortest durations within limits for those velocities).
The two ends are at rest.

Continuous (unbounded revolute) joints are the caller's business: pass targets that are already
unwrapped (e.g. ``q1 = q0 + wrap(q1 - q0)`` for the short way round); nothing is wrapped here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from wbc.checks import finite_scalar
from wbc.errors import InvalidInputError
from wbc.planning._util import sample_times

__all__ = [
    "JointTrajectory",
    "min_duration",
    "quintic_coefficients",
    "quintic_coefficients_closed_form",
    "quintic_peaks",
    "rest_to_rest_coefficients",
    "rest_to_rest_min_duration",
]

#: Ratio between consecutive durations of the feasibility scan in :func:`min_duration`.
_SCAN_RATIO = 1.01
#: Durations evaluated per vectorised block of the scan.
_SCAN_BLOCK = 64
#: The scan stops at this multiple of the characteristic time of the motion.
_SCAN_SPAN = 100.0
#: Peak-to-limit ratios up to 1 + this count as within the limit (round-off of the peaks).
_FEAS_TOL = 1e-12
#: Refinement passes of the via-point velocity heuristic.
_VIA_ITERATIONS = 3


# ---------------------------------------------------------------------------- validation


def _vector(name: str, value, n: int | None = None) -> np.ndarray:
    """``value`` as a finite float vector (a scalar is broadcast to ``n`` entries)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be numbers, got {value!r}") from exc
    if arr.ndim == 0 and n is not None:
        arr = np.full(n, float(arr))
    arr = np.atleast_1d(arr)
    if arr.ndim != 1:
        raise InvalidInputError(f"{name} must be a scalar or a 1-D vector, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise InvalidInputError(f"{name} has {arr.shape[0]} entries but there are {n} joints")
    if not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"{name} must be finite (no NaN or inf), got {arr.tolist()}")
    if np.any(np.abs(arr) > _VALUE_BOUND):
        raise InvalidInputError(f"{name} must be at most {_VALUE_BOUND:g} in magnitude, got "
                                f"{arr.tolist()}")
    return arr


#: Bound on positions, boundary rates and limits: beyond it durations and coefficients overflow.
_VALUE_BOUND = 1e9
#: Shortest duration of a motion [s]: a tiny motion (|dq| ~ 1e-300) takes this long rather than
#: a duration whose powers underflow (a rest-to-rest motion stays within its limits when slower).
_T_MIN = 1e-6
#: Limits (v_max, a_max, j_max) outside this range describe no real joint and give durations or
#: coefficients that floating point cannot hold (v_max = 1e-200 would sample NaN).
_LIMIT_RANGE = (1e-6, 1e9)


def _limit(name: str, value, n: int) -> np.ndarray:
    arr = _vector(name, value, n)
    if np.any(arr <= 0.0):
        raise InvalidInputError(f"{name} must be positive for every joint, got {arr.tolist()}")
    lo, hi = _LIMIT_RANGE
    if np.any(arr < lo) or np.any(arr > hi):
        raise InvalidInputError(f"{name} must be in [{lo:g}, {hi:g}] for every joint, got "
                                f"{arr.tolist()}")
    return arr


def _duration(value) -> float:
    T = finite_scalar("T", value)
    if T <= 0.0:
        raise InvalidInputError(f"duration T must be positive [s], got {T}")
    return T


def _scaled_limits(n, v_max, a_max, j_max, scale):
    s = finite_scalar("scale", scale)
    if not 0.0 < s <= 1.0:
        raise InvalidInputError(f"scale must be in (0, 1] (1 = fastest), got {s}")
    v = _limit("v_max", v_max, n) * s
    a = _limit("a_max", a_max, n) * s**2
    j = None if j_max is None else _limit("j_max", j_max, n) * s**3
    return v, a, j


# ---------------------------------------------------------------------------- coefficients


def _boundary_matrix(T: float) -> np.ndarray:
    """The 6x6 map from (c0..c5) to (q(0), v(0), a(0), q(T), v(T), a(T))."""
    T2, T3, T4, T5 = T**2, T**3, T**4, T**5
    return np.array(
        [
            [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 2.0, 0.0, 0.0, 0.0],
            [1.0, T, T2, T3, T4, T5],
            [0.0, 1.0, 2.0 * T, 3.0 * T2, 4.0 * T3, 5.0 * T4],
            [0.0, 0.0, 2.0, 6.0 * T, 12.0 * T2, 20.0 * T3],
        ]
    )


def _boundary_stack(q0, v0, a0, q1, v1, a1):
    arrays = [np.asarray(x, dtype=float) for x in (q0, v0, a0, q1, v1, a1)]
    scalar = all(x.ndim == 0 for x in arrays)
    try:
        broadcast = np.broadcast_arrays(*[np.atleast_1d(x) for x in arrays])
    except ValueError as exc:
        shapes = [np.shape(x) for x in (q0, v0, a0, q1, v1, a1)]
        raise InvalidInputError(
            f"boundary values q0, v0, a0, q1, v1, a1 have mismatched shapes {shapes}"
        ) from exc
    B = np.stack(broadcast)  # (6, n)
    if B.ndim != 2:
        raise InvalidInputError(f"boundary values must be scalars or 1-D, got shape {B.shape[1:]}")
    if not np.all(np.isfinite(B)):
        raise InvalidInputError("boundary values must be finite (no NaN or inf)")
    return B, scalar


def quintic_coefficients(q0, v0, a0, q1, v1, a1, T) -> np.ndarray:
    """Coefficients of the quintic meeting six boundary conditions, by the 6x6 linear solve.

    Solves ``M(T) c = (q0, v0, a0, q1, v1, a1)`` with ``M`` the rows of
    ``d^k/dtau^k [1, tau, ..., tau^5]`` (k = 0, 1, 2) at ``tau = 0`` and ``tau = T``; one
    factorisation serves every joint.

    Args:
        q0: Position [rad or m] at ``tau = 0``; a scalar or a vector over joints (every boundary
            value broadcasts together).
        v0: Velocity [rad/s or m/s] at ``tau = 0``.
        a0: Acceleration [rad/s^2 or m/s^2] at ``tau = 0``.
        q1: Position [rad or m] at ``tau = T``.
        v1: Velocity [rad/s or m/s] at ``tau = T``.
        a1: Acceleration [rad/s^2 or m/s^2] at ``tau = T``.
        T: Duration [s], positive.

    Returns:
        ``(6, n)`` coefficients ``c0..c5`` (ascending powers of tau [s]); ``(6,)`` when every
        boundary value is a scalar.

    Raises:
        InvalidInputError: Mismatched shapes, NaN/inf, or ``T <= 0``.
    """
    T = _duration(T)
    B, scalar = _boundary_stack(q0, v0, a0, q1, v1, a1)
    C = np.linalg.solve(_boundary_matrix(T), B)
    return C[:, 0] if scalar else C


def quintic_coefficients_closed_form(q0, v0, a0, q1, v1, a1, T) -> np.ndarray:
    """The same coefficients as :func:`quintic_coefficients`, in closed form.

    With ``h = q1 - q0``::

        c0 = q0,  c1 = v0,  c2 = a0 / 2
        c3 = (20 h - (8 v1 + 12 v0) T - (3 a0 - a1) T^2) / (2 T^3)
        c4 = (-30 h + (14 v1 + 16 v0) T + (3 a0 - 2 a1) T^2) / (2 T^4)
        c5 = (12 h - 6 (v1 + v0) T + (a1 - a0) T^2) / (2 T^5)

    Args and returns as :func:`quintic_coefficients`.
    """
    T = _duration(T)
    B, scalar = _boundary_stack(q0, v0, a0, q1, v1, a1)
    C = _closed_form(B[0], B[1], B[2], B[3], B[4], B[5], T)
    return C[:, 0] if scalar else C


def _closed_form(q0, v0, a0, q1, v1, a1, T):
    """Closed-form coefficients (6, ...) for arrays broadcasting together (T may be an array)."""
    h = q1 - q0
    T2 = T * T
    c3 = (20.0 * h - (8.0 * v1 + 12.0 * v0) * T - (3.0 * a0 - a1) * T2) / (2.0 * T2 * T)
    c4 = (-30.0 * h + (14.0 * v1 + 16.0 * v0) * T + (3.0 * a0 - 2.0 * a1) * T2) / (2.0 * T2 * T2)
    c5 = (12.0 * h - 6.0 * (v1 + v0) * T + (a1 - a0) * T2) / (2.0 * T2 * T2 * T)
    shape = np.broadcast(q0, v0, a0, q1, v1, a1, T).shape
    return np.stack([np.broadcast_to(c, shape) for c in (q0, v0, 0.5 * a0, c3, c4, c5)])


def rest_to_rest_coefficients(q0, q1, T) -> np.ndarray:
    """Closed-form rest-to-rest quintic: ``c3 = 10 dq/T^3``, ``c4 = -15 dq/T^4``, ``c5 = 6 dq/T^5``.

    Args:
        q0: Start position [rad or m] (a scalar or a vector over joints).
        q1: End position [rad or m], same shape as ``q0``.
        T: Duration [s], positive.

    Returns:
        ``(6, n)`` (or ``(6,)`` for scalars) coefficients in ascending powers of tau [s].
    """
    T = _duration(T)
    B, scalar = _boundary_stack(q0, 0.0, 0.0, q1, 0.0, 0.0)
    dq = B[3] - B[0]
    z = np.zeros_like(dq)
    C = np.stack([B[0], z, z, 10.0 * dq / T**3, -15.0 * dq / T**4, 6.0 * dq / T**5])
    return C[:, 0] if scalar else C


# ---------------------------------------------------------------------------- peaks


def _candidate_roots(c: np.ndarray) -> np.ndarray:
    """Real parts of the roots of each row of ascending coefficients ``c`` (K, d + 1).

    Rows whose leading coefficient is negligible are treated as lower degree. Real parts of
    complex roots are returned too: they are only candidates at which a polynomial gets
    evaluated, so extra points never make a maximum wrong.
    """
    K, m = c.shape
    d = m - 1
    out = np.zeros((K, max(d, 0)))
    if d <= 0:
        return out
    scale = np.max(np.abs(c), axis=1)
    lead = c[:, -1]
    full = np.abs(lead) > 1e-12 * scale
    if np.any(full):
        monic = c[full, :-1] / lead[full, None]
        if d == 1:
            roots = -monic
        else:
            comp = np.zeros((monic.shape[0], d, d))
            comp[:, np.arange(1, d), np.arange(d - 1)] = 1.0
            comp[:, :, -1] = -monic
            roots = np.linalg.eigvals(comp).real
        out[full] = roots
    rest = ~full
    if np.any(rest) and d > 1:
        out[rest, : d - 1] = _candidate_roots(c[rest, :-1])
    return out


def _polyval_rows(c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Evaluate row ``k`` of ascending coefficients (K, d+1) at the points ``s[k]`` (K, P)."""
    out = np.zeros_like(s)
    for k in range(c.shape[1] - 1, -1, -1):
        out = out * s + c[:, k, None]
    return out


def _max_abs_unit(f: np.ndarray) -> np.ndarray:
    """``max |f(s)|`` over s in [0, 1] for each row of ascending coefficients ``f`` (K, d+1)."""
    df = f[:, 1:] * np.arange(1, f.shape[1])
    cand = np.clip(_candidate_roots(df), 0.0, 1.0)
    ends = np.broadcast_to(np.array([0.0, 1.0]), (f.shape[0], 2))
    s = np.concatenate([ends, cand], axis=1)
    return np.max(np.abs(_polyval_rows(f, s)), axis=1)


def _normalised_peaks(b: np.ndarray, T) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Peaks of |v|, |a|, |j| of quintics given by normalised coefficients ``b`` (K, 6).

    ``b_k = c_k T^k`` is the polynomial in ``s = tau / T``; then ``v = p'(s) / T``,
    ``a = p''(s) / T^2`` and ``j = p'''(s) / T^3``.
    """
    T = np.broadcast_to(np.asarray(T, dtype=float), b.shape[:1])
    d1 = b[:, 1:] * np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    d2 = d1[:, 1:] * np.array([1.0, 2.0, 3.0, 4.0])
    d3 = d2[:, 1:] * np.array([1.0, 2.0, 3.0])
    return _max_abs_unit(d1) / T, _max_abs_unit(d2) / T**2, _max_abs_unit(d3) / T**3


def quintic_peaks(coefficients, T) -> (tuple[np.ndarray, np.ndarray, np.ndarray]
                                        | tuple[float, float, float]):
    """Exact peaks of |velocity|, |acceleration| and |jerk| of quintic segments over [0, T].

    Each peak is the largest absolute value at the ends and at the real roots in [0, T] of the
    next derivative (found as eigenvalues of the companion matrix).

    Args:
        coefficients: ``(6,)`` or ``(6, n)`` coefficients in ascending powers of tau [s].
        T: Duration [s], positive.

    Returns:
        Three ``(n,)`` arrays (or floats for ``(6,)`` input): peak |v|, |a|, |j|.
    """
    T = _duration(T)
    C = np.asarray(coefficients, dtype=float)
    if C.shape[:1] != (6,) or C.ndim > 2:
        raise InvalidInputError(f"coefficients must have shape (6,) or (6, n), got {C.shape}")
    scalar = C.ndim == 1
    C = np.atleast_2d(C.T)  # (n, 6)
    b = C * T ** np.arange(6)
    peaks = _normalised_peaks(b, T)
    if scalar:
        pv, pa, pj = peaks
        return float(pv[0]), float(pa[0]), float(pj[0])
    return peaks


# ---------------------------------------------------------------------------- durations


def rest_to_rest_min_duration(dq, v_max, a_max, j_max=None) -> float:
    """Shortest common duration [s] of rest-to-rest quintics of displacements ``dq``.

    ``T = max_i max(15/8 |dq_i| / v_max_i, sqrt(10/sqrt(3) |dq_i| / a_max_i),
    cbrt(60 |dq_i| / j_max_i))`` -- at that T the binding limit is met exactly.

    Args:
        dq: Displacements per joint [rad or m].
        v_max: Velocity limit [rad/s or m/s] (scalar or per joint), positive.
        a_max: Acceleration limit [rad/s^2 or m/s^2] (scalar or per joint), positive.
        j_max: Optional jerk limit [rad/s^3 or m/s^3] (scalar or per joint), positive.

    Returns:
        The duration [s]; 0 when nothing moves.
    """
    dq = np.abs(_vector("dq", dq))
    n = dq.shape[0]
    v = _limit("v_max", v_max, n)
    a = _limit("a_max", a_max, n)
    T = np.maximum(15.0 / 8.0 * dq / v, np.sqrt(10.0 / math.sqrt(3.0) * dq / a))
    if j_max is not None:
        T = np.maximum(T, np.cbrt(60.0 * dq / _limit("j_max", j_max, n)))
    return float(np.max(T)) if n else 0.0


def _peak_ratio(T: np.ndarray, B: np.ndarray, v, a, j) -> np.ndarray:
    """Worst peak / limit over joints and derivatives, for each duration in ``T`` (M,)."""
    return np.max(_joint_peak_ratios(T, B, v, a, j), axis=1)


def _joint_peak_ratios(T: np.ndarray, B: np.ndarray, v, a, j) -> np.ndarray:
    """Worst peak / limit over derivatives, per duration in ``T`` (M,) and joint: (M, n)."""
    q0, v0, a0, q1, v1, a1 = (x[None, :] for x in B)
    Tc = T[:, None]
    # Normalised boundary values: p'(0) = v0 T, p''(0) = a0 T^2, likewise at s = 1.
    b = _closed_form(q0, v0 * Tc, a0 * Tc**2, q1, v1 * Tc, a1 * Tc**2, 1.0)  # (6, M, n)
    M, n = b.shape[1:]
    b = np.moveaxis(b, 0, -1).reshape(M * n, 6)
    pv, pa, pj = _normalised_peaks(b, np.repeat(T, n))
    r = np.maximum(pv.reshape(M, n) / v, pa.reshape(M, n) / a)
    if j is not None:
        r = np.maximum(r, pj.reshape(M, n) / j)
    return r


def _general_min_duration(B: np.ndarray, v, a, j) -> float:
    q0, v0, a0, q1, v1, a1 = B
    for name, val, lim in (("v0", v0, v), ("v1", v1, v), ("a0", a0, a), ("a1", a1, a)):
        bad = np.abs(val) > lim * (1.0 + 1e-12)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise InvalidInputError(
                f"boundary {name}[{i}] = {val[i]} exceeds its (scaled) limit {lim[i]}: "
                "no duration can meet it"
            )
    h = np.abs(q1 - q0)
    t_nec = np.maximum(h / v, np.abs(v1 - v0) / a)
    t_char = h / v + np.sqrt(h / a) + (np.abs(v0) + np.abs(v1)) / a + v / a
    if j is not None:
        t_nec = np.maximum(t_nec, np.abs(a1 - a0) / j)
        t_char = t_char + np.cbrt(h / j) + (np.abs(a0) + np.abs(a1)) / j
    t_nec, t_char = float(np.max(t_nec)), float(np.max(t_char))
    t_lo = max(t_nec, 1e-6 * t_char)
    t_hi = max(_SCAN_SPAN * t_char, 2.0 * t_lo)
    Ts = np.geomspace(t_lo, t_hi, int(math.ceil(math.log(t_hi / t_lo) / math.log(_SCAN_RATIO))) + 1)
    # Scan upwards in blocks, stopping at the first block holding a feasible duration.
    k = -1
    best = np.full(B.shape[1], np.inf)  # best ratio of each joint alone, for the error message
    for start in range(0, Ts.shape[0], _SCAN_BLOCK):
        R = _joint_peak_ratios(Ts[start : start + _SCAN_BLOCK], B, v, a, j)
        best = np.minimum(best, np.min(R, axis=0))
        ok = np.max(R, axis=1) <= 1.0 + _FEAS_TOL
        if np.any(ok):
            k = start + int(np.argmax(ok))
            break
    if k < 0:
        i = int(np.argmax(best))
        why = (
            f"joint {i} alone exceeds a limit by a factor of at least {best[i]:.3g}"
            if best[i] > 1.0 + _FEAS_TOL
            else "each joint fits at some duration, but never all at the same one"
        )
        raise InvalidInputError(
            f"no duration in [{t_lo:.3g}, {t_hi:.3g}] s keeps the quintic within the limits for "
            f"these boundary values: {why} (boundary accelerations that push away from the "
            "target make long segments infeasible too); reduce the boundary velocities/"
            "accelerations or use via points"
        )
    if k == 0:
        return float(Ts[0])
    lo, hi = float(Ts[k - 1]), float(Ts[k])

    def excess(T: float) -> float:  # continuous in T; > 0 at lo, <= tol at hi
        return float(_peak_ratio(np.array([T]), B, v, a, j)[0]) - 1.0 - _FEAS_TOL

    if excess(hi) == 0.0:
        return hi
    xtol = 1e-12 * hi
    root = brentq(excess, lo, hi, xtol=xtol)
    for T in (root, root + xtol, root + 4.0 * xtol):  # the feasible side of the crossing
        if T <= hi and excess(T) <= 0.0:
            return T
    return hi


def min_duration(
    q0, q1, v_max, a_max, j_max=None, v0=0.0, a0=0.0, v1=0.0, a1=0.0, scale: float = 1.0
) -> float:
    """Shortest common duration [s] of one synchronised quintic segment within the limits.

    Rest to rest this is :func:`rest_to_rest_min_duration` (closed form); otherwise the scan and
    bisection described in the module docstring (feasibility is not monotone in T).

    Args:
        q0: Start position per joint [rad or m].
        q1: End position per joint [rad or m].
        v_max: Velocity limit [rad/s or m/s] (scalar or per joint), positive.
        a_max: Acceleration limit [rad/s^2 or m/s^2] (scalar or per joint), positive.
        j_max: Optional jerk limit [rad/s^3 or m/s^3].
        v0: Start velocity per joint [rad/s or m/s] (default 0).
        a0: Start acceleration per joint [rad/s^2 or m/s^2] (default 0).
        v1: End velocity per joint [rad/s or m/s] (default 0).
        a1: End acceleration per joint [rad/s^2 or m/s^2] (default 0).
        scale: In (0, 1]; the limits become ``scale v_max, scale^2 a_max, scale^3 j_max``.

    Returns:
        The duration [s]; 0 when nothing moves and every boundary value is 0.

    Raises:
        InvalidInputError: Bad shapes or values, a boundary velocity/acceleration above its
            limit, or no feasible duration found.
    """
    q0 = _vector("q0", q0)
    n = q0.shape[0]
    B = np.stack(
        [
            q0,
            _vector("v0", v0, n),
            _vector("a0", a0, n),
            _vector("q1", q1, n),
            _vector("v1", v1, n),
            _vector("a1", a1, n),
        ]
    )
    v, a, j = _scaled_limits(n, v_max, a_max, j_max, scale)
    return _min_duration_checked(B, v, a, j)


def _min_duration_checked(B, v, a, j) -> float:
    if not np.any(B[[1, 2, 4, 5]]):
        T = rest_to_rest_min_duration(B[3] - B[0], v, a, j)
        return T if T == 0.0 else max(T, _T_MIN)
    return _general_min_duration(B, v, a, j)


# ---------------------------------------------------------------------------- trajectory


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """A piecewise-quintic trajectory of named joints, sampled by controllers.

    Segment ``k`` covers ``t`` in ``[t0 + breaks[k], t0 + breaks[k+1]]`` [s] with
    ``q(t) = sum_p coefficients[k, p] (t - t0 - breaks[k])^p``. Before ``t0`` the sample is the
    start state (q, v, a) and after the end the end state (``q_end``, ``v_end``, ``a_end``;
    v = a = 0 for rest-to-rest motions); jerk is 0 outside ``[t0, t_end]``.

    Build with :meth:`quintic` (one segment) or :meth:`through` (via points). Arrays are
    read-only; equality is identity.

    Attributes:
        joint_names: Names of the n joints, the column order of every array.
        t0: Start time [s].
        breaks: ``(m + 1,)`` segment boundaries relative to ``t0`` [s], from 0 to ``duration``.
        coefficients: ``(m, 6, n)`` polynomial coefficients, ascending powers of local time.
        q_end, v_end, a_end: ``(n,)`` exact end state.
    """

    joint_names: tuple[str, ...]
    t0: float
    breaks: np.ndarray
    coefficients: np.ndarray
    q_end: np.ndarray
    v_end: np.ndarray
    a_end: np.ndarray

    def __post_init__(self):
        names = _names(self.joint_names)
        n = len(names)
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "t0", finite_scalar("t0", self.t0))
        breaks = np.array(self.breaks, dtype=float)
        coeffs = np.array(self.coefficients, dtype=float)
        if breaks.ndim != 1 or breaks.shape[0] < 2 or breaks[0] != 0.0:
            raise InvalidInputError("breaks must be a 1-D array of >= 2 times starting at 0")
        if np.any(np.diff(breaks) < 0.0) or not np.all(np.isfinite(breaks)):
            raise InvalidInputError(f"breaks must be finite and nondecreasing, got {breaks}")
        if coeffs.shape != (breaks.shape[0] - 1, 6, n):
            raise InvalidInputError(
                f"coefficients must have shape {(breaks.shape[0] - 1, 6, n)}, got {coeffs.shape}"
            )
        for arr in (breaks, coeffs):
            arr.setflags(write=False)
        object.__setattr__(self, "breaks", breaks)
        object.__setattr__(self, "coefficients", coeffs)
        for name in ("q_end", "v_end", "a_end"):
            arr = _vector(name, getattr(self, name), n).copy()
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)

    # -- properties

    @property
    def n_joints(self) -> int:
        """Number n of joints the trajectory drives."""
        return len(self.joint_names)

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self.breaks[-1])

    @property
    def t_end(self) -> float:
        """End time ``t0 + duration`` [s]."""
        return self.t0 + self.duration

    @property
    def waypoint_times(self) -> np.ndarray:
        """Absolute times [s] of the segment boundaries (start, via points, end)."""
        return self.t0 + self.breaks

    # -- sampling

    def sample(self, t, derivatives: int = 2):
        """Position, velocity, acceleration (and jerk) at time(s) ``t`` [s].

        Args:
            t: A time or an array of times [s] (absolute, like ``t0``).
            derivatives: 2 for ``(q, v, a)``, 3 for ``(q, v, a, j)``.

        Returns:
            A tuple of arrays, each ``(n,)`` for a scalar ``t`` or ``(len(t), n)`` for an array.
        """
        if derivatives not in (2, 3):
            raise InvalidInputError(f"derivatives must be 2 or 3, got {derivatives!r}")
        t_arr, scalar = sample_times(t)
        tau = t_arr - self.t0
        m = self.coefficients.shape[0]
        idx = np.clip(np.searchsorted(self.breaks, tau, side="right") - 1, 0, m - 1)
        local = np.clip(tau - self.breaks[idx], 0.0, None)[:, None]
        c = self.coefficients[idx]  # (K, 6, n)
        q = (
            (((c[:, 5] * local + c[:, 4]) * local + c[:, 3]) * local + c[:, 2]) * local + c[:, 1]
        ) * local + c[:, 0]
        v = (
            ((5.0 * c[:, 5] * local + 4.0 * c[:, 4]) * local + 3.0 * c[:, 3]) * local
            + 2.0 * c[:, 2]
        ) * local + c[:, 1]
        a = ((20.0 * c[:, 5] * local + 12.0 * c[:, 4]) * local + 6.0 * c[:, 3]) * local + 2.0 * c[
            :, 2
        ]
        j = (60.0 * c[:, 5] * local + 24.0 * c[:, 4]) * local + 6.0 * c[:, 3]
        before = tau < 0.0
        after = tau >= self.duration
        if np.any(before):
            c0 = self.coefficients[0]
            q[before], v[before], a[before] = c0[0], c0[1], 2.0 * c0[2]
        if np.any(after):
            q[after], v[after], a[after] = self.q_end, self.v_end, self.a_end
        j[before | (tau > self.duration)] = 0.0
        out = (q, v, a, j) if derivatives == 3 else (q, v, a)
        return tuple(x[0] for x in out) if scalar else out

    def sample_jerk(self, t):
        """Jerk [/s^3] at time(s) ``t``; shape as :meth:`sample`."""
        return self.sample(t, derivatives=3)[3]

    def peaks(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Exact peaks over the whole trajectory of |v|, |a|, |j| per joint, each ``(n,)``."""
        T = np.diff(self.breaks)
        keep = T > 0.0
        if not np.any(keep):
            z = np.zeros(self.n_joints)
            return z, z.copy(), z.copy()
        C = self.coefficients[keep]  # (m, 6, n)
        Tk = T[keep]
        b = C * (Tk[:, None] ** np.arange(6))[:, :, None]
        m, _, n = b.shape
        peaks = _normalised_peaks(np.moveaxis(b, 1, -1).reshape(m * n, 6), np.repeat(Tk, n))
        return tuple(np.max(p.reshape(m, n), axis=0) for p in peaks)

    # -- constructors

    @classmethod
    def quintic(
        cls,
        joint_names: Sequence[str],
        q0,
        q1,
        v_max,
        a_max,
        j_max=None,
        scale: float = 1.0,
        t0: float = 0.0,
        v0=None,
        a0=None,
        v1=None,
        a1=None,
    ) -> JointTrajectory:
        """One synchronised quintic segment, as short as the limits allow.

        Args:
            joint_names: Names of the n joints.
            q0: Start positions ``(n,)`` [rad or m] (unwrapped for continuous joints).
            q1: End positions ``(n,)`` [rad or m] (unwrapped for continuous joints).
            v_max: Velocity limits [rad/s or m/s], scalar or ``(n,)``, positive.
            a_max: Acceleration limits [rad/s^2 or m/s^2], scalar or ``(n,)``, positive.
            j_max: Optional jerk limits [rad/s^3 or m/s^3], scalar or ``(n,)``.
            scale: In (0, 1]; the limits become ``scale v_max, scale^2 a_max, scale^3 j_max``
                (see the module docstring).
            t0: Start time [s].
            v0: Start velocities ``(n,)`` [rad/s or m/s] (default 0).
            a0: Start accelerations ``(n,)`` [rad/s^2 or m/s^2] (default 0).
            v1: End velocities ``(n,)`` [rad/s or m/s] (default 0).
            a1: End accelerations ``(n,)`` [rad/s^2 or m/s^2] (default 0).

        Raises:
            InvalidInputError: Bad names, shapes, NaN/inf, nonpositive limits, bad scale, or
                boundary values that no duration can satisfy.
        """
        names = _names(joint_names)
        n = len(names)
        z = np.zeros(n)
        B = np.stack(
            [
                _vector("q0", q0, n),
                z if v0 is None else _vector("v0", v0, n),
                z if a0 is None else _vector("a0", a0, n),
                _vector("q1", q1, n),
                z if v1 is None else _vector("v1", v1, n),
                z if a1 is None else _vector("a1", a1, n),
            ]
        )
        v, a, j = _scaled_limits(n, v_max, a_max, j_max, scale)
        T = _min_duration_checked(B, v, a, j)
        return cls._from_segments(names, t0, [B], [T])

    @classmethod
    def through(
        cls,
        joint_names: Sequence[str],
        waypoints,
        v_max,
        a_max,
        j_max=None,
        scale: float = 1.0,
        t0: float = 0.0,
    ) -> JointTrajectory:
        """A piecewise quintic through waypoints, at rest at both ends.

        Velocity and acceleration are continuous at every via point (see the module docstring
        for the velocity heuristic); each segment is the shortest within the limits for its
        boundary values. Consecutive identical waypoints are merged.

        Args:
            joint_names: Names of the n joints.
            waypoints: ``(m + 1, n)`` positions [rad or m], first = start, last = goal, m >= 1.
            v_max: Velocity limits [rad/s or m/s], scalar or ``(n,)``, positive.
            a_max: Acceleration limits [rad/s^2 or m/s^2], scalar or ``(n,)``, positive.
            j_max: Optional jerk limits [rad/s^3 or m/s^3], scalar or ``(n,)``.
            scale: In (0, 1]; the limits become ``scale v_max, scale^2 a_max, scale^3 j_max``.
            t0: Start time [s] of the first waypoint.

        Raises:
            InvalidInputError: Bad names, shapes, values or limits.
        """
        names = _names(joint_names)
        n = len(names)
        try:
            W = np.asarray(waypoints, dtype=float)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"waypoints must be numbers, got {waypoints!r}") from exc
        if W.ndim != 2 or W.shape[1] != n or W.shape[0] < 2:
            raise InvalidInputError(
                f"waypoints must have shape (m + 1, {n}) with m + 1 >= 2 (one column per "
                f"joint), got {W.shape}"
            )
        if not np.all(np.isfinite(W)):
            raise InvalidInputError("waypoints must be finite (no NaN or inf)")
        v, a, j = _scaled_limits(n, v_max, a_max, j_max, scale)
        keep = np.concatenate([[True], np.any(np.diff(W, axis=0) != 0.0, axis=1)])
        W = W[keep]
        if W.shape[0] == 1:
            W = np.vstack([W, W])
        dq = np.diff(W, axis=0)  # (m, n)
        m = dq.shape[0]
        T = np.array([rest_to_rest_min_duration(d, v, a, j) for d in dq])
        V = np.zeros((m + 1, n))
        z = np.zeros(n)
        for _ in range(_VIA_ITERATIONS if m > 1 else 0):
            slope = dq / T[:, None]
            same = slope[:-1] * slope[1:] > 0.0
            V[1:-1] = np.clip(np.where(same, 0.5 * (slope[:-1] + slope[1:]), 0.0), -v, v)
            T = np.array(
                [
                    _min_duration_checked(np.stack([W[k], V[k], z, W[k + 1], V[k + 1], z]), v, a, j)
                    for k in range(m)
                ]
            )
        Bs = [np.stack([W[k], V[k], z, W[k + 1], V[k + 1], z]) for k in range(m)]
        return cls._from_segments(names, t0, Bs, list(T))

    @classmethod
    def from_samples(cls, joint_names: Sequence[str], t, q, v, a) -> JointTrajectory:
        """The piecewise quintic through samples of a smooth motion (quintic Hermite): segment
        k matches ``(q, v, a)`` at ``t[k]`` and ``t[k+1]``, so position, velocity and
        acceleration are continuous at every sample.

        Args:
            joint_names: Names of the n joints.
            t: ``(m + 1,)`` increasing sample times [s], m >= 1 (the trajectory starts at t[0]).
            q: ``(m + 1, n)`` positions at the samples [rad | m].
            v: ``(m + 1, n)`` velocities [rad/s | m/s].
            a: ``(m + 1, n)`` accelerations [rad/s^2 | m/s^2].

        Raises:
            InvalidInputError: Bad names, shapes, non-finite values or times not increasing.
        """
        names = _names(joint_names)
        n = len(names)
        t = np.asarray(t, dtype=float)
        arrays = [np.asarray(x, dtype=float) for x in (q, v, a)]
        if t.ndim != 1 or t.size < 2 or np.any(np.diff(t) <= 0.0) or not np.all(np.isfinite(t)):
            raise InvalidInputError(f"from_samples: t must be >= 2 finite increasing times, "
                                    f"got {t!r}")
        for name, x in zip("qva", arrays, strict=True):
            if x.shape != (t.size, n) or not np.all(np.isfinite(x)):
                raise InvalidInputError(f"from_samples: {name} must be finite of shape "
                                        f"{(t.size, n)}, got {x.shape}")
        q, v, a = arrays
        Bs = [np.stack([q[k], v[k], a[k], q[k + 1], v[k + 1], a[k + 1]])
              for k in range(t.size - 1)]
        return cls._from_segments(names, float(t[0]), Bs, list(np.diff(t)))

    @classmethod
    def concatenate(cls, trajectories: Sequence[JointTrajectory]) -> JointTrajectory:
        """One trajectory of motions in time order over the same joints, each starting where
        the previous one ends (at rest, or in the same state), the gaps between them holds.

        Raises:
            InvalidInputError: No motion, other joints, overlapping times, or a motion that
                does not start where the previous one ended.
        """
        if not trajectories:
            raise InvalidInputError("concatenate: no trajectories")
        first = trajectories[0]
        n = first.n_joints
        breaks, coeffs = [0.0], []
        t = first.t0
        prev = None
        for k, tr in enumerate(trajectories):
            if tr.joint_names != first.joint_names:
                raise InvalidInputError(f"concatenate: trajectory {k} moves other joints")
            if prev is not None:
                q0, v0, a0 = tr.sample(tr.t0)
                if tr.t0 < t - 1e-9 or not (np.allclose(q0, prev.q_end, atol=1e-9)
                                            and np.allclose(v0, prev.v_end, atol=1e-9)):
                    raise InvalidInputError(f"concatenate: trajectory {k} starts before the "
                                            "previous one ends or elsewhere")
                if tr.t0 > t + 1e-12:  # a hold at the previous end
                    if np.any(prev.v_end != 0.0) or np.any(prev.a_end != 0.0):
                        raise InvalidInputError(f"concatenate: a gap before trajectory {k} "
                                                "after a motion that does not end at rest")
                    c = np.zeros((6, n))
                    c[0] = prev.q_end
                    coeffs.append(c)
                    breaks.append(tr.t0 - first.t0)
            for j in range(tr.coefficients.shape[0]):
                coeffs.append(tr.coefficients[j])
                breaks.append(tr.t0 - first.t0 + tr.breaks[j + 1])
            t = tr.t_end
            prev = tr
        last = trajectories[-1]
        return cls(joint_names=first.joint_names, t0=first.t0, breaks=np.array(breaks),
                   coefficients=np.stack(coeffs), q_end=last.q_end, v_end=last.v_end,
                   a_end=last.a_end)

    @classmethod
    def _from_segments(cls, names, t0, Bs, Ts) -> JointTrajectory:
        coeffs = []
        for B, T in zip(Bs, Ts, strict=True):
            if T > 0.0:
                coeffs.append(_closed_form(B[0], B[1], B[2], B[3], B[4], B[5], T))
            else:  # nothing moves: a constant segment of zero length
                c = np.zeros((6, B.shape[1]))
                c[0] = B[0]
                coeffs.append(c)
        breaks = np.concatenate([[0.0], np.cumsum(Ts)])
        last = Bs[-1]
        return cls(
            joint_names=names,
            t0=t0,
            breaks=breaks,
            coefficients=np.stack(coeffs),
            q_end=last[3],
            v_end=last[4],
            a_end=last[5],
        )


def _names(joint_names) -> tuple[str, ...]:
    if isinstance(joint_names, str):
        raise InvalidInputError(
            f"joint_names must be a sequence of names, not the string {joint_names!r}"
        )
    names = tuple(joint_names)
    if not names:
        raise InvalidInputError("joint_names must name at least one joint")
    if not all(isinstance(s, str) for s in names):
        raise InvalidInputError(f"joint_names must be strings, got {names!r}")
    if len(set(names)) != len(names):
        raise InvalidInputError(f"joint_names must be unique, got {names!r}")
    return names
