"""The whole-body controller: one QP per control tick moves the base and the arm together.

Velocity level (``level: velocity``). Every tick (``rate_hz``, one QP per control tick) the
:class:`~wbc.wholebody.qp.VelocityQP` of

* a gripper pose task (:class:`~wbc.wholebody.tasks.FrameTask`) toward the task-space reference
  ``ee_reference.sample(t) -> (T_world_gripper, twist)`` when there is one;
* the base reference ``sample(t) -> (x, y, yaw, v, omega)``: with no gripper reference its
  path is followed by the Kanayama twist (:class:`~wbc.wholebody.tasks.BaseTwistTask`), with one
  a base pose task (:class:`~wbc.wholebody.tasks.BaseTask`, weights 0 by default) lets the base
  go where the gripper needs it;
* a posture task (:class:`~wbc.wholebody.tasks.PostureTask`) toward the joint reference
  ``sample(t) -> (q, v, a)``; with no gripper reference the base and posture tasks get the
  ``tracking_weight`` and the controller follows the joint and base plans, with one they are
  regularisers;
* joint-range centring (optional), and the limits: joint positions (velocity dampers), joint,
  base and wheel speeds, base accelerations, optionally the ZMP and (``collision_avoidance``)
  the distances of the arm's links and the held object to the world (velocity dampers on
  their closest pairs, :class:`~wbc.wholebody.limits.CollisionDistanceLimit`)

gives nu = (v, omega, joint rates) over the base and the reference's joints (the gripper's
fingers stay with the gripper controller). The base enters through its admissible directions S
only: nothing can ask it to slide sideways. nu then drives the low-level loops: the wheel
joint rates ``S_wheels nu`` go to the wheel velocity PI (every call), and the joint rates are
integrated into references ``q_ref(t_k+1) = q_ref(t_k) + nu dt`` (with ``v_ref = nu``,
``a_ref`` the change of nu over the period) that computed torque tracks (every call).

The QP sees the base where it is (measured) and the joints where they are commanded (the
integrated references), so the base's drift is corrected by the tasks while the joints' fast
tracking stays with computed torque.

Torque level (``level: torque``): the same tasks and limits in the inverse-dynamics QP of
:mod:`wbc.wholebody.dynamics_qp` at the measured state, one per tick; its torques go straight to
the actuators (wheels and joints), held until the next tick.
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin

from wbc.configuration import Configuration
from wbc.control.computed_torque import ComputedTorque
from wbc.control.wheel_velocity import WheelVelocityPI
from wbc.errors import InvalidInputError
from wbc.robot import Robot
from wbc.state import State
from wbc.wholebody._joints import JointReader, joint_columns
from wbc.wholebody.dynamics_qp import TorqueQP
from wbc.wholebody.limits import (
    BaseAccelerationLimit,
    CollisionDistanceLimit,
    JointPositionLimit,
    VelocityLimit,
    WheelSpeedLimit,
    ZMPLimit,
)
from wbc.wholebody.options import WholeBodyOptions
from wbc.wholebody.qp import VelocityQP
from wbc.wholebody.solver import QPProblem
from wbc.wholebody.tasks import BaseTask, BaseTwistTask, FrameTask, JointCenteringTask, PostureTask
from wbc.wholebody.tasks.task import Task
from wbc.wholebody.zmp import SupportPolygon, zmp_margin

__all__ = ["WholeBodyController"]


def _collision_limit(checker, o: WholeBodyOptions) -> CollisionDistanceLimit:
    """The distance dampers of the options: every link with a collision shape (the base's
    too: the QP moves it) and every object, whose row acts while it is held."""
    if checker is None:
        raise InvalidInputError("whole_body.collision_avoidance: the controller needs the "
                                "collision model of the robot in its world (collision=...)")
    model = checker.robot.model
    shaped = {model.frames[g.parentFrame].name for g in checker.robot.geometry[1].geometryObjects}
    links = tuple(f.name for f in model.frames if f.type == pin.FrameType.BODY and f.name in shaped)
    held = tuple(f"held {name}" for name in sorted(checker.world.objects))
    return CollisionDistanceLimit(checker, links + held, o.collision_gain, o.collision_safety,
                                  o.collision_influence, o.collision_recovery_speed)


class _IntegratedReference:
    """The joint references integrated from nu: ``sample(t) -> (q_k + v (t - t_k), v, a)``."""

    def __init__(self, joint_names: tuple[str, ...], q: np.ndarray):
        self.joint_names = joint_names
        self.t_k = 0.0
        self.q = np.array(q, dtype=float)
        self.v = np.zeros_like(self.q)
        self.a = np.zeros_like(self.q)

    def sample(self, t):
        s = float(t) - self.t_k
        return self.q + self.v * s, self.v, self.a


class WholeBodyController:
    """Base and arm from one QP per tick (module docstring); ``command(t, state) -> tau``.

    Args:
        robot: A robot with a differential-drive base.
        arm_ref: Joint reference of the controlled joints, ``sample(t) -> (q, v, a)``, with
            ``joint_names`` (e.g. a :class:`~wbc.references.JointReference`).
        base_ref: Base reference, ``sample(t) -> (x, y, yaw, v, omega)``.
        options: :class:`WholeBodyOptions` (or a mapping of its fields).
        ee_frame: The gripper frame of the pose task (default ``robot.end_effector``).
        gains: Overrides of the robot.yaml gains of the low-level loops
            (``computed_torque: {kp, kd, ki}``, ``wheel_velocity: {kp, ki}``).
        collision: The collision checker of the robot in its world (keep it synced: objects,
            grasp); required by ``collision_avoidance``.

    Raises:
        InvalidInputError: No mobile base, or ``collision_avoidance`` without a checker.

    Attributes:
        qp: The :class:`~wbc.wholebody.qp.VelocityQP` (its tasks, limits and events).
        nu: The last commanded nu.
        last_problem: The last tick's :class:`~wbc.wholebody.qp.QPProblem`.
        idx_v: The v indices this controller drives (wheels and the reference's joints).
        gains, collision: The constructor's (a rollout builds its twin from them).
        stability_margin: The zero-moment point's distance inside the support polygon at the
            last tick [m] (NaN without ``base.support_polygon``).
    """

    def __init__(self, robot: Robot, arm_ref, base_ref, options=None, *,
                 ee_frame: str | None = None, gains=None, collision=None):
        if robot.base is None:
            raise InvalidInputError(f"WholeBodyController: robot {robot.name!r} has no mobile "
                                    "base")
        if not isinstance(options, WholeBodyOptions):
            options = WholeBodyOptions.from_mapping(options)
        self.robot = robot
        self.options = o = options
        self.arm_ref, self.base_ref = arm_ref, base_ref
        self.ee_reference = None
        gains = dict(gains or {})
        self.gains, self.collision = gains, collision
        self.joints, cols = joint_columns(robot, tuple(arm_ref.joint_names))
        self.conf = Configuration(robot, robot.neutral())
        n_nu = self.conf.reduced.n
        self._cols_joints = cols
        self.ee_task = FrameTask(ee_frame or robot.end_effector, o.ee_position_weight,
                                 o.ee_orientation_weight, o.ee_gain)
        self.base_task = BaseTask(robot, o.base_position_weight, o.base_heading_weight,
                                  o.base_gain)
        self.base_path_task = BaseTwistTask(robot, gains.get("base"), o.tracking_weight)
        self.posture_task = PostureTask(robot, self.joints, o.tracking_weight, o.posture_gain)
        common: list[Task] = [self.posture_task]
        if o.centering_weight > 0:
            common.append(JointCenteringTask(robot, self.joints, o.centering_weight))
        limits = [JointPositionLimit(robot, self.joints, o.joint_limit_gain, o.joint_limit_margin),
                  VelocityLimit(robot, self.joints, o.velocity_scale),
                  WheelSpeedLimit(robot, o.velocity_scale), BaseAccelerationLimit(robot)]
        if o.zmp:
            limits.append(ZMPLimit(robot, o.zmp_margin))
        if o.collision_avoidance:
            limits.append(_collision_limit(collision, o))
        self._polygon = (SupportPolygon(robot.base.support_polygon)
                         if robot.base.support_polygon else None)
        self._zmp_data = robot.model.createData()
        self._tasks_tracking = [self.base_path_task, *common]
        self._tasks_ee = [self.ee_task, self.base_task, *common]
        columns = np.r_[[0, 1], cols]
        self.qp = VelocityQP(self._tasks_tracking, limits, n_nu, columns=columns,
                             on_infeasible=o.on_infeasible)
        self._ref = _IntegratedReference(self.joints, np.zeros(len(self.joints)))
        ct = dict(gains.get("computed_torque", {}))
        self.joint_loop = ComputedTorque(robot, self.joints, self._ref, kp=ct.get("kp"),
                                         kd=ct.get("kd"), ki=ct.get("ki"), rate_hz=math.inf)
        wg = {**(robot.gains.get("wheel_velocity") or {}), **gains.get("wheel_velocity", {})}
        self.wheel_loop = WheelVelocityPI(robot, wg.get("kp", 8.0), wg.get("ki", 20.0))
        self.idx_v = np.array(sorted({*self.joint_loop.idx_v.tolist(),
                                      *self.wheel_loop.idx_v.tolist()}), dtype=np.int64)
        self._S = S = self.conf.S
        self._S_wheels = S[self.wheel_loop.idx_v]
        self._joint_io = JointReader(robot, self.joints)
        self._dt = 1.0 / o.rate_hz
        self.torque_qp: TorqueQP | None = None
        if o.level == "torque":
            self.torque_qp = TorqueQP(robot, self._tasks_tracking, limits, columns, self.idx_v,
                                      kp=o.kp, on_infeasible=o.on_infeasible)
        self.reset()

    # ----------------------------------------------------------------- references
    def set_ee_reference(self, reference) -> None:
        """Track ``reference.sample(t) -> (T_world_gripper, twist (6,))`` with the gripper
        (twist in world axes at the gripper, linear first); a sample of None (a cleared
        :class:`~wbc.references.FrameReference`), or no reference, returns to joint tracking."""
        if reference is not None and not hasattr(reference, "sample"):
            raise InvalidInputError(f"WholeBodyController: reference {reference!r} has no "
                                    "sample(t)")
        self.ee_reference = reference

    def _use_gripper_task(self, on: bool) -> None:
        o = self.options
        tasks = self._tasks_ee if on else self._tasks_tracking
        self.qp.tasks = tasks
        if self.torque_qp is not None:
            self.torque_qp.tasks = tasks
        self.posture_task.weight = o.posture_weight if on else o.tracking_weight

    def reset(self) -> None:
        """Forget the integrated references and the loops' state (the next tick starts over)."""
        self._tick: int | None = None
        self._t_k: float | None = None
        self.nu = np.zeros(self.conf.reduced.n)
        self._w_ref = (0.0, 0.0)
        self._started = False
        self.last_problem: QPProblem | None = None
        self._tau = np.zeros(self.robot.nv)
        self.nu_dot = np.zeros(self.conf.reduced.n)
        self._margin = math.nan
        self._margin_due = False
        self.joint_loop.reset()
        self.wheel_loop.reset()

    def continue_from(self, other: WholeBodyController) -> None:
        """Take up ``other``'s motion where it is: its integrated joint references, last nu and
        last tick's time, so that this controller's next :meth:`update` is the tick ``other``
        would run (a rollout of its QP, :mod:`wbc.wholebody.rollout`)."""
        self.reset()
        ref, theirs = self._ref, other._ref
        ref.q, ref.v, ref.a, ref.t_k = (theirs.q.copy(), theirs.v.copy(), theirs.a.copy(),
                                        theirs.t_k)
        self.nu = other.nu.copy()
        self._t_k, self._started = other._t_k, other._started

    # ----------------------------------------------------------------- payload
    def set_payload(self, frame: str, inertia: pin.Inertia, T_frame_payload: pin.SE3) -> None:
        """Tell the dynamics models (joint loop, torque QP) of a held object."""
        self.joint_loop.set_payload(frame, inertia, T_frame_payload)
        if self.torque_qp is not None:
            self.torque_qp.set_payload(frame, inertia, T_frame_payload)

    def clear_payload(self) -> None:
        """The dynamics models hold nothing."""
        self.joint_loop.clear_payload()
        if self.torque_qp is not None:
            self.torque_qp.clear_payload()

    def slack_events(self) -> list[tuple[float, str]]:
        """The ticks whose QP was infeasible and solved with slack (``on_infeasible: slack``,
        :class:`~wbc.wholebody.solver.QPEvent`), as report events ``(t [s], text)``:
        consecutive ticks (within 1.5 periods) with the same rows in conflict are one event
        naming the rows, the span, the tick count and the largest violation."""
        qp = self.torque_qp if self.torque_qp is not None else self.qp
        out: list[tuple[float, str]] = []
        run: list = []

        def flush() -> None:
            if run:
                worst = max(e.max_violation for e in run)
                span = (f"at t = {run[0].t:.3f} s" if len(run) == 1 else
                        f"from t = {run[0].t:.3f} s to {run[-1].t:.3f} s ({len(run)} ticks)")
                out.append((round(run[0].t, 4),
                            f"whole-body QP infeasible {span}: solved with slack on "
                            f"{', '.join(run[0].rows) or 'no named row'} (largest violation "
                            f"{worst:.3g})"))

        for e in qp.events:
            if run and (e.rows != run[-1].rows or e.t - run[-1].t > 1.5 * self._dt):
                flush()
                run = []
            run.append(e)
        flush()
        return out

    @property
    def base_twist(self) -> tuple[float, float]:
        """The base twist (v [m/s], omega [rad/s]) of the last QP answer (nu's first two)."""
        return float(self.nu[0]), float(self.nu[1])

    # ----------------------------------------------------------------- control
    def command(self, t: float, state: State) -> np.ndarray:
        """Efforts (nv,) [N m | N] on the wheels and the controlled joints."""
        tick = math.floor(t * self.options.rate_hz + 1e-9)
        if self.torque_qp is not None:
            if tick != self._tick:
                self._tick = tick
                self.update_torque(t, state)
            return self._tau.copy()
        if tick != self._tick:
            self._tick = tick
            self.update(t, state)
        tau = self.joint_loop.command(t, state)
        tau += self.wheel_loop.command(t, state.v, self._w_ref)
        return tau

    def update(self, t: float, state: State) -> np.ndarray:
        """One control tick: build and solve the QP, integrate the references; returns nu."""
        ref = self._ref
        t_k = self._t_k
        q = np.array(state.q, dtype=float)
        if not self._started or t_k is None:
            ref.q = self._joint_io.positions(q)
            self._started = True
            dt = self._dt
        else:
            dt = t - t_k
            ref.q = ref.q + ref.v * dt
        self._t_k = t
        self._joint_io.write(q, ref.q)  # the base where it is, the joints as commanded
        self.conf.update(q, self._S @ self.nu)
        self._set_targets(t)
        problem = self.qp.build(self.conf, self._dt)
        nu = self.qp.solve(problem, t)
        self.last_problem = problem
        v_new = nu[self._cols_joints]
        ref.a = (v_new - ref.v) / dt if dt > 0 else np.zeros_like(v_new)
        ref.v = v_new
        ref.t_k = t
        self.nu_dot = (nu - self.nu) / self._dt
        self.nu = nu
        w = self._S_wheels @ nu
        self._w_ref = (float(w[0]), float(w[1]))
        self._margin_due = True
        return nu

    @property
    def stability_margin(self) -> float:
        """The zero-moment point's distance inside the support polygon at the last tick's state
        and nu_dot [m] (NaN without ``base.support_polygon`` or before a tick); computed when
        asked, once per tick."""
        if self._margin_due:
            self._margin_due = False
            if self._polygon is not None:
                self._margin = zmp_margin(self.conf, self._polygon, self.nu_dot, self._zmp_data)
        return self._margin

    def update_torque(self, t: float, state: State) -> np.ndarray:
        """One torque-level tick: the inverse-dynamics QP at the measured state; returns tau."""
        tqp = self.torque_qp
        assert tqp is not None
        self.conf.update(state.q, state.v)
        problem = tqp.build(self.conf, t, self._dt, self._set_targets)  # it sets the targets
        self.nu_dot, tau = tqp.solve(problem, t)
        self.last_problem = problem
        self.nu = np.array(self.conf.nu)
        self._tau = tau
        self._margin_due = True
        return tau

    def _set_targets(self, t: float) -> None:
        base = self.base_ref.sample(t)
        x, y, yaw, v, omega = base[:5]
        if self.base_task.active:  # weighted 0 (the default) it is not evaluated
            self.base_task.set_target_from_twist((x, y, yaw), v, omega)
        self.base_path_task.set_reference(base)
        q_r, v_r, _ = self.arm_ref.sample(t)
        self.posture_task.set_target(q_r, v_r)
        sample = None if self.ee_reference is None else self.ee_reference.sample(t)
        self._use_gripper_task(sample is not None)
        if sample is not None:
            self.ee_task.set_target(*sample)
