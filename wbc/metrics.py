"""Tracking metrics of a run, from a :class:`wbc.log.RunLog` (plain dicts of floats, JSON-able).

Joint tracking: the error ``e = q_ref - q`` per joint (wrapped to (-pi, pi] for continuous
joints) gives its RMS ``sqrt(mean(e^2))``, its max ``max |e|`` and its final value, over the
logged rows (uniformly spaced in time when the log is decimated uniformly).

Base tracking: the position error of base_link w.r.t. the reference, ``d = p - p_ref``,
expressed in the REFERENCE's heading frame: along-track ``e_a = cos(yaw_r) d_x + sin(yaw_r) d_y``
(positive = ahead) and cross-track ``e_c = -sin(yaw_r) d_x + cos(yaw_r) d_y`` (positive = to the
reference's left); the final pose error is against the last reference row (the goal once the
trajectory has ended): ``|p - p_ref|`` [m] and ``wrap(yaw - yaw_r)`` [rad]. The lateral
velocity is the sideways speed of the wheels' contact line, ``v_y + d omega`` (d the axle's
offset ahead of base_link, :func:`wbc.kinematics.lateral_velocity`): 0 for a rolling drive.

Clearance (:func:`clearance`): every logged frame checked by :mod:`wbc.collision.replay`: the
minimum signed distance [m] of the robot's links to the world, of the held object to the world,
and of the robot to itself (and to the held object), each with its pair and time.

Saturation time: the time [s] during which at least one actuator sits at its effort limit
(``|tau_i| >= (1 - 1e-9) limit_i``), each row counting for the interval to the next row.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.angles import wrap_angle
from wbc.errors import InvalidInputError
from wbc.kinematics import lateral_velocity
from wbc.log import RunLog
from wbc.robot import BASE_JOINT, Robot

__all__ = ["base_tracking", "clearance", "error_stats", "joint_errors", "joint_tracking",
           "saturation"]


def error_stats(errors: np.ndarray, names: Sequence[str]) -> dict:
    """RMS, max |e| and final e per column of ``errors`` (N, k), plus over all columns.

    Returns:
        ``{"per_joint": {name: {"rms", "max", "final"}}, "rms", "max"}``.
    """
    e = np.asarray(errors, dtype=float)
    if e.ndim != 2 or e.shape[1] != len(names):
        raise InvalidInputError(f"error_stats: expected errors of shape (N, {len(names)}), got "
                                f"{e.shape}")
    if e.shape[0] == 0:
        raise InvalidInputError("error_stats: no rows")
    per = {}
    for k, name in enumerate(names):
        col = e[:, k]
        per[name] = {"rms": float(np.sqrt(np.mean(col ** 2))), "max": float(np.max(np.abs(col))),
                     "final": float(col[-1])}
    return {"per_joint": per, "rms": float(np.sqrt(np.mean(e ** 2))),
            "max": float(np.max(np.abs(e)))}


def _positions(robot: Robot, q: np.ndarray, joints: Sequence[str]) -> np.ndarray:
    out = np.empty((q.shape[0], len(joints)))
    for k, j in enumerate(joints):
        sl = robot.joint_q(j)
        out[:, k] = (np.arctan2(q[:, sl.start + 1], q[:, sl.start]) if sl.stop - sl.start == 2
                     else q[:, sl.start])
    return out


def joint_errors(robot: Robot, log: RunLog, joints: Sequence[str], ref_channel: str = "q_ref",
                 start: float = -np.inf, stop: float = np.inf) -> tuple[np.ndarray, np.ndarray]:
    """(t, e): times and errors ``q_ref - q`` (N, len(joints)) of the rows in [start, stop].

    The reference channel is either a full configuration (width nq) or the joints' positions
    (width len(joints), in the order of ``joints``). Rows where it is NaN are skipped.
    """
    ref = log.channel(ref_channel)
    q = log.q
    if ref.shape[1] == robot.nq:
        q_ref = _positions(robot, ref, joints)
    elif ref.shape[1] == len(joints):
        q_ref = ref
    else:
        raise InvalidInputError(f"channel {ref_channel!r} has width {ref.shape[1]}: expected nq "
                                f"= {robot.nq} or one column per joint ({len(joints)})")
    t = log.t
    keep = (t >= start) & (t <= stop) & np.all(np.isfinite(q_ref), axis=1)
    e = q_ref[keep] - _positions(robot, q[keep], joints)
    for k, j in enumerate(joints):
        if robot.is_continuous(j):
            e[:, k] = wrap_angle(e[:, k])
    return t[keep], e


def joint_tracking(robot: Robot, log: RunLog, joints: Sequence[str], ref_channel: str = "q_ref",
                   start: float = -np.inf, stop: float = np.inf) -> dict:
    """Joint tracking metrics (module docstring): ``{"per_joint": {...}, "rms", "max"}``
    [rad | m]."""
    _, e = joint_errors(robot, log, joints, ref_channel, start, stop)
    return error_stats(e, list(joints))


def saturation(robot: Robot, log: RunLog, joints: Sequence[str] | None = None) -> dict:
    """Time at the effort limit: ``{"time_s": any actuator, "per_joint": {name: s}}``."""
    names = [j for j in robot.joint_names if j != BASE_JOINT] if joints is None else list(joints)
    t = log.t
    if t.shape[0] == 0:
        return {"time_s": 0.0, "per_joint": dict.fromkeys(names, 0.0)}
    dt = np.diff(t, append=t[-1])
    lim = robot.effort_limit
    tau = log.tau
    at = np.zeros((t.shape[0], len(names)), dtype=bool)
    for k, j in enumerate(names):
        i = robot.joint_v(j).start
        at[:, k] = np.abs(tau[:, i]) >= (1.0 - 1e-9) * lim[i]
    return {"time_s": float(np.sum(dt[np.any(at, axis=1)])),
            "per_joint": {j: float(np.sum(dt[at[:, k]])) for k, j in enumerate(names)}}


def base_tracking(robot: Robot, log: RunLog, ref_channel: str = "base_ref",
                  start: float = -np.inf, stop: float = np.inf) -> dict:
    """Base tracking metrics (module docstring) against a (N, >= 3) channel (x, y, yaw, ...).

    Returns:
        ``{"rms_cross_track_m", "max_cross_track_m", "rms_along_track_m", "max_along_track_m",
        "final_pos_err_m", "final_yaw_err_rad", "max_lateral_velocity_mps"}``.
    """
    ref = log.channel(ref_channel)
    if ref.shape[1] < 3:
        raise InvalidInputError(f"channel {ref_channel!r} must hold (x, y, yaw, ...), width "
                                f"{ref.shape[1]}")
    t = log.t
    keep = (t >= start) & (t <= stop) & np.all(np.isfinite(ref[:, :3]), axis=1)
    if not np.any(keep):
        raise InvalidInputError(f"channel {ref_channel!r}: no rows in [{start}, {stop}]")
    sl = robot.joint_q(BASE_JOINT)
    q = log.q[keep]
    x, y = q[:, sl.start], q[:, sl.start + 1]
    yaw = np.arctan2(q[:, sl.start + 3], q[:, sl.start + 2])
    xr, yr, yawr = ref[keep, 0], ref[keep, 1], ref[keep, 2]
    dx, dy = x - xr, y - yr
    c, s = np.cos(yawr), np.sin(yawr)
    along = c * dx + s * dy
    cross = -s * dx + c * dy
    lateral = np.abs([lateral_velocity(robot, v) for v in log.v])  # at the contact line
    return {
        "rms_cross_track_m": float(np.sqrt(np.mean(cross ** 2))),
        "max_cross_track_m": float(np.max(np.abs(cross))),
        "rms_along_track_m": float(np.sqrt(np.mean(along ** 2))),
        "max_along_track_m": float(np.max(np.abs(along))),
        "final_pos_err_m": float(np.hypot(dx[-1], dy[-1])),
        "final_yaw_err_rad": float(wrap_angle(yaw[-1] - yawr[-1])),
        "max_lateral_velocity_mps": float(np.max(lateral)) if lateral.size else 0.0,
    }


def clearance(robot: Robot, world, log: RunLog):
    """The :class:`wbc.collision.replay.ClearanceTrace` of a run's log (every frame).

    Args:
        robot: The robot.
        world: The scenario's world at the start (a fresh one: its objects are moved).
        log: The run's log (``object/<name>`` and ``held_index`` channels, ``meta["objects"]``).
    """
    from wbc.collision.replay import clearance_trace

    names = list(log.meta.get("objects", sorted(world.objects)))
    poses = {n: log.channel(f"object/{n}") for n in names if f"object/{n}" in log.channel_names}
    if "held_index" in log.channel_names:
        idx = log.channel("held_index")[:, 0].astype(int)
        held = [names[i] if i >= 0 else None for i in idx]
    else:
        held = [None] * len(log)
    return clearance_trace(robot, world, log.t, log.q, poses, held)
