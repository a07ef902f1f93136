"""Figures of a run (matplotlib, Agg canvas, PNG files), from a :class:`wbc.log.RunLog`.

* :func:`plot_joints` -- positions, velocities, accelerations and efforts of a set of joints, one
  figure each, a grid of subplots (one per joint), the reference dashed; accelerations are finite
  differences of the logged velocities (``np.gradient`` over t); efforts show the limits dotted.
* :func:`plot_base_path` -- the planned and the driven base path on the map (an occupancy grid
  drawn with its extent in metres, when given).
* :func:`plot_tracking_error` -- joint and base tracking errors over time.

Figures are drawn on their own ``Figure`` objects (no pyplot state), so this works headless and
from threads.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from wbc.errors import InvalidInputError
from wbc.log import RunLog
from wbc.metrics import joint_errors
from wbc.robot import BASE_JOINT, Robot

__all__ = ["plot_base_path", "plot_joints", "plot_tracking_error"]


def _figure(n: int, width: float = 4.0, height: float = 2.6):
    cols = min(n, 3) if n > 1 else 1
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(width * cols, height * rows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(rows, cols, k + 1) for k in range(n)]
    return fig, axes


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    return path


def _columns(robot: Robot, arr: np.ndarray, joints: Sequence[str], kind: str) -> np.ndarray:
    """Joint columns of a q-like (kind "q") or v-like ("v") array, or the array itself when it
    already has one column per joint."""
    if arr.shape[1] == len(joints):
        return arr
    out = np.empty((arr.shape[0], len(joints)))
    for k, j in enumerate(joints):
        sl = robot.joint_q(j) if kind == "q" else robot.joint_v(j)
        if kind == "q" and sl.stop - sl.start == 2:
            out[:, k] = np.arctan2(arr[:, sl.start + 1], arr[:, sl.start])
        else:
            out[:, k] = arr[:, sl.start]
    return out


def _channel(log: RunLog, name: str | None):
    return None if name is None or name not in log.channel_names else log.channel(name)


def plot_joints(robot: Robot, log: RunLog, joints: Sequence[str], out_dir: str | Path,
                prefix: str = "arm", ref_channel: str | None = "q_ref",
                v_ref_channel: str | None = "v_ref", a_ref_channel: str | None = "a_ref"
                ) -> list[Path]:
    """Four PNGs ``<prefix>_positions.png``, ``_velocities``, ``_accelerations``, ``_efforts``.

    Args:
        robot: The robot.
        log: The run.
        joints: Joints to show (one subplot each).
        out_dir: Folder for the PNGs.
        prefix: File name prefix.
        ref_channel: Channel of the position reference (full q width or one column per joint),
            drawn dashed when present in the log; None for none.
        v_ref_channel: Channel of the velocity reference (full v width or one column per
            joint), likewise.
        a_ref_channel: Channel of the acceleration reference (full v width or one column per
            joint), likewise.

    Returns:
        The paths written.
    """
    joints = list(joints)
    if not joints:
        raise InvalidInputError("plot_joints: no joints given")
    if len(log) < 2:
        raise InvalidInputError("plot_joints: the log needs at least two rows")
    out_dir = Path(out_dir)
    t = log.t
    q = _columns(robot, log.q, joints, "q")
    for k, j in enumerate(joints):
        if robot.is_continuous(j):
            q[:, k] = np.unwrap(q[:, k])
    v = _columns(robot, log.v, joints, "v")
    a = np.gradient(v, t, axis=0)
    tau = _columns(robot, log.tau, joints, "v")
    lim = np.array([robot.effort_limit[robot.joint_v(j).start] for j in joints])
    refs = {}
    for key, name, kind in (("q", ref_channel, "q"), ("v", v_ref_channel, "v"),
                            ("a", a_ref_channel, "v")):
        ch = _channel(log, name)
        if ch is not None:
            refs[key] = _columns(robot, ch, joints, kind)
    if "q" in refs:
        for k, j in enumerate(joints):
            if robot.is_continuous(j):  # follow the measured branch of the angle
                refs["q"][:, k] = q[:, k] + np.angle(np.exp(1j * (refs["q"][:, k] - q[:, k])))
    panels = (("positions", q, refs.get("q"), "position [rad | m]"),
              ("velocities", v, refs.get("v"), "velocity [rad/s | m/s]"),
              ("accelerations", a, refs.get("a"), "acceleration [rad/s² | m/s²]"),
              ("efforts", tau, None, "effort [N m | N]"))
    paths = []
    for name, data, ref, ylabel in panels:
        fig, axes = _figure(len(joints))
        for k, (ax, j) in enumerate(zip(axes, joints, strict=True)):
            ax.plot(t, data[:, k], lw=1.2, label="actual")
            if ref is not None:
                ax.plot(t, ref[:, k], "--", lw=1.2, label="reference")
            if name == "efforts" and np.isfinite(lim[k]):
                ax.axhline(lim[k], ls=":", c="grey", lw=0.8)
                ax.axhline(-lim[k], ls=":", c="grey", lw=0.8)
            ax.set_title(j, fontsize=9)
            ax.set_xlabel("t [s]", fontsize=8)
            ax.set_ylabel(ylabel, fontsize=8)
            ax.tick_params(labelsize=7)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=7)
        fig.suptitle(f"{prefix}: joint {name}")
        paths.append(_save(fig, out_dir / f"{prefix}_{name}.png"))
    return paths


def plot_base_path(robot: Robot, log: RunLog, path: str | Path, ref_channel: str = "base_ref",
                   planned_xy: np.ndarray | None = None, grid=None, title: str = "base path"
                   ) -> Path:
    """Planned vs driven base path on the map.

    Args:
        robot: The robot.
        log: The run (driven path from q).
        path: PNG to write.
        ref_channel: Channel (x, y, yaw, ...) of the reference, used as the planned path when
            ``planned_xy`` is not given.
        planned_xy: (M, 2) planned path [m] (e.g. ``BaseTrajectory.path_xy``).
        grid: Optional occupancy grid (``occupied`` (ny, nx), ``resolution``, ``origin_xy``).
        title: Figure title.
    """
    fig, (ax,) = _figure(1, width=7.0, height=6.0)
    if grid is not None:
        occ = np.asarray(grid.occupied)
        x0, y0 = np.asarray(grid.origin_xy, dtype=float)
        res = float(grid.resolution)
        ax.imshow(occ, origin="lower", cmap="Greys", vmin=0, vmax=1.5, interpolation="nearest",
                  extent=(x0, x0 + occ.shape[1] * res, y0, y0 + occ.shape[0] * res))
    sl = robot.joint_q(BASE_JOINT)
    q = log.q
    if planned_xy is None:
        ref = _channel(log, ref_channel)
        if ref is not None:
            planned_xy = ref[np.all(np.isfinite(ref[:, :2]), axis=1), :2]
    if planned_xy is not None and len(planned_xy):
        ax.plot(planned_xy[:, 0], planned_xy[:, 1], "--", lw=1.5, label="planned")
    ax.plot(q[:, sl.start], q[:, sl.start + 1], lw=1.2, label="driven")
    if len(log):
        ax.plot(q[0, sl.start], q[0, sl.start + 1], "o", label="start")
        ax.plot(q[-1, sl.start], q[-1, sl.start + 1], "s", label="end")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title(title)
    return _save(fig, Path(path))


def plot_tracking_error(robot: Robot, log: RunLog, path: str | Path,
                        joints: Sequence[str] | None = None, ref_channel: str = "q_ref",
                        base_ref_channel: str | None = "base_ref") -> Path:
    """Tracking errors over time: joints (rad | m) and/or the base (cross-/along-track [m])."""
    panels = []
    if joints:
        t, e = joint_errors(robot, log, list(joints), ref_channel)
        panels.append(("joint error", t, e, list(joints), "q_ref - q [rad | m]"))
    ref = _channel(log, base_ref_channel)
    if ref is not None:
        keep = np.all(np.isfinite(ref[:, :3]), axis=1)
        sl = robot.joint_q(BASE_JOINT)
        q = log.q[keep]
        dx = q[:, sl.start] - ref[keep, 0]
        dy = q[:, sl.start + 1] - ref[keep, 1]
        c, s = np.cos(ref[keep, 2]), np.sin(ref[keep, 2])
        e = np.stack([-s * dx + c * dy, c * dx + s * dy], axis=1)
        panels.append(("base error", log.t[keep], e, ["cross-track", "along-track"], "[m]"))
    if not panels:
        raise InvalidInputError("plot_tracking_error: give joints or a base reference channel")
    fig, axes = _figure(len(panels), width=7.0, height=3.0)
    for ax, (title, t, e, names, ylabel) in zip(axes, panels, strict=True):
        for k, name in enumerate(names):
            ax.plot(t, e[:, k], lw=1.0, label=name)
        ax.set_title(title)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    return _save(fig, Path(path))
