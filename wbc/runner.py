"""Run a scenario: a pure function of (scenario, seed) that writes a run directory.

    scenario.yaml --load--> Scenario --> Robot, World, grid, task state machine
    loop at the sim rate (1 kHz):
        every control period (1 / control.rate_hz): the state machine updates the plans
        controllers -> efforts; simulator.step(dt); the world follows the gripper
        every log period: RunLog.record(...)
    then report.json, report.md (+ .html), plots/*.png, log.npz, playback.html

Nothing in the loop reads the wall clock (except ``--viz``, which only sleeps), so the same
scenario and seed give the same result.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from wbc.collision import CollisionChecker
from wbc.configuration import Configuration
from wbc.control.build import build_controller
from wbc.control.gripper import GripperController
from wbc.errors import SimulationDiverged
from wbc.grasp import grasp_check
from wbc.log import RunLog
from wbc.planning.world_grid import grid_from_world
from wbc.references import BaseReference, FrameReference, JointReference
from wbc.report import RunReport, task_metrics, write_json, write_markdown, write_plots
from wbc.robot import Robot, load_robot
from wbc.scenario import Scenario
from wbc.sim.faults import FaultInjector
from wbc.sim.simulator import SimOptions, Simulator
from wbc.sim.world_sim import SimulatedWorld
from wbc.task.context import TaskContext
from wbc.task.fsm import FAILED, StateMachine
from wbc.task.pick_place import build_task
from wbc.wholebody.controller import WholeBodyController
from wbc.wholebody.rollout import WholeBodyRollout

LEFT_PADS = 1e-3  # [m] a held object with a pad farther than this off its surface is lost


@dataclass
class RunResult:
    """What :func:`run` returns: the report, the log and where they were written."""

    report: RunReport
    log: RunLog
    run_dir: Path | None
    context: TaskContext


def run(scenario: Scenario, run_dir: Path | None = None, seed: int | None = None,
        viewer=None, progress=None) -> RunResult:
    """Simulate a validated scenario.

    Args:
        scenario: From :func:`wbc.scenario.load`.
        run_dir: Where to write the outputs (None: write nothing).
        seed: Overrides ``scenario.sim.seed``.
        viewer: Optional live viewer with ``update(t, q, world)``.
        progress: Optional callable ``progress(t, fraction, state_name)``: simulated time [s],
            the fraction of the task's states begun (0 to 1), the current state.

    Returns:
        The :class:`RunResult`. A diverged simulation or a failed task is a report with
        ``success = False``, not an exception; the log up to that point is kept.
    """
    wall0 = time.perf_counter()
    if seed is not None:
        scenario = scenario.with_seed(seed)
    robot = load_robot(scenario.robot.name)
    world = scenario.world()
    grid = grid_from_world(world, scenario.map.resolution, scenario.map.file)
    x0, y0, yaw0 = scenario.robot.start
    q0 = robot.with_base_pose(robot.pose(scenario.robot.pose), x0, y0, yaw0)

    sim_dt = scenario.sim.dt
    sim = Simulator(robot, q0, options=SimOptions(dt=sim_dt))
    faults = (FaultInjector(scenario.faults, robot, scenario.sim.seed)
              if scenario.faults.any else None)
    if faults is not None:
        faults.effort_limits(sim.effort_limit)
    arm_joints = robot.tracked_joints
    arm_ref = JointReference(arm_joints, np.array([robot.get_joint(q0, j) for j in arm_joints]))
    base_ref = BaseReference(np.array([x0, y0, yaw0]))
    gripper = None
    if robot.gripper is not None:
        gripper = GripperController(robot)
        gripper.set_command(gripper.gap(q0), gripper.limit)
    ee_ref = FrameReference()  # the gripper's task-space reference (whole-body control)
    # With perception error the task's collision checks (and the whole-body QP's distance
    # dampers) see its belief (objects where it last saw them, TaskContext.sync_collision),
    # not the world's truth.
    perceives = faults is not None and any(faults.spec.object_pose_sigma)
    checker = CollisionChecker(robot, scenario.world() if perceives else world)
    controller = build_controller(robot, arm_ref, base_ref, gripper, arm=scenario.control.arm,
                                  base=scenario.control.base, gains=scenario.control.gains,
                                  rate_hz=scenario.control.rate_hz,
                                  whole_body=scenario.control.whole_body, ee_ref=ee_ref,
                                  collision=checker)
    wheels = controller.wheel_loop if faults is not None else None
    conf = Configuration(robot, q0)  # the robot's FK at the latest measured state
    # The world's contacts see the true state: its own FK when the sensors are noisy.
    noisy = faults is not None and faults.noisy_sensors
    env_conf = Configuration(robot, q0) if noisy else conf
    sensors = faults if noisy else None
    env = SimulatedWorld(world, sim, env_conf, payload_listeners=[controller.arm],
                         faults=faults)
    ctx = TaskContext(robot=robot, scenario=scenario, env=env, grid=grid,
                      arm_joints=arm_joints, arm_ref=arm_ref, base_ref=base_ref,
                      gripper=gripper, rng=np.random.default_rng(scenario.sim.seed),
                      conf=conf, state=sim.state,
                      collision=checker, ee_ref=ee_ref,
                      rollout=(WholeBodyRollout(controller.arm)
                               if isinstance(controller.arm, WholeBodyController) else None))
    fsm = build_task(ctx)
    ctx.fsm = fsm
    log = RunLog(decimation=max(1, int(round(1.0 / (scenario.sim.log_rate_hz * sim_dt)))),
                 meta=_meta(robot, scenario, fsm, arm_joints))
    state_index = {name: k for k, name in enumerate(fsm.states)}
    state_index[FAILED] = -1
    control_every = max(1, int(round(1.0 / (scenario.control.rate_hz * sim_dt))))
    n_steps = int(round(scenario.sim.time_limit / sim_dt))
    error = None
    k = 0
    state = sim.state
    measured = state
    try:
        fsm.start(ctx, state.t)
        for k in range(n_steps):
            if sensors is not None:
                measured = sensors.measure(state)
            if k % control_every == 0:  # the control tick: FK once, then the task
                ctx.observe(measured)
                if noisy:
                    env_conf.update(state.q, state.v)
                env.follow_gripper()
                fsm.step(ctx, state.t)
                _monitor_grasp(ctx, fsm, env)
                if fsm.finished:
                    break
                env.update_contacts()
                if faults is not None and wheels is not None:  # slip, whichever law drives
                    wheels.delivery = faults.wheel_speed_scale()
            tau = controller.command(state.t, measured)
            if log.due():
                if k % control_every:
                    ctx.observe(measured)
                    if noisy:
                        env_conf.update(state.q, state.v)
                    env.follow_gripper()
                _record(log, ctx, fsm, state, sim.tau_applied, state_index,
                        base_cmd=getattr(controller, "base_twist", None))
            state = sim.step(tau)
            measured = state
            env.step(sim_dt)
            if viewer is not None and k % 33 == 0:
                viewer.update(state.t, state.q, world)
            if progress is not None and k % 1000 == 0:
                progress(state.t, _state_fraction(fsm, state_index), fsm.current)
        else:
            if not fsm.finished:
                fsm.failure_reason = (f"time limit of {scenario.sim.time_limit:g} s reached in "
                                      f"state {fsm.current!r}")
    except SimulationDiverged as exc:
        error = str(exc)
    except BaseException as exc:  # a bug or Ctrl-C: keep the log and a report, then re-raise
        if run_dir is not None:
            run_dir.mkdir(parents=True, exist_ok=True)
            crash = f"{type(exc).__name__}: {exc}"
            log.meta["error"] = crash
            log.save(run_dir / "log.npz")
            write_json(_report(scenario, ctx, fsm, log, False, crash,
                               time.perf_counter() - wall0, state.t), run_dir)
        raise
    ctx.observe(state)
    env.follow_gripper()
    _record(log, ctx, fsm, state, sim.tau_applied, state_index, force=True,
            base_cmd=getattr(controller, "base_twist", None))
    if isinstance(controller.arm, WholeBodyController):  # QP ticks solved with slack
        ctx.events = sorted(ctx.events + controller.arm.slack_events(), key=lambda e: e[0])
    success = fsm.succeeded and error is None
    reason = None if success else (error or fsm.failure_reason or "unknown")
    log.meta["success"] = success
    log.meta["failure_reason"] = reason
    report = _report(scenario, ctx, fsm, log, success, reason,
                     time.perf_counter() - wall0, state.t)
    result = RunResult(report=report, log=log, run_dir=run_dir, context=ctx)
    if run_dir is not None:
        write_outputs(result, run_dir)
        report.wall_time_s = time.perf_counter() - wall0
        write_reports(result, run_dir)
    return result


def _state_fraction(fsm: StateMachine, state_index: dict[str, int]) -> float:
    """Share of the task's states begun, for the progress bar."""
    current = fsm.current
    return (state_index.get(current, 0) if current is not None else 0) / len(fsm.states)


def _monitor_grasp(ctx: TaskContext, fsm: StateMachine, env: SimulatedWorld) -> None:
    """While holding, the grasp must keep holding: friction against the weight (the effort may
    be too small; the true mass under a mass fault), both pads on the object. A commanded
    opening is a release, not a loss."""
    gripper = ctx.gripper
    if ctx.held is None or gripper is None or fsm.finished or gripper.cmd.position > 0.0:
        return
    obj = env.true_object(ctx.held)
    check = grasp_check(obj, gripper.squeeze_force())
    clearance = ctx.env.pad_clearance(ctx.held)
    if check.holds and clearance is not None and clearance <= LEFT_PADS:
        return
    reason = (check.reason if not check.holds else
              f"object {obj.name!r} left the pads (the farther pad "
              f"{'misses it' if clearance is None else f'is {1e3 * clearance:.1f} mm off it'})")
    name = ctx.env.detach()
    ctx.note(ctx.state.t, f"lost {name!r}: {reason}")
    fsm.abort(ctx, ctx.state.t, reason)


def _meta(robot: Robot, scenario: Scenario, fsm, arm_joints) -> dict:
    return {"robot": robot.name, "scenario": str(scenario.path), "seed": scenario.sim.seed,
            "dt": scenario.sim.dt, "joint_names": list(robot.joint_names), "nq": robot.nq,
            "nv": robot.nv, "arm_joints": list(arm_joints), "states": list(fsm.states),
            "objects": scenario.movable_objects()}


def _record(log: RunLog, ctx: TaskContext, fsm: StateMachine, state, tau, state_index,
            force: bool = False, base_cmd: tuple[float, float] | None = None):
    if force and len(log) and log.t[-1] == state.t:
        return
    t = state.t
    q_ref, v_ref, a_ref = ctx.arm_ref.sample(t)
    x, y, yaw, v_b, w_b = ctx.base_ref.sample(t)
    base = ctx.robot.mobile_base()
    wheels = np.array([state.v[ctx.robot.joint_v(base.right_wheel).start],
                       state.v[ctx.robot.joint_v(base.left_wheel).start]])
    channels = {"q_ref": np.asarray(q_ref), "v_ref": np.asarray(v_ref),
                "a_ref": np.asarray(a_ref), "base_ref": np.array([x, y, yaw, v_b, w_b]),
                "wheel_speed": wheels, "held": np.array([0.0 if ctx.held is None else 1.0]),
                # the held object's index in meta["objects"] (the logged ones), -1: none
                "held_index": np.array([-1.0 if ctx.held is None
                                        else float(log.meta["objects"].index(ctx.held))]),
                "state_index": np.array([-1.0 if fsm.current is None
                                         else float(state_index.get(fsm.current, -1))]),
                "gripper_force": np.array([ctx.gripper.squeeze_force() if ctx.gripper else 0.0])}
    if base_cmd is not None:  # the base twist the controller commands (v, omega)
        channels["base_cmd"] = np.asarray(base_cmd, dtype=float)
    for name in log.meta["objects"]:
        T = ctx.world.objects[name].T_world_object
        channels[f"object/{name}"] = np.concatenate([T.translation,
                                                     pin.Quaternion(T.rotation).coeffs()])
    log.record(t, state.q, state.v, tau, **channels)


def _report(scenario: Scenario, ctx: TaskContext, fsm, log: RunLog, success: bool,
            reason: str | None, wall: float, t_end: float) -> RunReport:
    objects = {}
    for name in scenario.movable_objects():
        T = ctx.world.objects[name].T_world_object
        pose = np.concatenate([T.translation, pin.Quaternion(T.rotation).coeffs()])
        objects[name] = {"final_pose": [round(float(x), 6) for x in pose],
                         "in_zone": ctx.env.in_zone(name)}
    fsm_rows = [{"state": tr.state, "t_start": round(tr.t_start, 4),
                 "t_end": None if tr.t_end is None else round(tr.t_end, 4),
                 "outcome": tr.outcome} for tr in fsm.log]
    return RunReport(scenario=str(scenario.path), robot=ctx.robot.name, seed=scenario.sim.seed,
                     success=success, failure_reason=reason, fsm=fsm_rows,
                     metrics=task_metrics(ctx, log), objects=objects, wall_time_s=wall,
                     events=list(ctx.events), sim_time_s=t_end)


def write_outputs(result: RunResult, run_dir: Path) -> None:
    """Write log.npz, report.json (early: a crash in plotting keeps it), plots and
    playback.html (unless disabled) into ``run_dir``."""
    run_dir.mkdir(parents=True, exist_ok=True)
    ctx, report, log = result.context, result.report, result.log
    log.save(run_dir / "log.npz")
    if ctx.scenario.output.csv:
        log.to_csv(run_dir / "log.csv")
    write_json(report, run_dir)
    if ctx.scenario.output.plots:
        report.plots = write_plots(ctx, log, run_dir / "plots")
    if ctx.scenario.output.playback:
        from wbc.viz.playback import write_playback

        write_playback(log, ctx.robot, ctx.scenario.world(), run_dir / "playback.html",
                       grid=ctx.grid, inflated_grid=ctx.grid_inflated(),
                       base_paths=[tr.path_xy for tr in ctx.base_plans], targets=ctx.targets,
                       camera=ctx.scenario.output.camera,
                       clearance=_clearance_marks(report.metrics.get("min_clearance_m", {})))
        report.playback = "playback.html"


def _clearance_marks(minima: dict) -> dict[str, tuple]:
    """The closest approach of the robot (and the held object) to the world, for the
    playback: label -> its two closest points."""
    marks = {}
    for kind in ("world", "held"):
        c = minima.get(kind)
        if c is not None:
            label = (f"closest approach {1000 * c['distance_m']:.0f} mm: {c['pair'][0]} - "
                     f"{c['pair'][1]}, t = {c['t']:.2f} s")
            marks[label] = (c["p_a"], c["p_b"])
    return marks


def write_reports(result: RunResult, run_dir: Path) -> None:
    """Write report.json, report.md and report.html of the finished report into ``run_dir``."""
    from wbc.viz.report_html import write_report_html

    write_json(result.report, run_dir)
    write_markdown(result.report, run_dir)
    write_report_html(run_dir)
