"""``wbc bench wbc``: the whole-body controllers on the drive-and-reach path.

The gripper of Fetch (``ready`` pose, base at the origin facing +x) follows a straight line 3 m
ahead at constant height and orientation at 0.2 m/s (beyond the arm's reach: the base must
drive), then 1 m sideways to the base's heading (the base must turn), each segment rest to rest
with 1 s smooth ramps (:class:`wbc.planning.cartesian.GripperPath`). Every controller runs

* kinematically at 200 Hz: the QP's output integrated exactly (velocity level: q (+) S nu dt;
  torque level: nu += nu_dot dt, then q), no dynamics;
* closed loop in the simulator at 1 kHz (velocity level: QP at 200 Hz driving the wheel PI and
  computed torque; torque level: QP every simulation step, its torques applied).

Figures per controller: the tick time (median, 95th percentile) of the QP update (FK, targets,
build, solve), the gripper's RMS position and rotation errors against the path, and the largest
lateral velocity of the base at the axle. PlaCo and the Robotics Toolbox's holistic QP, asked
for by issue 11 for the same run, are not wired in yet: their entries say so.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.bench.common import machine_info, write_json
from wbc.configuration import Configuration
from wbc.errors import WbcError
from wbc.kinematics import lateral_velocity
from wbc.planning.cartesian import GripperPath, Segment
from wbc.references import BaseReference, JointReference
from wbc.robot import load_robot
from wbc.sim.simulator import SimOptions, Simulator
from wbc.state import State
from wbc.wholebody.controller import WholeBodyController
from wbc.wholebody.options import WholeBodyOptions

_PACKAGES = ("numpy", "pinocchio", "proxsuite", "placo", "roboticstoolbox")
PATH = {"ahead_m": 3.0, "sideways_m": 1.0, "speed_mps": 0.2, "ramp_s": 1.0, "rate_hz": 200.0,
        "sim_dt_s": 0.001}


def drive_and_reach(robot, q0: np.ndarray, t0: float = 0.5) -> GripperPath:
    """The bench's gripper path from the gripper's pose at q0 (module docstring)."""
    T0 = Configuration(robot, q0).frame_placement(robot.end_effector)
    x, y, yaw = robot.base_pose(q0)
    ahead = np.array([np.cos(yaw), np.sin(yaw), 0.0])
    left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
    p1 = T0.translation + PATH["ahead_m"] * ahead
    p2 = p1 + PATH["sideways_m"] * left
    return GripperPath(T0, [Segment(end=tuple(p1)), Segment(end=tuple(p2))],
                       speed=PATH["speed_mps"], ramp=PATH["ramp_s"], t0=t0)


def _controller(robot, q0, level: str, rate_hz: float) -> WholeBodyController:
    joints = robot.tracked_joints
    arm_ref = JointReference(joints, np.array([robot.get_joint(q0, j) for j in joints]))
    base_ref = BaseReference(robot.base_pose(q0))
    return WholeBodyController(robot, arm_ref, base_ref,
                               WholeBodyOptions(level=level, rate_hz=rate_hz))


def _ee_error(robot, q, path, t) -> tuple[float, float]:
    T = Configuration(robot, q).frame_placement(robot.end_effector)
    e = pin.log6(path.sample(t)[0].actInv(T)).vector
    return float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))


def _figures(ticks, pos, rot, lateral) -> dict:
    ticks_ms = 1e3 * np.asarray(ticks)
    return {"tick_median_ms": float(np.median(ticks_ms)),
            "tick_p95_ms": float(np.percentile(ticks_ms, 95)),
            "ee_rms_pos_err_m": float(np.sqrt(np.mean(np.square(pos)))),
            "ee_rms_rot_err_rad": float(np.sqrt(np.mean(np.square(rot)))),
            "ee_max_pos_err_m": float(np.max(pos)),
            "max_lateral_velocity_mps": float(np.max(lateral))}


def run_kinematic(robot, level: str) -> dict:
    """Integrate the QP's output at 200 Hz along the path (module docstring)."""
    q0 = robot.with_base_pose(robot.pose("ready"), 0.0, 0.0, 0.0)
    path = drive_and_reach(robot, q0)
    dt = 1.0 / PATH["rate_hz"]
    ctrl = _controller(robot, q0, level, PATH["rate_hz"])
    ctrl.set_ee_reference(path)
    q, v = q0.copy(), np.zeros(robot.nv)
    S = ctrl.conf.S
    ticks, pos, rot, lateral = [], [], [], []
    n = int(np.ceil((path.t_end + 1.0) / dt))
    for k in range(n):
        t = k * dt
        t_start = time.perf_counter()
        if level == "velocity":
            nu = ctrl.update(t, State(t, q, v))
        else:
            ctrl.update_torque(t, State(t, q, v))
            nu = ctrl.conf.nu + dt * ctrl.nu_dot
        ticks.append(time.perf_counter() - t_start)
        v = S @ nu
        q = pin.integrate(robot.model, q, v * dt)
        p, r = _ee_error(robot, q, path, t + dt)
        pos.append(p)
        rot.append(r)
        lateral.append(abs(lateral_velocity(robot, v)))
    return _figures(ticks, pos, rot, lateral)


def run_closed_loop(robot, level: str) -> dict:
    """The controller on the simulator at 1 kHz along the path (module docstring)."""
    q0 = robot.with_base_pose(robot.pose("ready"), 0.0, 0.0, 0.0)
    path = drive_and_reach(robot, q0)
    sim_dt = PATH["sim_dt_s"]
    rate = PATH["rate_hz"] if level == "velocity" else 1.0 / sim_dt
    ctrl = _controller(robot, q0, level, rate)
    ctrl.set_ee_reference(path)
    sim = Simulator(robot, q0, options=SimOptions(dt=sim_dt))
    update = ctrl.update if level == "velocity" else ctrl.update_torque
    timed: list[float] = []

    def timed_update(t, state):  # time the QP ticks only, not the low-level loops
        t_start = time.perf_counter()
        out = update(t, state)
        timed.append(time.perf_counter() - t_start)
        return out

    if level == "velocity":
        ctrl.update = timed_update  # type: ignore[method-assign]
    else:
        ctrl.update_torque = timed_update  # type: ignore[method-assign]
    state = sim.state
    pos, rot, lateral = [], [], []
    n = int(np.ceil((path.t_end + 1.0) / sim_dt))
    for k in range(n):
        state = sim.step(ctrl.command(state.t, state))
        lateral.append(abs(lateral_velocity(robot, state.v)))
        if k % 5 == 4:
            p, r = _ee_error(robot, state.q, path, state.t)
            pos.append(p)
            rot.append(r)
    return _figures(timed, pos, rot, lateral)


def run(levels=("velocity", "torque"), closed_loop: bool = True) -> dict:
    """Every controller's figures, keyed as issue 11's JSON (module docstring)."""
    robot = load_robot("fetch")
    solvers: dict[str, dict] = {}
    for level in levels:
        entry = {"kinematic": run_kinematic(robot, level)}
        if closed_loop:
            entry["closed_loop"] = run_closed_loop(robot, level)
        # the top-level figures are the kinematic run's (the comparison with PlaCo and the
        # toolbox is kinematic); the closed loop is nested
        solvers[f"wbc_{level}"] = {**entry["kinematic"], **entry}
    not_wired = "not run: this benchmark does not drive it yet (issue 11, step 5)"
    solvers["placo"] = {"status": not_wired}
    solvers["rtb_holistic"] = {"status": not_wired}
    return {"machine": machine_info(_PACKAGES), "path": dict(PATH), "solvers": solvers}


def _table(result: dict) -> str:
    head = (f"{'solver':<14} {'run':<12} {'tick med ms':>11} {'tick p95 ms':>11} "
            f"{'EE RMS mm':>9} {'EE max mm':>9} {'EE RMS rad':>10} {'lateral m/s':>11}")
    lines = [head, "-" * len(head)]
    for name, s in result["solvers"].items():
        if "status" in s:
            lines.append(f"{name:<14} {s['status']}")
            continue
        for run_name in ("kinematic", "closed_loop"):
            if run_name not in s:
                continue
            f = s[run_name]
            lines.append(f"{name:<14} {run_name:<12} {f['tick_median_ms']:>11.3f} "
                         f"{f['tick_p95_ms']:>11.3f} {1e3 * f['ee_rms_pos_err_m']:>9.3f} "
                         f"{1e3 * f['ee_max_pos_err_m']:>9.3f} {f['ee_rms_rot_err_rad']:>10.2e} "
                         f"{f['max_lateral_velocity_mps']:>11.1e}")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark; print the table, optionally write JSON. Exit 0, or 2 on bad input."""
    parser = argparse.ArgumentParser(
        prog="wbc bench wbc",
        description="Whole-body controllers on the drive-and-reach path (3 m ahead, then 1 m "
                    "sideways, 0.2 m/s): kinematic at 200 Hz and closed loop at 1 kHz.")
    parser.add_argument("--levels", default="velocity,torque",
                        help="comma-separated subset of velocity,torque (default both)")
    parser.add_argument("--no-closed-loop", action="store_true",
                        help="skip the simulator runs (kinematic only)")
    parser.add_argument("--json", type=Path, default=None, help="write the results to this file")
    args = parser.parse_args(argv)
    levels = tuple(s.strip() for s in args.levels.split(",") if s.strip())
    bad = [lv for lv in levels if lv not in ("velocity", "torque")]
    if bad or not levels:
        print(f"error: --levels: expected velocity and/or torque, got {args.levels!r}",
              file=sys.stderr)
        return 2
    try:
        result = run(levels, closed_loop=not args.no_closed_loop)
    except WbcError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(_table(result))
    if args.json is not None:
        write_json(args.json, result)
    return 0


if __name__ == "__main__":
    sys.exit(main())
