"""Benchmark of simulation and control: tracking quality and speed, with MuJoCo side by side.

Scenarios (full Fetch model, dt = 1 ms, controllers at 1 kHz, references streamed at 200 Hz):

* **arm reach**: tuck -> a shelf pre-grasp pose (torso raised to 0.25 m, arm stretched forward,
  gripper level at about 0.96 m height, 1.1 m ahead), one synchronised quintic
  (:class:`~wbc.planning.quintic.JointTrajectory`, 80 % of the URDF velocity limits, 1.5 rad/s^2,
  torso 0.1 m/s^2), then 1 s of hold. Torso + arm under computed torque (or PID), head and
  fingers under PID, wheels held by the base tracker at the start pose.
* **base route**: an A*-planned route (8-connected, octile) on a 9 m x 6 m map with two blocks,
  inflated by the footprint radius, smoothed and time-parameterised by
  :func:`~wbc.planning.base_path.plan_base_trajectory` (about 8 m with two rounded turns, up to
  1 m/s), then 2 s at the goal. Kanayama tracking + wheel PI; torso and arm held by computed
  torque (Hold of the tuck pose), head and fingers by PID. This is the speed figure: the full
  robot under computed torque plus base tracking, logging at 100 Hz.
* **MuJoCo**: our URDF loaded by MuJoCo (``<mujoco><compiler discardvisual="true"/></mujoco>``
  inserted, the fingers' inertia made consistent), the base given planar joints (slide x, slide
  y, hinge yaw: no nonholonomic constraint, which MuJoCo cannot express the same way) and
  contacts disabled, the default Euler integrator at 1 ms. Timed: ``mj_step`` alone, and the
  comparable control loop ``mj_step1``; computed torque on torso + arm from MuJoCo's own M
  (``mj_mulM``) and bias forces; PD on head and fingers; P on the wheel rates; ``mj_step2``.

What each loop does per step beyond its simulator (the comparison is kept as above; where the
work differs, ours does more): our computed torque runs its own model's dynamics (a CRBA, for
the consistent estimate of the uncontrolled accelerations and for ``M a``, and a
nonLinearEffects for ``h``), MuJoCo's reuses the simulator's M and bias forces (``a_u = 0``);
our head and fingers get gravity feed-forward (one more Pinocchio call), MuJoCo's a plain PD;
our base runs the Kanayama law at 200 Hz and the wheel PI, MuJoCo's wheels a P on their rates;
ours logs at 100 Hz, MuJoCo's not at all. Both sample their joint reference through the same
:class:`~wbc.control.rate_limited.RateLimited`.

Run: ``python -m wbc.bench.sim [--json FILE] [--plots DIR]`` (wired as ``wbc bench sim``).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import wbc
from wbc import metrics
from wbc.angles import unwrap_near
from wbc.bench.common import machine_info, write_json
from wbc.control.base_tracking import BaseTracker
from wbc.control.compose import compose
from wbc.control.computed_torque import ComputedTorque
from wbc.control.pid import JointPID
from wbc.control.rate_limited import RateLimited
from wbc.log import RunLog
from wbc.references import Hold
from wbc.robot import Robot
from wbc.sim.simulator import SimOptions, Simulator

__all__ = ["PREGRASP", "arm_reach_trajectory", "base_route", "main", "run_arm_reach",
           "run_base_route"]

#: The shelf pre-grasp pose of the arm reach [rad | m].
PREGRASP = {"torso_lift_joint": 0.25, "shoulder_pan_joint": 0.0, "shoulder_lift_joint": 0.3,
            "upperarm_roll_joint": 0.0, "elbow_flex_joint": -0.4, "forearm_roll_joint": 0.0,
            "wrist_flex_joint": 0.1, "wrist_roll_joint": 0.0}
#: Packages whose versions go into the JSON's machine entry.
_PACKAGES = ("numpy", "pinocchio", "numba", "wbc", "mujoco")


class StaticPose:
    """A base reference standing still at (x, y, yaw): ``sample(t) = (x, y, yaw, 0, 0)``."""

    def __init__(self, x: float, y: float, yaw: float):
        self._value = (float(x), float(y), float(yaw), 0.0, 0.0)

    def sample(self, t):
        return self._value


@dataclass(frozen=True)
class RunResult:
    """Outcome of one scenario: metrics (JSON-able), timing and the log."""

    metrics: dict
    steps: int
    wall_s: float
    log: RunLog

    @property
    def steps_per_s(self) -> float:
        return self.steps / self.wall_s


def arm_reach_trajectory(robot: Robot, t0: float = 0.0):
    """(trajectory, joints, q_start): the tuck -> pre-grasp quintic of torso + arm."""
    from wbc.planning.quintic import JointTrajectory

    joints = list(robot.group("torso").joints) + list(robot.group("arm").joints)
    q_start = robot.pose("tuck")
    q_goal = robot.configuration(PREGRASP, q_start)
    p0 = np.array([robot.get_joint(q_start, j) for j in joints])
    p1 = np.array([robot.get_joint(q_goal, j) for j in joints])
    for k, j in enumerate(joints):  # continuous joints: the short way round
        if robot.is_continuous(j):
            p1[k] = unwrap_near(p1[k], p0[k])
    v_max = 0.8 * robot.velocity_limit[[robot.joint_v(j).start for j in joints]]
    a_max = np.array([0.1 if j == "torso_lift_joint" else 1.5 for j in joints])
    traj = JointTrajectory.quintic(joints, p0, p1, v_max=v_max, a_max=a_max, t0=t0)
    return traj, joints, q_start


def base_route(robot: Robot):
    """(trajectory, grid, route): the standard A*-planned, time-parameterised base route."""
    from wbc.planning.astar import plan_world
    from wbc.planning.base_path import PathOptions, plan_base_trajectory
    from wbc.planning.grid import OccupancyGrid

    grid = OccupancyGrid.empty((9.0, 6.0), 0.05)
    grid = grid.with_rectangle((2.0, 4.0), (4.0, 4.0)).with_rectangle((7.4, 1.25), (3.2, 2.5))
    base = robot.mobile_base()
    inflated = grid.inflate(base.footprint_radius)
    start, goal = (1.0, 1.0, 0.0), (8.0, 4.3, 0.0)
    route = plan_world(inflated, start[:2], goal[:2])
    traj = plan_base_trajectory(inflated, start, goal, route, base.limits,
                                PathOptions(turn_in_place_threshold_rad=math.radians(100.0)),
                                axle_offset=base.axle_offset)
    return traj, grid, route


def _run(sim: Simulator, controller, duration: float, log: RunLog, channels) -> tuple[int, float]:
    steps = int(round(duration / sim.dt))
    t0 = time.perf_counter()
    sim.run(controller, duration, log=log, channels=channels)
    return steps, time.perf_counter() - t0


def run_arm_reach(robot: Robot, controller: str = "computed_torque", dt: float = 1e-3,
                  hold_s: float = 1.0, log_every: int = 10, **controller_options) -> RunResult:
    """The arm reach under ``"computed_torque"`` or ``"pid"``; metrics over the whole run."""
    traj, joints, q_start = arm_reach_trajectory(robot)
    sim = Simulator(robot, q_start, options=SimOptions(dt=dt))
    arm: ComputedTorque | JointPID
    if controller == "computed_torque":
        arm = ComputedTorque(robot, joints, traj, **controller_options)
    elif controller == "pid":
        arm = JointPID(robot, joints, traj, **controller_options)
    else:
        raise wbc.UnknownNameError("arm controller", controller, ("computed_torque", "pid"))
    ctrl = compose(arm, JointPID(robot, "head+gripper"),
                   BaseTracker(robot, StaticPose(*robot.base_pose(q_start))))
    log = RunLog.for_robot(robot, dt=dt, decimation=log_every, scenario="arm_reach",
                           controller=controller)

    def channels(state):
        # the reference the controller tracks (its 200 Hz stream); rows fall on the ticks
        # (every 10 ms), where it is the trajectory's own value, at no extra cost
        reference = arm.reference
        if reference is None:  # a JointPID holding still: nothing to log
            return {}
        q_ref, v_ref, a_ref = reference.sample(state.t)
        return {"q_ref": q_ref, "v_ref": v_ref, "a_ref": a_ref}

    duration = traj.duration + hold_s
    steps, wall = _run(sim, ctrl, duration, log, channels)
    m = metrics.joint_tracking(robot, log, joints)
    m["saturation_s"] = metrics.saturation(robot, log, joints)["time_s"]
    m["duration_s"] = duration
    return RunResult(m, steps, wall, log)


def run_base_route(robot: Robot, law: str = "kanayama", dt: float = 1e-3, settle_s: float = 2.0,
                   log_every: int = 10) -> RunResult:
    """The base route with ``law``; the arm held by computed torque (see the module docstring)."""
    traj, _, _ = base_route(robot)
    x0, y0, yaw0 = traj.sample(traj.t0)[:3]
    q_start = robot.with_base_pose(robot.pose("tuck"), x0, y0, yaw0)
    sim = Simulator(robot, q_start, options=SimOptions(dt=dt))
    arm_joints = list(robot.group("torso").joints) + list(robot.group("arm").joints)
    hold = Hold([robot.get_joint(q_start, j) for j in arm_joints])
    base = BaseTracker(robot, traj, law=law)
    ctrl = compose(ComputedTorque(robot, arm_joints, hold), JointPID(robot, "head+gripper"), base)
    log = RunLog.for_robot(robot, dt=dt, decimation=log_every, scenario="base_route", law=law)

    def channels(state):
        # the tracker's 200 Hz sample (the trajectory at the row's time, rows being on ticks)
        ref = base.reference if base.reference is not None else traj.sample(state.t)
        return {"base_ref": ref, "twist_cmd": base.twist_command}

    duration = traj.duration + settle_s
    steps, wall = _run(sim, ctrl, duration, log, channels)
    m = metrics.base_tracking(robot, log)
    m["path_length_m"] = float(traj.path.length)
    m["duration_s"] = duration
    m["max_speed_mps"] = float(np.max(np.abs(log.v[:, 0])))
    drive = robot.mobile_base()
    m["saturation_s"] = metrics.saturation(robot, log, [drive.right_wheel,
                                                        drive.left_wheel])["time_s"]
    return RunResult(m, steps, wall, log)


# --------------------------------------------------------------------------- MuJoCo
def mujoco_model(robot: Robot, dt: float = 1e-3):
    """Our URDF in MuJoCo: planar base joints, no contacts, consistent finger inertia."""
    import mujoco

    xml = Path(robot.urdf_path).read_text()
    bad = '<inertia ixx="0.002" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
    # MuJoCo refuses a principal moment larger than the sum of the others (iyy = izz = 0):
    # keep ixx and raise iyy = izz to 0.0011 (the smallest values meeting the triangle
    # inequality with margin).
    xml = xml.replace(bad, '<inertia ixx="0.002" ixy="0" ixz="0" iyy="0.0011" iyz="0" '
                           'izz="0.0011"/>')
    xml = xml.replace('<robot name="fetch">', '<robot name="fetch">\n  <mujoco><compiler '
                      'discardvisual="true" fusestatic="false"/></mujoco>', 1)
    spec = mujoco.MjSpec.from_string(xml)
    body = spec.body("base_link")
    for name, kind, axis in (("base_x", mujoco.mjtJoint.mjJNT_SLIDE, [1, 0, 0]),
                             ("base_y", mujoco.mjtJoint.mjJNT_SLIDE, [0, 1, 0]),
                             ("base_yaw", mujoco.mjtJoint.mjJNT_HINGE, [0, 0, 1])):
        body.add_joint(name=name, type=kind, axis=axis)
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    spec.option.timestep = dt
    return spec.compile()


def run_mujoco(robot: Robot, seconds: float = 5.0, dt: float = 1e-3) -> dict:
    """Steps/s of ``mj_step`` alone and of the comparable control loop (module docstring)."""
    import mujoco

    model = mujoco_model(robot, dt)
    data = mujoco.MjData(model)
    traj, joints, q_start = arm_reach_trajectory(robot)

    def dof(name):
        return model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]

    def qadr(name):
        return model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]

    for j in robot.joint_names:
        if j != "base":
            data.qpos[qadr(j)] = robot.get_joint(q_start, j)
    ct_dof = np.array([dof(j) for j in joints])
    ct_q = np.array([qadr(j) for j in joints])
    pd = list(robot.group("head").joints) + list(robot.group("gripper").joints)
    pd_dof = np.array([dof(j) for j in pd])
    pd_q = np.array([qadr(j) for j in pd])
    pd_ref = np.array([robot.get_joint(q_start, j) for j in pd])
    pd_kp = np.array([float(robot.gains["pid"][j]["kp"]) for j in pd])
    pd_kd = np.array([float(robot.gains["pid"][j]["kd"]) for j in pd])
    base = robot.mobile_base()
    wheels = np.array([dof(base.right_wheel), dof(base.left_wheel)])
    gains = robot.gains["computed_torque"]
    kp, kd = float(gains["kp"]), float(gains["kd"])
    n = int(round(seconds / dt))
    state0 = (data.qpos.copy(), data.qvel.copy())

    mujoco.mj_forward(model, data)
    data.qfrc_applied[:] = data.qfrc_bias  # constant gravity compensation, as for ours
    t0 = time.perf_counter()
    for _ in range(n):
        mujoco.mj_step(model, data)
    step_only = n / (time.perf_counter() - t0)
    data.qfrc_applied[:] = 0.0

    mujoco.mj_resetData(model, data)
    data.qpos[:], data.qvel[:] = state0
    mujoco.mj_forward(model, data)
    a = np.zeros(model.nv)
    res = np.zeros(model.nv)
    sampler = RateLimited(traj, 200.0, "extrapolate")
    sampler.sample(0.001)  # load the compiled kernels before timing
    sampler.reset()
    t0 = time.perf_counter()
    for k in range(n):
        t = k * dt
        mujoco.mj_step1(model, data)
        q_ref, v_ref, a_ref = sampler.sample(t)
        a[:] = 0.0
        a[ct_dof] = a_ref + kd * (v_ref - data.qvel[ct_dof]) + kp * (q_ref - data.qpos[ct_q])
        mujoco.mj_mulM(model, data, res, a)
        tau = np.zeros(model.nv)
        tau[ct_dof] = (res + data.qfrc_bias)[ct_dof]
        tau[pd_dof] = pd_kp * (pd_ref - data.qpos[pd_q]) - pd_kd * data.qvel[pd_dof]
        tau[wheels] = -8.0 * data.qvel[wheels]
        data.qfrc_applied[:] = tau
        mujoco.mj_step2(model, data)
    loop = n / (time.perf_counter() - t0)
    return {"steps_per_s": loop, "mj_step_only_steps_per_s": step_only,
            "version": mujoco.__version__, "nv": int(model.nv),
            "step_only": "mj_step under a constant gravity-compensation force",
            "compared": "mj_step1 + computed torque (mj_mulM + qfrc_bias) on torso+arm, PD on "
                        "head+fingers, P on wheel rates + mj_step2; planar base joints, contacts "
                        "disabled, Euler integrator, dt = 1 ms"}


def sim_step_rate(robot: Robot, seconds: float = 5.0, dt: float = 1e-3) -> float:
    """Steps/s of :meth:`Simulator.step` alone under a constant effort (no controller)."""
    sim = Simulator(robot, robot.pose("ready"), options=SimOptions(dt=dt))
    tau = pin_gravity(robot, robot.pose("ready"))
    n = int(round(seconds / dt))
    t0 = time.perf_counter()
    for _ in range(n):
        sim.step(tau)
    return n / (time.perf_counter() - t0)


def pin_gravity(robot: Robot, q: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    g = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
    g[:3] = 0.0
    return g


# --------------------------------------------------------------------------- report
def _warm_up(robot: Robot) -> None:
    """Compile (or load from cache) the numba kernels outside the timed runs."""
    traj, joints, q_start = arm_reach_trajectory(robot)
    sim = Simulator(robot, q_start)
    ctrl = compose(ComputedTorque(robot, joints, traj), JointPID(robot, "head+gripper"),
                   BaseTracker(robot, StaticPose(0.0, 0.0, 0.0)))
    sim.run(ctrl, 0.05)


def main(argv: list[str] | None = None) -> int:
    """``wbc bench sim``: run the scenarios, print a table, write JSON (and plots)."""
    parser = argparse.ArgumentParser(prog="wbc bench sim", description=__doc__.split("\n")[0])
    parser.add_argument("--json", type=Path, help="write the results to this JSON file")
    parser.add_argument("--plots", type=Path, help="write PNG figures into this folder")
    parser.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo comparison")
    parser.add_argument("--repeats", type=int, default=3,
                        help="timed runs of the speed scenarios; the best counts (default 3)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be >= 1")

    robot = wbc.load_robot("fetch")
    _warm_up(robot)
    ct = run_arm_reach(robot, "computed_torque")
    pid = run_arm_reach(robot, "pid")
    # The speed scenario runs three times (deterministic: same metrics); the best time counts.
    # Each of its runs is followed by one of MuJoCo's loop, so on a shared machine both loops
    # are timed under the same load (alternating, not one batch after the other).
    routes, runs = [], []
    try:
        import mujoco  # noqa: F401
    except ImportError:
        with_mujoco = False
    else:
        with_mujoco = not args.no_mujoco
    for _ in range(args.repeats):
        routes.append(run_base_route(robot, "kanayama"))
        if with_mujoco:
            runs.append(run_mujoco(robot))
    route = max(routes, key=lambda r: r.steps_per_s)
    route_pid = run_base_route(robot, "pid")
    step_rate = max(sim_step_rate(robot) for _ in range(args.repeats))
    mj = None
    if runs:
        mj = dict(runs[0])
        mj["steps_per_s"] = max(r["steps_per_s"] for r in runs)
        mj["mj_step_only_steps_per_s"] = max(r["mj_step_only_steps_per_s"] for r in runs)
        mj["steps_per_s_runs"] = [r["steps_per_s"] for r in runs]
    result = {
        "machine": machine_info(_PACKAGES),
        "steps_per_s": route.steps_per_s,
        "realtime_factor": route.steps_per_s * 1e-3,
        "tracking": {
            "computed_torque_rms_rad": ct.metrics["rms"],
            "pid_rms_rad": pid.metrics["rms"],
            "base_rms_cross_track_m": route.metrics["rms_cross_track_m"],
            "base_final_pos_err_m": route.metrics["final_pos_err_m"],
            "base_final_yaw_err_rad": abs(route.metrics["final_yaw_err_rad"]),
            "max_lateral_velocity_mps": route.metrics["max_lateral_velocity_mps"],
        },
        "mujoco": {"steps_per_s": None if mj is None else mj["steps_per_s"],
                   # ours / MuJoCo's comparable loop, best of each (issue 14: >= 1)
                   "ratio": None if mj is None else route.steps_per_s / mj["steps_per_s"]},
        "details": {
            "speed_scenario": "base route: computed torque (torso+arm hold) + PID (head, "
                              "fingers) + Kanayama base tracking + wheel PI, full robot, dt = 1 "
                              "ms, logging at 100 Hz",
            "simulator_step_only_steps_per_s": step_rate,
            "steps_per_s_runs": [r.steps_per_s for r in routes],
            "timing": f"best of {args.repeats} runs (shared machine)",
            "arm_reach_computed_torque": {**ct.metrics, "steps_per_s": ct.steps_per_s},
            "arm_reach_pid": {**pid.metrics, "steps_per_s": pid.steps_per_s},
            "base_route_kanayama": {**route.metrics, "steps_per_s": route.steps_per_s},
            "base_route_pid": {**route_pid.metrics, "steps_per_s": route_pid.steps_per_s},
            "mujoco": mj,
        },
    }
    for r in (ct, pid):
        for per in r.metrics["per_joint"].values():
            per.pop("final", None)
    _print_table(result)
    if args.plots:
        from wbc import plots

        traj, grid, _ = base_route(robot)
        _, joints, _ = arm_reach_trajectory(robot)
        plots.plot_joints(robot, ct.log, joints, args.plots, prefix="reach_computed_torque")
        plots.plot_joints(robot, pid.log, joints, args.plots, prefix="reach_pid")
        plots.plot_tracking_error(robot, ct.log, args.plots / "reach_error.png", joints=joints,
                                  base_ref_channel=None)
        plots.plot_base_path(robot, route.log, args.plots / "base_route.png",
                             planned_xy=traj.path_xy, grid=grid)
        plots.plot_tracking_error(robot, route.log, args.plots / "base_route_error.png")
    if args.json:
        write_json(args.json, result)
    return 0


def _print_table(result: dict) -> None:
    tr = result["tracking"]
    d = result["details"]
    mj = d["mujoco"]
    rows = [
        ("arm reach, computed torque: RMS joint error", f"{tr['computed_torque_rms_rad']:.2e} rad",
         "<= 1e-3"),
        ("arm reach, PID: RMS joint error", f"{tr['pid_rms_rad']:.2e} rad", "<= 2e-2"),
        ("base route (Kanayama): RMS cross-track", f"{tr['base_rms_cross_track_m'] * 100:.3f} cm",
         "<= 2 cm"),
        ("base route: final position error", f"{tr['base_final_pos_err_m'] * 100:.3f} cm",
         "<= 1 cm"),
        ("base route: final heading error", f"{tr['base_final_yaw_err_rad']:.2e} rad",
         "<= 0.02"),
        ("base route: max lateral velocity", f"{tr['max_lateral_velocity_mps']:.1e} m/s", "0"),
        ("base route (seed PID law): RMS cross-track",
         f"{d['base_route_pid']['rms_cross_track_m'] * 100:.3f} cm", ""),
        ("full robot, CT + base tracking: steps/s", f"{result['steps_per_s']:.0f}", ""),
        ("  real-time factor at dt = 1 ms", f"{result['realtime_factor']:.1f}x", ">= 20x"),
        ("Simulator.step alone: steps/s", f"{d['simulator_step_only_steps_per_s']:.0f}", ""),
    ]
    if mj is not None:
        rows += [("MuJoCo comparable loop: steps/s", f"{mj['steps_per_s']:.0f}", ""),
                 ("  ours / MuJoCo's comparable loop", f"{result['mujoco']['ratio']:.2f}x",
                  ">= 1.0x"),
                 ("MuJoCo mj_step alone: steps/s", f"{mj['mj_step_only_steps_per_s']:.0f}", "")]
    width = max(len(r[0]) for r in rows)
    print(f"{'metric':<{width}}  {'value':>14}  target")
    for name, value, target in rows:
        print(f"{name:<{width}}  {value:>14}  {target}")


if __name__ == "__main__":
    sys.exit(main())
