"""``wbc bench wbc``: whole-body controllers on the drive-and-reach path, side by side.

The path (:mod:`wbc.bench.drive_and_reach`): Fetch's gripper 3 m ahead, then 1 m sideways to the
base's heading, at 0.2 m/s with quintic speed ramps, 200 Hz, from :data:`START_POSITIONS`.
Every solver tracks it from the same start, kinematically (each tick's solution integrated over
1/200 s) unless said otherwise, and :func:`wbc.bench.tracking.summarize` measures every run the
same way: tick time (median, 95th percentile), the gripper's RMS position and rotation errors
against the path, and the largest sideways speed of the axle.

Rows:

* ``wbc_velocity``, ``wbc_torque``: wbc's own WholeBodyController (:mod:`wbc.wholebody`) at
  each level, kinematically (its top-level figures, nested as ``kinematic`` too) and closed loop
  in the simulator at 1 kHz (``closed_loop``; the velocity level's QP at 200 Hz driving the wheel
  PI and computed torque, the torque level's QP every step), through the adapter
  (:mod:`wbc.bench.wbc_rows`)

      run_wbc(robot: Robot, path: GripperPath, q0: np.ndarray, level: str,
              closed_loop: bool = False) -> TrackedRun

  (``level`` "velocity" | "torque"; a :class:`~wbc.bench.tracking.TrackedRun` holds the tick
  times and the gripper's and base_link's poses at t_0 .. t_N; the tick is the controller's
  ``update`` / ``update_torque``: its QP built and solved). A row is left out, with a note,
  while ``wbc.wholebody`` has no controller of its level.
* ``placo``: PlaCo 0.10.2 in its own environment (:mod:`wbc.bench.placo_peer`), one hard wheel
  and one hard omniwheel.
* ``rtb_holistic``: the Robotics Toolbox for Python's holistic mobile-manipulation QP
  (Haviland et al. 2022) on a model built from our URDF (:mod:`wbc.bench.rtb_peer`).

Exit codes: 0 when every solver that ran finished the path, 1 when one failed part-way, 2 on bad
arguments.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

from wbc.bench.common import machine_info, write_json
from wbc.bench.drive_and_reach import (
    GRIPPER_FRAME,
    RATE_HZ,
    START_POSITIONS,
    axle_point,
    drive_and_reach_path,
    start_configuration,
)
from wbc.bench.tracking import TrackedRun, summarize
from wbc.errors import WbcError
from wbc.planning.cartesian import GripperPath
from wbc.robot import Robot, load_robot

__all__ = ["SOLVERS", "PeerUnavailable", "main", "run", "run_wbc"]

SOLVERS = ("wbc_velocity", "wbc_torque", "placo", "rtb_holistic")
_PACKAGES = ("numpy", "pinocchio", "proxsuite", "qpsolvers", "roboticstoolbox")
#: Figures the issue measured on this path elsewhere, printed beside ours for comparison.
ISSUE_FIGURES = ("issue 11's figures: placo 0.010-0.020 ms per tick, EE RMS 0.31 mm / 3e-4 rad; "
                 "the toolbox's QP 0.196 ms per tick, EE RMS 0.96 mm")


class PeerUnavailable(WbcError):
    """A solver cannot run here (not installed, or not built yet): its row is left out."""


def run_wbc(robot: Robot, path: GripperPath, q0: np.ndarray, level: str,
            closed_loop: bool = False) -> TrackedRun:
    """Track the path with wbc's WholeBodyController (:mod:`wbc.bench.wbc_rows`).

    Raises:
        PeerUnavailable: The controller of ``level`` is not on this branch yet.
    """
    from wbc.bench.wbc_rows import controller_class
    from wbc.bench.wbc_rows import run_wbc as run

    if controller_class(level) is None:
        raise PeerUnavailable(f"wbc.wholebody has no {level}-level controller on this branch "
                              "yet")
    return run(robot, path, q0, level, closed_loop)


def _run_placo(robot: Robot, path: GripperPath, q0: np.ndarray, wheel_mode: str) -> TrackedRun:
    from wbc.bench.placo_peer import PlacoUnavailable, run_placo

    try:
        return run_placo(robot, path, q0, wheel_mode=wheel_mode)
    except PlacoUnavailable as exc:
        raise PeerUnavailable(str(exc)) from None


def _run_rtb(robot: Robot, path: GripperPath, q0: np.ndarray) -> TrackedRun:
    if importlib.util.find_spec("roboticstoolbox") is None:
        raise PeerUnavailable("roboticstoolbox-python is not installed (the bench extra)")
    from wbc.bench.rtb_peer import run_rtb_holistic

    return run_rtb_holistic(robot, path, q0)


def run(solvers: tuple[str, ...] = SOLVERS, *, robot: Robot | None = None,
        path: GripperPath | None = None, wheel_mode: str = "hard_wheel_hard_omniwheel",
        closed_loop: bool = True, progress: bool = False) -> dict:
    """Run the solvers on the path.

    Returns:
        ``{"solvers": {name: figures (+ "notes")}, "skipped": {name: why},
        "failed": {name: why}}``. A wbc row's top-level figures are its kinematic run's (the
        comparison with the peers, who run kinematically), nested as ``"kinematic"`` too, and
        with ``closed_loop`` its simulator run's under ``"closed_loop"``. A solver that stopped
        part-way or raised is in "failed" only, with its error; the others still run.
    """
    robot = load_robot("fetch") if robot is None else robot
    q0 = start_configuration(robot)
    path = drive_and_reach_path(robot, q0) if path is None else path
    p_axle = axle_point(robot)

    def figures(tracked: TrackedRun) -> dict:
        if "error" in tracked.notes:
            raise WbcError(tracked.notes["error"])
        return {**summarize(tracked, path, p_axle), "notes": dict(tracked.notes)}

    def wbc_row(level: str) -> dict:
        kinematic = figures(run_wbc(robot, path, q0, level))
        entry = {**kinematic, "kinematic": kinematic}
        if closed_loop:
            entry["closed_loop"] = figures(run_wbc(robot, path, q0, level, closed_loop=True))
        return entry

    runners: dict[str, Callable[[], dict]] = {
        "wbc_velocity": lambda: wbc_row("velocity"),
        "wbc_torque": lambda: wbc_row("torque"),
        "placo": lambda: figures(_run_placo(robot, path, q0, wheel_mode)),
        "rtb_holistic": lambda: figures(_run_rtb(robot, path, q0)),
    }
    out: dict = {"solvers": {}, "skipped": {}, "failed": {}}
    for name in solvers:
        if name not in runners:
            raise WbcError(f"unknown solver {name!r}; valid solvers: {', '.join(SOLVERS)}")
        if progress:
            print(f"  {name} ...", file=sys.stderr, flush=True)
        try:
            out["solvers"][name] = runners[name]()
        except PeerUnavailable as exc:
            out["skipped"][name] = str(exc)
        except Exception as exc:  # noqa: BLE001 - one peer's failure must not hide the others'
            out["failed"][name] = f"{type(exc).__name__}: {exc}"
    return out


def _table(result: dict) -> str:
    head = (f"{'solver':<14} {'run':<17} {'tick median ms':>14} {'tick p95 ms':>11}"
            f" {'QP median ms':>12} {'EE RMS mm':>9} {'EE RMS rad':>10} {'max lateral m/s':>15}")
    lines = [head, "-" * len(head)]
    for name, entry in result["solvers"].items():
        runs = [("kinematic", entry)]
        if "closed_loop" in entry:
            runs.append(("closed loop 1 kHz", entry["closed_loop"]))
        for run_name, s in runs:
            qp = s["notes"].get("qp_solve_median_ms")
            qp = f"{qp:>12.4f}" if qp is not None else f"{'-':>12}"
            lines.append(
                f"{name:<14} {run_name:<17} {s['tick_median_ms']:>14.4f} {s['tick_p95_ms']:>11.4f}"
                f" {qp} {s['ee_rms_pos_err_m'] * 1e3:>9.4f} {s['ee_rms_rot_err_rad']:>10.2e}"
                f" {s['max_lateral_velocity_mps']:>15.2e}")
    for name, why in result["skipped"].items():
        lines.append(f"{name:<14} (not run: {why})")
    for name, why in result["failed"].items():
        lines.append(f"{name:<14} (FAILED: {why})")
    lines.append("tick: the solver's whole control step (kinematics, QP set-up and solve); "
                 "QP: the QP solver's call alone, where it is separate")
    lines.append(ISSUE_FIGURES)
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the table, optionally write JSON (module docstring)."""
    parser = argparse.ArgumentParser(
        prog="wbc bench wbc",
        description="Whole-body controllers on the drive-and-reach path (3 m ahead, 1 m "
                    "sideways, 0.2 m/s, 200 Hz): wbc, PlaCo and the Robotics Toolbox's holistic "
                    "QP side by side.")
    parser.add_argument("--solvers", default=",".join(SOLVERS),
                        help=f"comma-separated subset of {','.join(SOLVERS)} (default: all)")
    parser.add_argument("--placo-wheels", default="hard_wheel_hard_omniwheel",
                        choices=["hard_wheel_hard_omniwheel", "soft_wheels", "hard_wheels"],
                        help="PlaCo's wheel tasks (default: one hard wheel + one hard omniwheel)")
    parser.add_argument("--no-closed-loop", action="store_true",
                        help="skip wbc's simulator runs (kinematic only)")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE",
                        help="write the results to this file")
    args = parser.parse_args(argv)
    solvers = tuple(s.strip() for s in args.solvers.split(",") if s.strip())
    bad = [s for s in solvers if s not in SOLVERS]
    if bad or not solvers:
        print(f"error: --solvers: expected names from {','.join(SOLVERS)}, got "
              f"{args.solvers!r}", file=sys.stderr)
        return 2
    robot = load_robot("fetch")
    path = drive_and_reach_path(robot)
    print(f"drive-and-reach: {path.duration:g} s, {path.times(RATE_HZ).size - 1} ticks at "
          f"{RATE_HZ:g} Hz", file=sys.stderr)
    try:
        result = run(solvers, robot=robot, path=path, wheel_mode=args.placo_wheels,
                     closed_loop=not args.no_closed_loop, progress=True)
    except WbcError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(_table(result))
    if args.json is not None:
        write_json(args.json, {
            "machine": machine_info(_PACKAGES),
            "path": {**path.to_dict(), "frame": GRIPPER_FRAME, "rate_hz": RATE_HZ,
                     "start_configuration": START_POSITIONS},
            **result,
        })
    return 1 if result["failed"] else 0


if __name__ == "__main__":
    sys.exit(main())
