"""Figures of a run (matplotlib, Agg canvas, PNG files), from a :class:`wbc.log.RunLog`.

* :func:`plot_joints` -- positions, velocities, accelerations and efforts of a set of joints, one
  figure each, a grid of subplots (one per joint), the reference dashed; accelerations are finite
  differences of the logged velocities (``np.gradient`` over t); efforts show the limits dotted.
* :func:`plot_base_path` -- the planned and the driven base path on the map (an occupancy grid
  drawn with its extent in metres, when given).
* :func:`plot_tracking_error` -- joint and base tracking errors over time.
* :func:`plot_gripper` -- the gripper's pad gap [mm] and squeeze force [N] over time, the time
  an object is held shaded.

Time plots take the task's state changes (``wbc.log.state_changes``: [[t_start, name], ...])
and shade each state's interval, alternately, naming the states on the top axis.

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

__all__ = ["plot_base_path", "plot_gripper", "plot_joints", "plot_tracking_error", "shade_states"]

STATE_SHADES = ("#e8eef6", "#f6efe2")  # alternate fills of consecutive task states


def _figure(n: int, width: float = 4.0, height: float = 2.6):
    cols = min(n, 3) if n > 1 else 1
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(width * cols, height * rows), layout="tight")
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


def shade_states(ax, states: Sequence | None, t_end: float, label: bool = False) -> None:
    """Shade each task state's interval [t_start, next t_start) on a time axis, alternately;
    with ``label``, name the states (shortened to what follows the last "/") above the axis."""
    if not states:
        return
    for k, (t0, name) in enumerate(states):
        t1 = states[k + 1][0] if k + 1 < len(states) else t_end
        if t1 <= t0:
            continue
        ax.axvspan(t0, t1, color=STATE_SHADES[k % 2], lw=0, zorder=0)
        if label:
            ax.text(0.5 * (t0 + t1), 1.0, str(name).split("/")[-1], rotation=90, ha="center",
                    va="bottom", fontsize=6, color="#555", transform=ax.get_xaxis_transform(),
                    clip_on=False)


def _channel(log: RunLog, name: str | None):
    return None if name is None or name not in log.channel_names else log.channel(name)


def plot_joints(robot: Robot, log: RunLog, joints: Sequence[str], out_dir: str | Path,
                prefix: str = "arm", ref_channel: str | None = "q_ref",
                v_ref_channel: str | None = "v_ref", a_ref_channel: str | None = "a_ref",
                states: Sequence | None = None) -> list[Path]:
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
        states: The task's state changes [[t_start, name], ...], shaded (see the module
            docstring); None for none.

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
            shade_states(ax, states, float(t[-1]))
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
                        base_ref_channel: str | None = "base_ref",
                        states: Sequence | None = None) -> Path:
    """Tracking errors over time: joints (rad | m) and/or the base (cross-/along-track [m]),
    the task's states shaded and named (``states``, see the module docstring)."""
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
    for n, (ax, (title, t, e, names, ylabel)) in enumerate(zip(axes, panels, strict=True)):
        shade_states(ax, states, float(log.t[-1]), label=n == 0)
        for k, name in enumerate(names):
            ax.plot(t, e[:, k], lw=1.0, label=name)
        ax.set_title(title, pad=34 if states else 6)  # above the state names
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    return _save(fig, Path(path))


def plot_gripper(robot: Robot, log: RunLog, path: str | Path, force_channel: str = "gripper_force",
                 held_channel: str = "held", states: Sequence | None = None) -> Path:
    """The gripper over time: the gap between the pads (the sum of the finger positions) [mm]
    and the squeeze force (``force_channel``) [N], the rows where ``held_channel`` > 0.5
    marked by a green band, the task's states shaded and named.

    Raises:
        InvalidInputError: The robot has no gripper or the log fewer than two rows.
    """
    if robot.gripper is None:
        raise InvalidInputError(f"plot_gripper: robot {robot.name!r} has no gripper")
    if len(log) < 2:
        raise InvalidInputError("plot_gripper: the log needs at least two rows")
    t = log.t
    fingers = [robot.joint_q(f).start for f in robot.gripper.fingers]
    gap_mm = 1e3 * log.q[:, fingers].sum(axis=1)
    force = _channel(log, force_channel)
    held = _channel(log, held_channel)
    fig = Figure(figsize=(8.0, 5.8), layout="constrained")
    FigureCanvasAgg(fig)
    ax_w = fig.add_subplot(2, 1, 1)
    ax_f = fig.add_subplot(2, 1, 2, sharex=ax_w)
    for n, (ax, y, ylabel, title) in enumerate((
            (ax_w, gap_mm, "gap [mm]", "gripper: gap between the pads"),
            (ax_f, None if force is None else force[:, 0], "force [N]",
             f"squeeze force (limit {robot.gripper.max_effort:g} N per finger)"))):
        shade_states(ax, states, float(t[-1]), label=n == 0)
        if y is not None:
            ax.plot(t, y, lw=1.3, color="tab:blue" if n == 0 else "tab:red")
        if held is not None:  # a green band along the bottom while an object is held
            ax.fill_between(t, 0, 0.05, where=held[:, 0] > 0.5, color="tab:green", lw=0,
                            transform=ax.get_xaxis_transform(), label="object held")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=9, pad=34 if n == 0 else 6)
        ax.grid(alpha=0.3)
    ax_f.set_xlabel("t [s]")
    if held is not None and np.any(held[:, 0] > 0.5):
        ax_f.legend(fontsize=7, loc="upper right")
    return _save(fig, Path(path))
