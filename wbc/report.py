"""The run directory a person opens: report.json, report.md (and report.html), plots, log.

``report.json``::

    {"scenario", "robot", "seed", "success", "failure_reason",
     "fsm": [{"state", "t_start", "t_end", "outcome"}],
     "metrics": {...}, "objects": {"<id>": {"final_pose": [x, y, z, qx, qy, qz, qw],
                                            "in_zone": "<zone or null>"}},
     "wall_time_s"}

``objects`` holds the objects the task moves (the others never leave their scenario pose).

``report.md`` has the summary, the state machine's timeline, the metrics and the plots, and links
the playback.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from wbc.log import state_changes


@dataclass
class RunReport:
    """What a run produced, in JSON-able form (see the module docstring)."""

    scenario: str
    robot: str
    seed: int
    success: bool
    failure_reason: str | None
    fsm: list[dict[str, Any]]
    metrics: dict[str, Any]
    objects: dict[str, dict[str, Any]]
    wall_time_s: float
    events: list[tuple[float, str]] = field(default_factory=list)
    plots: list[str] = field(default_factory=list)
    playback: str | None = None
    sim_time_s: float = 0.0

    def to_json(self) -> dict[str, Any]:
        """The report as JSON-ready data (metrics made plain, times rounded to ms / 0.1 ms)."""
        return {"scenario": self.scenario, "robot": self.robot, "seed": self.seed,
                "success": self.success, "failure_reason": self.failure_reason,
                "fsm": self.fsm, "metrics": _jsonable(self.metrics), "objects": self.objects,
                "wall_time_s": round(self.wall_time_s, 3),
                "sim_time_s": round(self.sim_time_s, 4),
                "events": [{"t": t, "text": s} for t, s in self.events]}


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if np.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


def write_json(report: RunReport, run_dir: Path) -> Path:
    """Write ``run_dir/report.json``; returns its path."""
    path = run_dir / "report.json"
    path.write_text(json.dumps(report.to_json(), indent=2) + "\n")
    return path


def write_markdown(report: RunReport, run_dir: Path) -> Path:
    """report.md: summary, timeline, metrics, plots, playback link."""
    status = "**succeeded**" if report.success else f"**failed**: {report.failure_reason}"
    lines = [f"# Run of `{report.scenario}`", "",
             f"The task {status}.", "",
             f"- robot: `{report.robot}`, seed {report.seed}",
             f"- simulated time: {report.sim_time_s:.2f} s, wall time: {report.wall_time_s:.1f} s"]
    for name, obj in report.objects.items():
        p = obj["final_pose"]
        where = f"in zone `{obj['in_zone']}`" if obj["in_zone"] else "in no drop zone"
        lines.append(f"- object `{name}` ends at ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, {where}")
    if report.playback:
        lines += ["", f"**Playback**: open [{report.playback}]({report.playback}) in a browser "
                      "(self-contained, no network needed)."]
    lines += ["", "## Timeline", "", "| state | start [s] | end [s] | outcome |",
              "|---|---:|---:|---|"]
    for row in report.fsm:
        end = "" if row["t_end"] is None else f"{row['t_end']:.2f}"
        lines.append(f"| {row['state']} | {row['t_start']:.2f} | {end} | {row['outcome'] or ''} |")
    if report.events:
        lines += ["", "## Events", ""]
        lines += [f"- t = {t:.2f} s: {text}" for t, text in report.events]
    lines += ["", "## Metrics", ""]
    lines += _metric_tables(report.metrics)
    if report.plots:
        lines += ["", "## Plots", ""]
        for plot in report.plots:
            lines += [f"![{Path(plot).stem}]({plot})", ""]
    path = run_dir / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _metric_tables(metrics: dict[str, Any]) -> list[str]:
    """Tracking summary, per-joint errors and saturation as tables; the rest as a list."""
    m = dict(metrics)
    out: list[str] = []
    tracking = m.pop("tracking", None)
    if tracking:
        out += ["| tracking | value |", "|---|---:|"]
        out += [f"| {k} | {v:.4g} |" for k, v in tracking.items()]
        out.append("")
    arm = m.pop("arm", None)
    saturation = m.pop("saturation", {})
    if arm:
        sat = saturation.get("per_joint", {})
        out += ["| joint | RMS error | max error | final error | time at effort limit [s] |",
                "|---|---:|---:|---:|---:|"]
        for joint, e in arm["per_joint"].items():
            out.append(f"| {joint} | {e['rms']:.3g} | {e['max']:.3g} | {e['final']:.3g} | "
                       f"{sat.get(joint, 0.0):.3g} |")
        for joint, seconds in sat.items():  # the other actuators: fingers, wheels
            if joint not in arm["per_joint"]:
                out.append(f"| {joint} | - | - | - | {seconds:.3g} |")
        out += ["", "(errors in rad for revolute joints, m for the torso; the fingers and "
                "wheels track no joint reference)", ""]
    if saturation:
        out.append(f"- any actuator at its effort limit: {saturation['time_s']:.3g} s")
    return out + _metric_lines(m)


def _metric_lines(metrics: dict[str, Any], indent: str = "") -> list[str]:
    out = []
    for key, value in metrics.items():
        if isinstance(value, dict):
            out.append(f"{indent}- {key}:")
            out += _metric_lines(value, indent + "  ")
        elif isinstance(value, float):
            out.append(f"{indent}- {key}: {value:.6g}")
        else:
            out.append(f"{indent}- {key}: {value}")
    return out


# ------------------------------------------------------------------ metrics and plots of a run
def task_metrics(ctx, log) -> dict[str, Any]:
    """Tracking metrics of a task run (see :mod:`wbc.metrics` for the definitions).

    ``tracking`` uses the same keys as ``wbc bench sim``: ``<law>_rms_rad`` for the arm
    (torso + arm + head joints, over the whole run), the base's RMS cross-track error, final
    position and heading errors, and the largest lateral velocity (0 for a diff drive). The
    whole-body keys (``ee_rms_pos_err_m``, ``limit_violations``, ``min_stability_margin_m``...)
    are :func:`wbc.wholebody.run_metrics.whole_body_metrics`'s.
    """
    from wbc import metrics
    from wbc.wholebody.run_metrics import whole_body_metrics

    if len(log) < 2:
        return {}
    robot = ctx.robot
    joints = list(ctx.arm_joints)  # the columns of the q_ref channel
    arm = metrics.joint_tracking(robot, log, joints, "q_ref")
    base = metrics.base_tracking(robot, log, "base_ref")
    law = ctx.scenario.control.arm
    return {
        "tracking": {f"{law}_rms_rad": arm["rms"],
                     "base_rms_cross_track_m": base["rms_cross_track_m"],
                     "base_final_pos_err_m": base["final_pos_err_m"],
                     "base_final_yaw_err_rad": abs(base["final_yaw_err_rad"]),
                     "max_lateral_velocity_mps": base["max_lateral_velocity_mps"]},
        "arm": arm,
        "base": base,
        "saturation": metrics.saturation(robot, log),
        "base_route_m": float(sum(r.cost_m for r in ctx.astar_results)),
        "min_clearance_m": metrics.clearance(robot, ctx.scenario.world(), log).to_json(),
        **whole_body_metrics(robot, log, ctx.gripper_errors,
                             [t for t, text in ctx.events if text.startswith("grasped")]),
    }


def write_plots(ctx, log, out_dir: Path) -> list[str]:
    """The run's figures (PNG): arm joints against their references, base path on the map,
    tracking errors, the gripper's gap and force; the task's states shaded on the time plots.
    Returns paths relative to the run directory."""
    from wbc import plots

    if len(log) < 2:
        return []
    out_dir.mkdir(parents=True, exist_ok=True)
    robot = ctx.robot
    joints = list(ctx.arm_joints)
    states = state_changes(log)
    paths = plots.plot_joints(robot, log, joints, out_dir, prefix="arm", ref_channel="q_ref",
                              v_ref_channel="v_ref", a_ref_channel="a_ref", states=states)
    planned = (np.concatenate([tr.path_xy for tr in ctx.base_plans])
               if ctx.base_plans else None)
    paths.append(plots.plot_base_path(robot, log, out_dir / "base_path.png",
                                      planned_xy=planned, grid=ctx.grid))
    paths.append(plots.plot_tracking_error(robot, log, out_dir / "tracking_error.png",
                                           joints=joints, states=states))
    if robot.gripper is not None:
        paths.append(plots.plot_gripper(robot, log, out_dir / "gripper.png", states=states))
    run_dir = out_dir.parent
    return [str(Path(p).relative_to(run_dir)) for p in paths]
