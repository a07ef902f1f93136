"""What ``wbc bench wbc`` measures of one solver on the drive-and-reach path.

A solver's run is a :class:`TrackedRun`: the time of each control tick and, at every tick time
t_0 .. t_N, the poses ``T_world_gripper`` and ``T_world_base`` it reached. :func:`summarize`
turns it into the benchmark's figures, the same code for every solver:

* ``tick_median_ms``, ``tick_p95_ms``: median and 95th percentile of the tick times [ms];
* ``ee_rms_pos_err_m``: RMS over t_1 .. t_N of |p_world_gripper(t_k) - p_ref(t_k)| [m];
* ``ee_rms_rot_err_rad``: RMS of |log(R_ref(t_k)^T R_world_gripper(t_k))| [rad];
* ``max_lateral_velocity_mps``: the largest |sideways speed| of the axle point (midway between the
  wheel joints, :func:`wbc.bench.drive_and_reach.axle_point`) over the ticks [m/s]. The base's
  body twist over tick k is xi_k = log6(T_world_base(t_k)^-1 T_world_base(t_{k+1})) / dt (exact
  for a base integrated with a constant twist per tick), the axle's velocity
  v + omega x p_base_axle, and its y component in base_link is the sideways speed. A run in a
  simulator, whose base moves with a constant twist per simulator step only (several per tick),
  gives its base poses at every step (:attr:`TrackedRun.base_steps`) and is measured per step
  (over a 5 ms tick, a turn whose rate changes every 1 ms step bends the chord away from the
  mean twist: 8e-8 m/s of apparent slip); its per-tick figure is kept as
  ``max_lateral_velocity_per_tick_mps``;
* ``max_lateral_velocity_base_link_mps``: the same at base_link's origin (Fetch's is 1.3 mm
  behind the axle: a base that keeps base_link from sliding lets the axle slide by omega 1.3 mm).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from wbc.bench.drive_and_reach import RATE_HZ
from wbc.errors import InvalidInputError
from wbc.planning.cartesian import GripperPath

__all__ = ["TrackedRun", "lateral_velocities", "summarize"]


@dataclass(frozen=True)
class TrackedRun:
    """One solver's run along a path (N + 1 samples at the path's ticks).

    Attributes:
        tick_s: Time of each control tick [s] (N of them, or more for a controller that ticks
            faster than the path, e.g. every simulator step).
        p_world_gripper: Gripper origin at t_0 .. t_N [m], (N + 1, 3).
        R_world_gripper: Gripper orientation at t_0 .. t_N, (N + 1, 3, 3).
        p_world_base: base_link origin [m], (N + 1, 3).
        R_world_base: base_link orientation, (N + 1, 3, 3).
        notes: Anything the solver reports besides (versions, configuration), JSON-ready.
        base_steps: Optional ``(p_world_base (K + 1, 3), R_world_base (K + 1, 3, 3), dt [s])``:
            the base at every simulator step of a closed-loop run.
    """

    tick_s: np.ndarray
    p_world_gripper: np.ndarray
    R_world_gripper: np.ndarray
    p_world_base: np.ndarray
    R_world_base: np.ndarray
    notes: dict
    base_steps: tuple[np.ndarray, np.ndarray, float] | None = None

    @classmethod
    def from_arrays(cls, tick_s, p_world_gripper, R_world_gripper, p_world_base, R_world_base,
                    notes: dict | None = None) -> TrackedRun:
        """Build from nested lists or arrays (rotations as (.., 3, 3) or (.., 9)), checking
        shapes.

        Raises:
            InvalidInputError: Shapes that do not agree (naming the field).
        """
        tick = np.asarray(tick_s, dtype=float).reshape(-1)
        n = np.asarray(p_world_gripper, dtype=float).size // 3
        if tick.size < max(n - 1, 1):
            raise InvalidInputError(f"TrackedRun: tick_s: expected >= {n - 1} tick times for "
                                    f"{n} samples, got {tick.size}")
        fields: dict[str, Any] = {}
        for name, value, shape in (("p_world_gripper", p_world_gripper, (n, 3)),
                                   ("R_world_gripper", R_world_gripper, (n, 3, 3)),
                                   ("p_world_base", p_world_base, (n, 3)),
                                   ("R_world_base", R_world_base, (n, 3, 3))):
            arr = np.asarray(value, dtype=float)
            if arr.size != int(np.prod(shape)):
                raise InvalidInputError(f"TrackedRun: {name}: expected {n} samples, shape "
                                        f"{shape}, got {arr.shape}")
            fields[name] = arr.reshape(shape)
        return cls(tick_s=tick, notes=dict(notes or {}), **fields)

    @property
    def n_ticks(self) -> int:
        """N: the path's ticks covered (samples - 1)."""
        return self.p_world_gripper.shape[0] - 1


def lateral_velocities(run: TrackedRun, dt: float, p_base_axle: np.ndarray) -> np.ndarray:
    """Sideways speed of the axle point in base_link over each tick [m/s], (N,)."""
    return _lateral(run.p_world_base, run.R_world_base, dt, p_base_axle)


def _lateral(p_world_base: np.ndarray, R_world_base: np.ndarray, dt: float,
             p_base_axle: np.ndarray) -> np.ndarray:
    out = np.empty(len(p_world_base) - 1)
    for k in range(out.size):
        T_a = pin.SE3(R_world_base[k], p_world_base[k])
        T_b = pin.SE3(R_world_base[k + 1], p_world_base[k + 1])
        xi = pin.log6(T_a.actInv(T_b))
        v_axle = (xi.linear + np.cross(xi.angular, p_base_axle)) / dt
        out[k] = v_axle[1]
    return out


def summarize(run: TrackedRun, path: GripperPath, p_base_axle: np.ndarray) -> dict:
    """The benchmark's figures of a run (module docstring).

    Raises:
        InvalidInputError: The run does not have one sample per tick of the path.
    """
    t = path.times(RATE_HZ)
    if run.n_ticks + 1 != t.size:
        raise InvalidInputError(f"summarize: the run has {run.n_ticks} ticks, the path "
                                f"{t.size - 1}")
    p_err = np.linalg.norm(run.p_world_gripper[1:] - path.position(t[1:]), axis=1)
    R_ref = path.R_world_frame
    r_err = np.array([np.linalg.norm(pin.log3(R_ref.T @ R)) for R in run.R_world_gripper[1:]])
    lat = lateral_velocities(run, 1.0 / RATE_HZ, p_base_axle)
    extra = {}
    if run.base_steps is None:
        lat_base = lateral_velocities(run, 1.0 / RATE_HZ, np.zeros(3))
    else:
        extra["max_lateral_velocity_per_tick_mps"] = float(np.abs(lat).max())
        p, R, h = run.base_steps
        lat, lat_base = _lateral(p, R, h, p_base_axle), _lateral(p, R, h, np.zeros(3))
    ms = run.tick_s * 1e3
    return {**extra,
        "tick_median_ms": float(np.median(ms)),
        "tick_p95_ms": float(np.percentile(ms, 95)),
        "ee_rms_pos_err_m": float(np.sqrt(np.mean(p_err ** 2))),
        "ee_rms_rot_err_rad": float(np.sqrt(np.mean(r_err ** 2))),
        "ee_max_pos_err_m": float(p_err.max()),
        "max_lateral_velocity_mps": float(np.abs(lat).max()),
        "max_lateral_velocity_base_link_mps": float(np.abs(lat_base).max()),
        "ticks": run.n_ticks,
    }
