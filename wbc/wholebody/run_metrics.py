"""Whole-body metrics of a run (report.json ``metrics``), from its log and the task's records.

* ``ee_rms_pos_err_m``, ``ee_rms_rot_err_rad``: the gripper against its task-space reference,
  RMS over the control ticks that had one (``ctx.gripper_errors``).
* ``max_lateral_velocity_mps``: the largest sideways speed of the base at its axle
  (:func:`wbc.kinematics.lateral_velocity`: v_y + d omega in the base frame) over the log.
* ``limit_violations``: logged samples with any joint beyond its position limit (by more than
  1e-6 rad | m), its velocity limit or its effort limit (by more than 1e-6 relative), or a wheel
  beyond ``wheel_speed_max``.
* ``min_stability_margin_m``: the smallest distance of the zero-moment point inside the support
  polygon (:mod:`wbc.wholebody.zmp`), the accelerations from the logged velocities by finite
  differences; None without ``base.support_polygon``.
* ``base_speed_at_grasp_mps``: |forward speed| of the base at each grasp (the first logged
  sample at or after it); None without a grasp.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from wbc.configuration import Configuration
from wbc.kinematics import ReducedCoordinates, lateral_velocity
from wbc.robot import BASE_JOINT, Robot
from wbc.wholebody.zmp import SupportPolygon, zmp_margin

__all__ = ["whole_body_metrics"]


def whole_body_metrics(robot: Robot, log, gripper_errors: Sequence[tuple[float, float, float]],
                       grasp_times: Sequence[float] = ()) -> dict:
    """The metrics of the module docstring from a run's log (``t``, ``q``, ``v``, ``tau``)."""
    t, q, v, tau = log.t, log.q, log.v, log.tau
    out: dict = {}
    if gripper_errors:
        e = np.array(gripper_errors)
        out["ee_rms_pos_err_m"] = float(np.sqrt(np.mean(e[:, 1] ** 2)))
        out["ee_rms_rot_err_rad"] = float(np.sqrt(np.mean(e[:, 2] ** 2)))
    out["max_lateral_velocity_mps"] = (float(max(abs(lateral_velocity(robot, vk)) for vk in v))
                                       if robot.base is not None and len(v) else 0.0)
    out["limit_violations"] = _violations(robot, q, v, tau)
    out["min_stability_margin_m"] = _min_margin(robot, t, q, v)
    if grasp_times and robot.base is not None:
        reduced = ReducedCoordinates.of(robot)
        speeds = []
        for tg in grasp_times:
            k = min(int(np.searchsorted(t, tg)), len(t) - 1)
            speeds.append(abs(float(reduced.nu_from_v(v[k])[0])))
        out["base_speed_at_grasp_mps"] = speeds[0] if len(speeds) == 1 else speeds
    return out


def _violations(robot: Robot, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> int:
    if not len(q):
        return 0
    bad = np.zeros(len(q), dtype=bool)
    lo, hi = robot.position_limits
    vmax, emax = robot.velocity_limit, robot.effort_limit
    for j in robot.joint_names:
        if j == BASE_JOINT:
            continue
        iq, iv = robot.joint_q(j).start, robot.joint_v(j).start
        if np.isfinite(lo[iq]):
            bad |= (q[:, iq] < lo[iq] - 1e-6) | (q[:, iq] > hi[iq] + 1e-6)
        if robot.base is None or j not in (robot.base.right_wheel, robot.base.left_wheel):
            bad |= np.abs(v[:, iv]) > vmax[iv] * (1 + 1e-6)
        bad |= np.abs(tau[:, iv]) > emax[iv] * (1 + 1e-6)
    if robot.base is not None:
        w_max = robot.base.limits.wheel_speed_max
        for w in (robot.base.right_wheel, robot.base.left_wheel):
            bad |= np.abs(v[:, robot.joint_v(w).start]) > w_max * (1 + 1e-6)
    return int(np.count_nonzero(bad))


def _min_margin(robot: Robot, t: np.ndarray, q: np.ndarray, v: np.ndarray) -> float | None:
    if robot.base is None or not robot.base.support_polygon or len(t) < 2:
        return None
    poly = SupportPolygon(robot.base.support_polygon)
    reduced = ReducedCoordinates.of(robot)
    nu = np.array([reduced.nu_from_v(vk) for vk in v])
    nu_dot = np.gradient(nu, t, axis=0)
    conf = Configuration(robot, q[0])
    data = robot.model.createData()
    margins = []
    for k in range(len(t)):
        conf.update(q[k], reduced.S @ nu[k])
        margins.append(zmp_margin(conf, poly, nu_dot[k], data))
    return float(np.min(margins))
