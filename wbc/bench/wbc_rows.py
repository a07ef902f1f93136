"""wbc's own rows of ``wbc bench wbc``: the WholeBodyController on the drive-and-reach path.

The adapter is :func:`run_wbc` ``(robot, path, q0, level, closed_loop) -> TrackedRun``, built on
the controller's API (:mod:`wbc.wholebody.controller`): ``WholeBodyController(robot, arm_ref,
base_ref, options)``, ``set_ee_reference(path)`` (the path's ``sample(t) -> (T_world_gripper,
twist)``), ``update(t, state) -> nu`` (one velocity-level tick: the QP built and solved),
``update_torque(t, state) -> tau`` (one torque-level tick, ``level: torque``) and
``command(t, state) -> tau`` (the ticks at their rate, the low-level loops on top).

* Kinematic (``closed_loop=False``): every tick t_k (timed), velocity level
  ``nu = controller.update(t_k, State(t_k, q, v))``, torque level
  ``controller.update_torque(...)`` then ``nu = nu(q, v) + dt nu_dot``; then q <- q (+) S nu dt
  (:func:`wbc.kinematics.integrate`: the planar base along its exact arc, to rounding also
  for the tiny turns where Pinocchio's planar integrate slides it) and v = S nu.
* Closed loop (``closed_loop=True``): the simulator (:class:`wbc.sim.simulator.Simulator`) at
  1 kHz, ``tau = controller.command(t, state)`` every step; the velocity level's QP at the path's
  rate (200 Hz), the torque level's every step (1 kHz); the time of each ``update`` /
  ``update_torque`` call (the QP tick) is recorded, the poses at the path's ticks.

Both also time the controller's ``qp.solve`` call alone (``qp_solve_median_ms`` in the notes).

The arm reference holds the start posture (a regulariser under the gripper task); the base
reference holds the start pose (weights 0 under a gripper reference by default).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from wbc.bench.drive_and_reach import GRIPPER_FRAME, RATE_HZ
from wbc.bench.tracking import TrackedRun
from wbc.configuration import Configuration
from wbc.kinematics import integrate
from wbc.planning.cartesian import GripperPath
from wbc.references import BaseReference, JointReference
from wbc.robot import Robot
from wbc.state import State

__all__ = ["SIM_DT", "controller_class", "run_wbc"]

SIM_DT = 1e-3  # [s] simulator step of the closed-loop rows


def controller_class(level: str):
    """The controller class of ``level`` ("velocity" | "torque"), or None while it is not
    on this branch (the torque level is WholeBodyController with ``level: torque``, on the
    inverse-dynamics QP of ``wbc.wholebody.dynamics_qp``)."""
    try:
        from wbc.wholebody.controller import WholeBodyController
        if level == "torque":
            import wbc.wholebody.dynamics_qp  # noqa: F401
    except ImportError:
        return None
    return WholeBodyController


def _controller(robot: Robot, path: GripperPath, q0: np.ndarray, level: str, rate_hz: float):
    cls = controller_class(level)
    conf = Configuration(robot, q0)
    joints = robot.tracked_joints
    arm_ref = JointReference(joints, conf.joint_positions(joints))
    base_ref = BaseReference(conf.base_pose())
    ctrl = cls(robot, arm_ref, base_ref, {"level": level, "rate_hz": rate_hz},
               ee_frame=GRIPPER_FRAME)
    ctrl.set_ee_reference(path)
    return ctrl


class _Recorder:
    def __init__(self, n: int):
        self.conf_p = np.empty((n, 3)), np.empty((n, 3, 3)), np.empty((n, 3)), np.empty((n, 3, 3))

    def record(self, i: int, conf: Configuration) -> None:
        pg, Rg, pb, Rb = self.conf_p
        T = conf.frame_placement(GRIPPER_FRAME)
        pg[i], Rg[i] = T.translation, T.rotation
        T = conf.frame_placement("base_link")
        pb[i], Rb[i] = T.translation, T.rotation


def run_wbc(robot: Robot, path: GripperPath, q0: np.ndarray, level: str = "velocity",
            closed_loop: bool = False) -> TrackedRun:
    """Track ``path`` from ``q0`` with wbc's controller (module docstring).

    Raises:
        ImportError: The controller of ``level`` is not on this branch.
    """
    if controller_class(level) is None:
        raise ImportError(f"no {level}-level whole-body controller in wbc.wholebody")
    # Closed loop, the torque level's QP runs every simulator step (its torques held no longer).
    rate_hz = 1.0 / SIM_DT if closed_loop and level == "torque" else RATE_HZ
    ctrl = _controller(robot, path, q0, level, rate_hz)
    t = path.times(RATE_HZ)
    n, dt = t.size - 1, 1.0 / RATE_HZ
    rec = _Recorder(n + 1)
    conf = Configuration(robot, q0)
    rec.record(0, conf)
    tick, solve = [], []
    qp = ctrl.torque_qp if level == "torque" else ctrl.qp
    qp_solve = qp.solve

    def timed_solve(*args, **kwargs):
        t0 = time.perf_counter()
        out = qp_solve(*args, **kwargs)
        solve.append(time.perf_counter() - t0)
        return out

    qp.solve = timed_solve  # the QP solver's call alone, for the table's QP column
    if not closed_loop:
        q, v = np.array(q0, dtype=float), np.zeros(robot.nv)
        for k in range(n):
            state = State(t[k], q, v)
            t0 = time.perf_counter()
            if level == "velocity":
                nu = ctrl.update(t[k], state)
            else:
                ctrl.update_torque(t[k], state)
                nu = ctrl.conf.nu + dt * ctrl.nu_dot
            tick.append(time.perf_counter() - t0)
            v = conf.S @ nu
            q = integrate(robot, q, v, dt)
            conf.update(q, v)
            rec.record(k + 1, conf)
    else:
        from wbc.sim.simulator import SimOptions, Simulator

        name = "update_torque" if level == "torque" else "update"  # the controller's tick
        update = getattr(ctrl, name)

        def timed_update(tk, state):
            t0 = time.perf_counter()
            out = update(tk, state)
            tick.append(time.perf_counter() - t0)
            return out

        setattr(ctrl, name, timed_update)
        sim = Simulator(robot, q0, options=SimOptions(dt=SIM_DT))
        steps = int(round(dt / SIM_DT))
        state = sim.state
        base = np.empty((n * steps + 1, 3))  # (x, y, yaw) at every simulator step
        base[0] = robot.base_pose(state.q)
        for k in range(n):
            for i in range(steps):
                state = sim.step(ctrl.command(state.t, state))
                base[k * steps + i + 1] = robot.base_pose(state.q)
            conf.update(state.q)
            rec.record(k + 1, conf)
        c, s = np.cos(base[:, 2]), np.sin(base[:, 2])
        R = np.zeros((len(base), 3, 3))
        R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
        base_steps = (np.c_[base[:, :2], np.zeros(len(base))], R, SIM_DT)
    notes = {"level": level, "closed_loop": closed_loop,
             "qp_solve_median_ms": float(np.median(solve) * 1e3),
             "qp_solve_p95_ms": float(np.percentile(solve, 95) * 1e3)}
    if not closed_loop:
        return TrackedRun.from_arrays(np.array(tick), *rec.conf_p, notes)
    notes["sim_dt_s"] = SIM_DT
    run = TrackedRun.from_arrays(np.array(tick), *rec.conf_p, notes)
    return dataclasses.replace(run, base_steps=base_steps)
