"""Rate-limited sampling of a reference: what a controller streaming commands at 200 Hz sees.

A reference is anything with ``sample(t) -> (q, v, a)`` (positions [rad | m], rates, and
accelerations of the controlled joints, in the controller's joint order), such as
:class:`wbc.planning.quintic.JointTrajectory`.

Control rates. The joint loops run at the simulation rate (1 kHz), but on the real robot the
trajectory commands stream from the robot computer at 200 Hz. :class:`RateLimited` reproduces
that: it samples the wrapped trajectory only on the ticks of ``rate_hz`` and, in between, either
HOLDS the last sample (zero-order hold, ``mode="hold"``) or EXTRAPOLATES it with its own
derivatives (``mode="extrapolate"``: ``q + v s + a s^2/2``, ``v + a s``, ``a`` at ``s`` seconds
after the tick, what a joint controller interpolating a streamed trajectory point does).

Samples are taken AT the ticks ``t_k = k / rate_hz``. For speed, :class:`RateLimited` asks the
reference for ``prefetch`` ticks at once when ``sample`` accepts an array of times (as
JointTrajectory and BaseTrajectory do: one vectorised call costs about as much as one scalar
call); a reference that does not is sampled one tick at a time, with the same results.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from wbc.errors import InvalidInputError

__all__ = ["RateLimited"]

_MODES = ("hold", "extrapolate")


class RateLimited:
    """Sample ``reference`` at ``rate_hz`` only, holding or extrapolating in between.

    Ticks are at ``t = k / rate_hz``; the first call samples immediately.

    Args:
        reference: Object with ``sample(t)``. For ``mode="extrapolate"`` it must return
            ``(q, v, a)``; ``mode="hold"`` works with any tuple (e.g. a base trajectory's
            ``(x, y, yaw, v, omega)``).
        rate_hz: Command rate [Hz], > 0; ``math.inf`` passes every call through.
        mode: ``"hold"`` or ``"extrapolate"``.
        prefetch: Ticks sampled per vectorised call (1 disables it).
    """

    def __init__(self, reference, rate_hz: float = 200.0, mode: str = "hold",
                 prefetch: int = 64):
        if not hasattr(reference, "sample"):
            raise InvalidInputError(f"RateLimited: reference {reference!r} has no sample(t)")
        if not rate_hz > 0:
            raise InvalidInputError(f"RateLimited: rate_hz must be positive [Hz], got {rate_hz!r}")
        if mode not in _MODES:
            raise InvalidInputError(f"RateLimited: unknown mode {mode!r}; valid modes: "
                                    f"{', '.join(_MODES)}")
        if int(prefetch) != prefetch or prefetch < 1:
            raise InvalidInputError(f"RateLimited: prefetch must be an integer >= 1, got "
                                    f"{prefetch!r}")
        self.reference = reference
        self.rate_hz = float(rate_hz)
        self.mode = mode
        self.prefetch = int(prefetch)
        self._vectorised = self.prefetch > 1
        self._passthrough = math.isinf(self.rate_hz)
        self._hold = mode == "hold"
        self.reset()

    def reset(self) -> None:
        """Forget the held sample and the prefetched block (the next call samples)."""
        self._tick: int | None = None
        self._t_sample = 0.0
        self._value: tuple | None = None
        self._block: tuple[np.ndarray | list[float], ...] | None = None
        self._block_start = 0
        self._version = getattr(self.reference, "version", None)

    def _at_tick(self, tick: int) -> tuple:
        """The reference's sample at ``tick / rate_hz``, from the prefetched block if any.

        A reference whose plan can be swapped (``wbc.references``) carries a ``version``
        that changes with every swap; a changed version drops the prefetched block."""
        version = getattr(self.reference, "version", None)
        if version != self._version:
            self._version = version
            self._block = None
        block = self._block
        if block is not None and 0 <= tick - self._block_start < self.prefetch:
            i = tick - self._block_start
            return tuple([x[i] for x in block])
        if self._vectorised:
            times = (tick + np.arange(self.prefetch)) / self.rate_hz
            try:
                out = self.reference.sample(times)
                ok = isinstance(out, tuple) and all(
                    np.ndim(x) >= 1 and np.shape(x)[0] == self.prefetch for x in out)
            except Exception:  # a scalar-only reference: sample tick by tick from now on
                ok = False
            if ok:
                # scalar entries (a base trajectory's x, y, yaw, v, omega) as lists of floats:
                # Python arithmetic on floats is several times faster than on numpy scalars
                self._block = tuple(a.tolist() if a.ndim == 1 else a
                                    for a in (np.asarray(x, dtype=float) for x in out))
                self._block_start = tick
                return tuple([x[0] for x in self._block])
            self._vectorised = False
        return self.reference.sample(tick / self.rate_hz)

    def held(self, t) -> tuple[tuple, float]:
        """``(sample at the last tick, t - tick time)``: the raw held value and its age [s]
        (for callers that extrapolate themselves)."""
        if self._passthrough:
            return self.reference.sample(t), 0.0
        tick = math.floor(t * self.rate_hz + 1e-9)
        value = self._value
        if tick != self._tick or value is None:
            value = self._latest(tick)
        return value, t - self._t_sample

    def _latest(self, tick: int) -> tuple:
        """Take (and return) the sample of a new tick (the last one at or before the time
        asked)."""
        self._tick = tick
        self._t_sample = tick / self.rate_hz
        value = self._value = self._at_tick(tick)
        return value

    def sample(self, t):
        """The reference as streamed at time t [s]: its sample at the last tick, held or (in
        ``"extrapolate"`` mode) advanced by ``q + v s + a s^2/2``, ``v + a s`` over the age s."""
        if self._passthrough:
            return self.reference.sample(t)
        tick = math.floor(t * self.rate_hz + 1e-9)
        value = self._value
        if tick != self._tick or value is None:
            value = self._latest(tick)
        if self._hold:
            return value
        q, v, a = value
        s = t - self._t_sample
        if s == 0.0:
            return q, v, a
        q_out = np.empty(q.shape[0])
        v_out = np.empty(q.shape[0])
        _extrapolate(q, v, a, s, q_out, v_out)
        return q_out, v_out, a


@numba.njit(cache=True)
def _extrapolate(q, v, a, s, q_out, v_out):
    for i in range(q.shape[0]):
        q_out[i] = q[i] + s * (v[i] + 0.5 * s * a[i])
        v_out[i] = v[i] + s * a[i]
