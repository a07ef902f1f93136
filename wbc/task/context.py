"""What the task's states share: a context built once with typed dependencies.

The states of :mod:`wbc.task.pick_place` read the robot's state through a
:class:`~wbc.configuration.Configuration` (forward kinematics once per observed state), plan
with the planners and IK, hand plans to the controllers through the switchable references of
:mod:`wbc.references`, and act on the world through a :class:`WorldInterface`: the simulator's
objects (:class:`wbc.sim.world_sim.SimulatedWorld`) or a real robot's perception and gripper.
Nothing here imports the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
import pinocchio as pin

from wbc.angles import unwrap_near, wrap_angle
from wbc.collision import KINDS, CollisionChecker
from wbc.configuration import Configuration
from wbc.control.gripper import GripperController
from wbc.errors import InvalidInputError
from wbc.ik import solve as ik_solve
from wbc.planning.cartesian import GripperPath
from wbc.planning.grid import OccupancyGrid
from wbc.planning.path_tracking import PathTrackingError, joint_trajectory_along
from wbc.planning.placement import Placement
from wbc.planning.quintic import JointTrajectory
from wbc.references import BaseReference, FrameReference, JointReference
from wbc.robot import ManipulationSpec, Robot
from wbc.scenario import Scenario
from wbc.state import State
from wbc.task import motion_check
from wbc.task.fsm import StateMachine
from wbc.wholebody.rollout import WholeBodyRollout
from wbc.world import World

__all__ = ["StaticWorld", "TaskContext", "WorldInterface"]

STRAIGHT_MIN_DURATION = 0.5  # [s] of the shortest straight gripper motion
JOINT_SCALE = 0.8  # slow-down of free joint motions
IK_ITERATIONS = 4000  # per IK call (about 20 ms); the answer does not depend on wall time
IK_TIMEOUT = 10.0  # [s] a safety net only
REST_WITHIN = 0.03  # [m] a seen object this close above or below a surface rests on it
DRIVE_SAMPLE_S = 0.05  # [s] between the configurations of a drive handed to the 1 cm / 1 deg check
ROLLOUT_TOLERANCE = (0.01, 0.05)  # [m], [rad] of the gripper off its path in the QP's rollout
DAMPER_BAND = 0.005  # [m] beyond a distance damper's safety distance: a link there is held by it


class WorldInterface(Protocol):
    """How the task acts on the world's objects.

    Attributes:
        world: The world's geometry and the objects' current poses.
        held: Name of the object in the gripper, or None.
        settling: True while a released object is still moving.
    """

    world: World

    @property
    def held(self) -> str | None:
        """Name of the object in the gripper, or None."""

    @property
    def settling(self) -> bool:
        """True while a released object is still moving."""

    def attach(self, name: str) -> None:
        """The grasp closed on ``name``: it now moves with the gripper."""

    def detach(self) -> str | None:
        """The gripper let go; returns the released object's name."""

    def in_contact(self, name: str) -> bool:
        """Do both pads touch ``name``?"""

    def in_zone(self, name: str) -> str | None:
        """The drop zone ``name`` rests in (released, at rest, inside the walls), or None."""

    def pad_clearance(self, name: str) -> float | None:
        """How far the farther pad is from ``name``'s surface [m] (<= 0: both touch), or None
        when the pads do not face it."""

    def contact_problem(self, name: str) -> str:
        """Why the pads do not both rest on ``name``, for the user."""

    def perceive(self, name: str) -> pin.SE3:
        """A fresh look at ``name``: ``T_world_object`` as seen (with perception error)."""

    def touching(self, name: str) -> bool:
        """True when the gripper feels ``name`` (its palm or fingers touch it)."""


class StaticWorld:
    """A :class:`WorldInterface` where nothing moves: for planning a task without running it
    (``wbc plan``). Grasping is refused."""

    def __init__(self, world: World):
        self.world = world

    @property
    def held(self) -> str | None:
        """Nothing is ever held."""
        return None

    @property
    def settling(self) -> bool:
        """Nothing ever moves."""
        return False

    def attach(self, name: str) -> None:
        """Refused: a static world cannot be acted on."""
        raise ValueError(f"a static world cannot grasp {name!r}")

    def detach(self) -> str | None:
        """Nothing to release."""
        return None

    def in_contact(self, name: str) -> bool:
        """No contact in a static world."""
        return False

    def in_zone(self, name: str) -> str | None:
        """Nothing moves: the zone that holds the object where it stands."""
        return self.world.zone_of(name)

    def pad_clearance(self, name: str) -> float | None:
        """The pads face nothing in a static world."""
        return None

    def contact_problem(self, name: str) -> str:
        """A static world has no contact."""
        return "a static world has no contact"

    def perceive(self, name: str) -> pin.SE3:
        """The object's pose, exactly."""
        return self.world.objects[name].T_world_object

    def touching(self, name: str) -> bool:
        """Nothing is ever touched in a static world."""
        return False


@dataclass
class TaskContext:
    """Everything the states share: the robot, the world, the plans and the references.

    Args:
        robot: The robot.
        scenario: The validated scenario (planner options, control options, task steps).
        env: The world the task acts on (:class:`WorldInterface`).
        grid: The world's occupancy grid (not inflated).
        arm_joints: Joints the joint controller tracks (``robot.tracked_joints``).
        arm_ref, base_ref: The switchable references the controllers follow.
        gripper: The gripper's command interface (None for a robot without one).
        rng: The task's random generator (seeded from the scenario).
        conf: The robot's configuration, kept at the observed state by :meth:`observe` (the
            runner shares it with the simulated world: forward kinematics once per state).
        state: The latest observed state.
        collision: The collision checker every IK answer and every arm motion is checked with
            (None: no checks, e.g. a robot without collision shapes).
        ee_ref: The gripper's task-space reference the whole-body controller follows (None
            without one).
        rollout: Predicts the whole-body controller's motion (its QP rolled out), to check a
            gripper path before it is handed over (None: no whole-body controller).

    Attributes:
        fsm: The machine (for ``fail``), set once built.
        base_plans: Every planned base trajectory (for plots and playback).
        targets: Gripper target frames (name -> T_world_target), for playback.
        events: Notable moments (t, text), for the report.
        gripper_errors: (t [s], position error [m], rotation error [rad]) of the gripper
            against its task-space reference at every control tick that had one.
        perceived: Object name -> ``T_world_object`` as last seen (:meth:`perceive`).
        look_again: Objects to look at again before the next approach (after a missed grasp).
    """

    robot: Robot
    scenario: Scenario
    env: WorldInterface
    grid: OccupancyGrid
    arm_joints: tuple[str, ...]
    arm_ref: JointReference
    base_ref: BaseReference
    gripper: GripperController | None
    rng: np.random.Generator
    conf: Configuration
    state: State
    collision: CollisionChecker | None = None
    ee_ref: FrameReference | None = None
    rollout: WholeBodyRollout | None = None
    fsm: StateMachine | None = None
    base_plans: list = field(default_factory=list)
    astar_results: list = field(default_factory=list)
    targets: dict = field(default_factory=dict)
    events: list = field(default_factory=list)
    gripper_errors: list = field(default_factory=list)
    perceived: dict = field(default_factory=dict)
    look_again: set = field(default_factory=set)
    inflation_extra: float = 0.0
    placement_shift: float = 0.0  # [m] of a pick's base along the shelf's face (replacements)
    placement_tries: int = 0
    approach_yaw: float = 0.0  # [rad] a pick's approach turned from the shelf's normal
    placement: Placement | None = None  # the step's base placement (base_placement: auto)
    _grid_inflated: OccupancyGrid | None = None
    _inflated_for: float | None = None

    def observe(self, state: State) -> None:
        """The robot's new state (the runner calls this at every control tick)."""
        self.state = state
        self.conf.update(state.q, state.v)

    @property
    def world(self) -> World:
        """The world's geometry and object poses."""
        return self.env.world

    @property
    def held(self) -> str | None:
        """Name of the object in the gripper, or None."""
        return self.env.held

    def perceive(self, name: str) -> pin.SE3:
        """Look at object ``name`` again; returns (and keeps) the pose believed: the pose seen,
        set onto the surface under it when one is within ``REST_WITHIN`` of its seen bottom
        (:meth:`World.rested`: the map knows the boards' heights better than a look does)."""
        seen = self.env.perceive(name)
        self.perceived[name] = self.world.rested(name, seen, REST_WITHIN)
        return self.perceived[name]

    def object_pose(self, name: str) -> pin.SE3:
        """``T_world_object`` of ``name`` as the task believes it: the last look (a first look
        if none yet). Targets are planned from this, never from the world's truth."""
        if name not in self.perceived:
            return self.perceive(name)
        return self.perceived[name]

    @property
    def manipulation(self) -> ManipulationSpec:
        """The robot's pick-and-place geometry (robot.yaml ``manipulation``)."""
        if self.robot.manipulation is None:
            raise ValueError(f"robot {self.robot.name!r} has no 'manipulation' section in its "
                             "robot.yaml: it cannot pick or place")
        return self.robot.manipulation

    def require_gripper(self) -> GripperController:
        """The gripper, for the states that grasp and release.

        Raises:
            InvalidInputError: The robot has no gripper (``gripper`` is None).
        """
        if self.gripper is None:
            raise InvalidInputError(f"robot {self.robot.name!r} has no gripper: it cannot grasp "
                                    "or release")
        return self.gripper

    @property
    def torso_joint(self) -> str | None:
        """The torso's lift joint (the ``torso`` group's only joint), or None."""
        torso = self.robot.groups.get("torso")
        return torso.joints[0] if torso is not None else None

    # -------------------------------------------------------------- shared helpers
    def fail(self, reason: str) -> str:
        """Fail the task with ``reason``; returns the event that leads to FAILED."""
        if self.fsm is None:
            raise RuntimeError("TaskContext.fail: no state machine yet (set ctx.fsm to the "
                               "machine build_task returns)")
        return self.fsm.fail(reason)

    def note(self, t: float, text: str) -> None:
        """Record a notable moment for the report."""
        self.events.append((round(float(t), 4), text))

    @property
    def inflation(self) -> float:
        """Inflation radius [m]: the footprint radius + the planner margin + replan extras."""
        return (self.robot.mobile_base().footprint_radius + self.scenario.planner.inflation
                + self.inflation_extra)

    def grid_inflated(self) -> OccupancyGrid:
        """The occupancy grid inflated by :attr:`inflation` (cached)."""
        if self._grid_inflated is None or self._inflated_for != self.inflation:
            self._grid_inflated = self.grid.inflate(self.inflation)
            self._inflated_for = self.inflation
        return self._grid_inflated

    def base_pose(self) -> np.ndarray:
        """(x, y, yaw) of the base at the observed state."""
        return self.robot.base_pose(self.state.q)

    def T_world(self, frame: str) -> pin.SE3:
        """``T_world_frame`` at the observed state."""
        return self.conf.frame_placement(frame)

    def arm_positions(self, q: np.ndarray | None = None) -> np.ndarray:
        """Positions of :attr:`arm_joints` at q (default: the observed state)."""
        q = self.state.q if q is None else q
        return np.array([self.robot.get_joint(q, j) for j in self.arm_joints])

    def arm_limits(self, scale: float) -> tuple[np.ndarray, np.ndarray]:
        """Velocity and acceleration limits of the arm joints [rad/s, rad/s^2 | m/s, m/s^2]."""
        v = np.array([self.robot.velocity_limit[self.robot.joint_v(j).start]
                      for j in self.arm_joints])
        return scale * v, scale * 2.0 * v  # reach full speed in about half a second

    def move_joints(self, t: float, goal: dict[str, float], scale: float = JOINT_SCALE,
                    label: str = "goal") -> str | None:
        """Quintic from the reference's end to the goal (joints by name; others stay), checked
        for collisions; a colliding direct motion is planned around (RRT-Connect). Returns
        None, or why no collision-free motion was found (naming the blocking pair)."""
        q0 = self.arm_ref.q_final
        q1 = q0.copy()
        for k, j in enumerate(self.arm_joints):
            if j in goal:
                q1[k] = unwrap_near(goal[j], q0[k]) if self.robot.is_continuous(j) else goal[j]
        v_max, a_max = self.arm_limits(scale)
        traj = JointTrajectory.quintic(self.arm_joints, q0, q1, v_max, a_max, t0=t)
        if self.collision is not None:
            self.sync_collision()
            driving = self.base_ref.moving and t < self.base_ref.t_end
            base_ref = self.base_ref
            hit = motion_check.first_collision(
                self.collision, self.q_plan, self.robot, traj,
                base_at=(lambda tk: base_ref.sample(tk)[:3]) if driving else None)
            if hit is not None and driving:  # no planning around a moving base
                return (f"no collision-free motion to the {label} while the base drives: "
                        f"{hit[1].pair[1]} blocks the {hit[1].pair[0]} at t = {hit[0]:.2f} s")
            if hit is not None:
                lo, hi = self.arm_bounds(q0, q1)
                planned, why = motion_check.plan_around(
                    self.collision, self.q_plan, self.robot, self.arm_joints, q0, q1, lo, hi,
                    v_max, a_max, t, seed=int(self.rng.integers(2**31)))
                if planned is None:
                    return (f"no collision-free path to the {label}: {hit[1].pair[1]} blocks "
                            f"the {hit[1].pair[0]} ({hit[1].distance * 1000:.0f} mm at "
                            f"t = {hit[0]:.2f} s on the direct motion; {why})")
                self.note(t, f"direct motion to the {label} collides ({hit[1].describe()}): "
                             f"{why}")
                traj = planned
        self.arm_ref.set(traj)
        return None

    def straight_motion(self, t: float, T_world_target: pin.SE3, speed: float,
                        label: str = "goal", settle: float = 0.0,
                        kinds: tuple[str, ...] = KINDS) -> GripperPath | str:
        """The gripper in a straight line to ``T_world_target`` (at its orientation), quintic
        time scaling with peak speed ``speed`` [m/s] (:meth:`GripperPath.line`), from t [s].

        With the whole-body controller (:attr:`task_space`) the path is handed to it through
        :attr:`ee_ref`, from the gripper's measured pose, once the rollout of its QP to
        ``settle`` [s] past the path's end follows it collision free
        (:meth:`check_whole_body`); otherwise the arm chain follows it by differential IK
        (:func:`wbc.planning.path_tracking.joint_trajectory_along`: a C2 joint trajectory from
        the joint reference's end, the base and torso held), checked for collisions with the
        base where its reference ends. Either way the speed is lowered if the arm's (or torso
        and arm's) differential IK would exceed the joints' speed limits. A straight motion
        is not re-planned: it fails, naming the blocking pair. ``kinds``:
        which pairs are checked (:data:`wbc.collision.KINDS`, all by default).

        Returns:
            The path, or why there is no straight motion.
        """
        robot, ee = self.robot, self.robot.end_effector
        q_full = self.q_start()
        q_tracked = None if self.task_space else self.arm_ref.q_final
        T_a = Configuration(robot, q_full).frame_placement(ee)
        v_max, _ = self.arm_limits(1.0)
        chain = tuple(robot.groups["arm"].joints)
        # Under whole-body control the path's speed is chosen with the arm alone, else torso
        # and arm (the QP moves the torso too); the motion is checked by the QP's rollout.
        chains = [chain]
        if self.task_space and self.torso_joint is not None:
            chains.append((self.torso_joint, *chain))
        traj = None
        for _ in range(3):  # slow down until the joints keep within their speed limits
            path = GripperPath.line(T_a, T_world_target, speed, t0=t,
                                    min_duration=STRAIGHT_MIN_DURATION)
            problem = None
            for moving in chains:
                try:
                    traj = joint_trajectory_along(robot, q_full, self.arm_joints, moving, ee,
                                                  path, q_tracked=q_tracked)
                    break
                except PathTrackingError as exc:
                    problem = exc
            else:
                if not self.task_space:
                    return f"no straight motion to the {label} pose: {problem}"
                break  # the QP also has the base: its rollout tells whether it follows
            ratio = float(np.max(traj.peaks()[0] / v_max))
            if ratio <= 1.0:
                break
            speed /= 1.05 * ratio
        else:
            return (f"no straight motion to the {label} pose within the joints' speed limits "
                    f"(near a singularity?)")
        if self.task_space:
            why = self.check_whole_body(t, path.t_end + settle,
                                        f"straight motion to the {label} pose", path, kinds)
            if why is not None:
                return why
            assert self.ee_ref is not None
            self.ee_ref.set(path)
            return path
        assert traj is not None
        if self.collision is not None:
            self.sync_collision()
            hit = motion_check.first_collision(self.collision, self.q_plan, robot, traj,
                                               kinds=kinds)
            if hit is not None:
                return (f"no collision-free straight motion to the {label} pose: "
                        f"{hit[1].pair[1]} blocks the {hit[1].pair[0]} "
                        f"({-hit[1].distance * 1000:.0f} mm deep at t = {hit[0]:.2f} s)")
        self.arm_ref.set(traj)
        return path

    def drive_collision(self, traj, t: float):
        """The first (time [s], closest pair) at which the robot collides while the base
        follows ``traj`` (a base trajectory) from t [s] to its end, the arm on its reference
        (held where that ends), or None; checked at <= 1 cm / 1 deg
        (:func:`motion_check.first_collision_along`, the held object attached). None without a
        collision checker."""
        if self.collision is None:
            return None
        self.sync_collision()
        times = np.append(np.arange(t, traj.t_end, DRIVE_SAMPLE_S), max(traj.t_end, t))
        x, y, yaw = (np.atleast_1d(a) for a in traj.sample(times)[:3])
        q_arm = np.atleast_2d(self.arm_ref.sample(times)[0])
        q = np.array([self.robot.with_base_pose(self.q_plan(qa), xk, yk, yawk)
                      for qa, xk, yk, yawk in zip(q_arm, x, y, yaw, strict=True)])
        return motion_check.first_collision_along(self.collision, self.robot, times, q)

    def check_whole_body(self, t: float, t_end: float, what: str, path=None,
                         kinds: tuple[str, ...] = KINDS) -> str | None:
        """Check a motion of the whole-body controller before it is handed over: the rollout of
        its QP (:class:`~wbc.wholebody.rollout.WholeBodyRollout`: the same tasks, limits and
        weights, the base on its reference) from t to t_end [s], the gripper on ``path`` (a
        gripper path; None: the joint and base references), must keep the gripper within
        ``ROLLOUT_TOLERANCE`` of the path and be collision free at <= 1 cm / 1 deg
        (:func:`motion_check.first_collision_along`, the held object attached). Returns None,
        or why not (``"<part> blocks the <link>"`` when the world is in the way: a collision,
        or, the gripper off its path, a link or the held object within ``DAMPER_BAND`` of its
        damper's safety distance from a part; else the limits' rows that bind). Nothing to
        check without a rollout or a collision checker."""
        if self.rollout is None or self.collision is None:
            return None
        self.sync_collision()
        pred = self.rollout.predict(self.state.q, t, t_end, path)
        if pred.infeasible is not None:
            return f"no {what}: the whole-body QP's rollout stops: {pred.infeasible}"
        hit = motion_check.first_collision_along(self.collision, self.robot, pred.t, pred.q,
                                                 kinds=kinds)
        if hit is not None:
            return (f"no collision-free {what}: {hit[1].pair[1]} blocks the {hit[1].pair[0]} "
                    f"({-hit[1].distance * 1000:.0f} mm deep at t = {hit[0]:.2f} s in the "
                    "whole-body QP's rollout)")
        k = int(np.argmax(np.maximum(pred.position_error / ROLLOUT_TOLERANCE[0],
                                     pred.rotation_error / ROLLOUT_TOLERANCE[1])))
        e_pos, e_rot = float(pred.position_error[k]), float(pred.rotation_error[k])
        if e_pos <= ROLLOUT_TOLERANCE[0] and e_rot <= ROLLOUT_TOLERANCE[1]:
            follows = "" if path is None else (
                f" follows it within {pred.position_error.max() * 1000:.1f} mm / "
                f"{pred.rotation_error.max():.3f} rad,")
            self.note(t, f"{what}: the whole-body QP's rollout ({len(pred.t)} ticks){follows} "
                         "collision free")
            return None
        off = (f"the gripper {e_pos * 1000:.0f} mm / {e_rot:.3f} rad off its path at "
               f"t = {pred.t[k]:.2f} s in the whole-body QP's rollout")
        o = self.rollout.controller.options
        if o.collision_avoidance:  # a link held at its damper's safety distance: in the way
            c = self.collision.colliding(pred.q[k], o.collision_safety + DAMPER_BAND,
                                         kinds=("world", "held"))
            if c is not None:
                return f"no {what}: {c.pair[1]} blocks the {c.pair[0]} ({off})"
        bound = pred.active[k]
        held = f", held by {', '.join(bound)}" if bound else ""
        return f"no {what}: {off}{held}"

    @property
    def task_space(self) -> bool:
        """Straight gripper motions go to the whole-body controller as task-space paths
        (``control.arm: whole_body``, a gripper reference to hand them to)."""
        return self.ee_ref is not None and self.scenario.control.arm == "whole_body"

    def stop_arm(self, t: float) -> None:
        """Stop the arm's motion at time t [s]: a task-space path is left (the joints held where
        they are), a joint motion holds its reference's position at t."""
        if self.ee_ref is not None and self.ee_ref.path is not None:
            self.leave_task_space()
            return
        self.arm_ref.hold(np.array(self.arm_ref.sample(t)[0], dtype=float))

    def leave_task_space(self) -> None:
        """If the gripper follows a task-space path: hold the joints where they are, the base
        too unless it follows a trajectory, and drop the path (the joint and base references
        rule again)."""
        if self.ee_ref is None or self.ee_ref.path is None:
            return
        q = self.state.q
        self.arm_ref.hold(np.array([self.robot.get_joint(q, j) for j in self.arm_joints]))
        if not self.base_ref.moving:  # a base on its way (a pick on the move) keeps going
            self.base_ref.hold(np.array(self.robot.base_pose(q)))
        self.ee_ref.clear()

    # -------------------------------------------------------------- collision
    def sync_collision(self) -> None:
        """Bring the checker up to date: the grasp (attach at the object's current pose in the
        gripper, or detach) and the objects' poses. Nothing to do without a checker."""
        checker = self.collision
        if checker is None:
            return
        held = self.env.held
        if checker.world is not self.world:  # the task's belief: objects where it saw them,
            for name, T_world_object in self.perceived.items():  # a held one where it is held
                T = self.world.objects[name].T_world_object if name == held else T_world_object
                checker.world.set_object_pose(name, T)
        if checker.held != held:
            if held is None:
                checker.detach()
            else:  # in the gripper as the plans will see it (from where they start)
                checker.attach_at(held, Configuration(self.robot, self.q_start()))
        checker.sync()

    def q_start(self) -> np.ndarray:
        """Full q a plan starts from: the state under whole-body control (the QP acts from
        it), else the references' ends (:meth:`q_plan` of the joint reference's end). A held
        object is attached at this configuration too, so that a plan's first sample puts it
        where it is (a noisy measurement would shift it by the encoders' error)."""
        if self.task_space:
            return np.array(self.state.q)  # the base and the joints where they are
        return self.q_plan(self.arm_ref.q_final)

    def q_plan(self, q_tracked: np.ndarray) -> np.ndarray:
        """Full q with the tracked joints at ``q_tracked``, the base at its reference's final
        pose and every other joint (wheels, fingers) where it is now."""
        q = self.robot.with_base_pose(self.state.q, *self.base_ref.pose_final)
        for j, value in zip(self.arm_joints, q_tracked, strict=True):
            self.robot.set_joint(q, j, float(value))
        return q

    def arm_bounds(self, q0: np.ndarray, q1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Search box of the tracked joints: their limits; a continuous joint gets a turn
        either side of its start and goal."""
        lo_q, hi_q = self.robot.position_limits
        lo, hi = np.empty(len(self.arm_joints)), np.empty(len(self.arm_joints))
        for k, j in enumerate(self.arm_joints):
            if self.robot.is_continuous(j):
                lo[k], hi[k] = min(q0[k], q1[k]) - np.pi, max(q0[k], q1[k]) + np.pi
            else:
                i = self.robot.joint_q(j).start
                lo[k], hi[k] = lo_q[i], hi_q[i]
        return lo, hi

    def ik_valid(self, q_plan: np.ndarray, margin: float):
        """The IK's validity test of an arm-chain answer at ``q_plan`` (base and torso where the
        references will hold them): the checker, with ``margin`` [m]."""
        if self.collision is None:
            return None
        self.sync_collision()
        arm = self.robot.groups["arm"].joints
        conf = Configuration(self.robot, q_plan)
        checker = self.collision

        def valid(q_chain: np.ndarray) -> bool:
            q = np.array(q_plan)
            for j, value in zip(arm, q_chain, strict=True):
                self.robot.set_joint(q, j, float(value))
            conf.update(q)
            return checker.is_clear(conf, margin)

        return valid

    def chain_goal(self, q_chain: np.ndarray) -> dict[str, float]:
        """An IK answer of the arm chain keyed by joint name."""
        return dict(zip(self.robot.groups["arm"].joints, q_chain, strict=True))

    def solve_ik(self, T_world_target: pin.SE3, q_seed_chain: np.ndarray | None = None,
                 random_seed: bool = False, margin: float | None = motion_check.PLAN_MARGIN,
                 torso: float | None = None):
        """IK of the arm chain (arm_base -> end effector) for a world target, with the base and
        torso where the references will hold them; with a collision checker and a ``margin``
        [m], only answers that keep that margin from everything count (None: unchecked).
        Bounded by iterations, not wall time, so a run stays a pure function of (scenario,
        seed). ``torso`` [m]: plan with the torso there instead (a lift still to come)."""
        robot = self.robot
        q_plan = self._q_plan_base(torso)
        T_world_base = Configuration(robot, q_plan).frame_placement(robot.arm_base)
        T_base_target = T_world_base.inverse() * T_world_target
        if q_seed_chain is None:
            q_seed_chain = np.array([self._final_of(j) for j in robot.groups["arm"].joints])
        if random_seed:
            lo, hi = robot.position_limits
            idx = robot.groups["arm"].idx_q
            lo_c = np.where(np.isfinite(lo[idx]), lo[idx], -np.pi)
            hi_c = np.where(np.isfinite(hi[idx]), hi[idx], np.pi)
            q_seed_chain = self.rng.uniform(lo_c, hi_c)
        valid = None if margin is None else self.ik_valid(q_plan, margin)
        return ik_solve(robot, robot.arm_base, robot.end_effector, T_base_target,
                        q_seed=q_seed_chain, timeout=IK_TIMEOUT, mode="speed",
                        seed=int(self.rng.integers(2**31)), max_iterations=IK_ITERATIONS,
                        valid=valid)

    def _q_plan_base(self, torso: float | None = None) -> np.ndarray:
        """The observed q with the base and the torso where their references end (the torso at
        ``torso`` [m] when given)."""
        q_plan = np.array(self.state.q)
        if self.torso_joint is not None:
            self.robot.set_joint(q_plan, self.torso_joint,
                                 self._final_of(self.torso_joint) if torso is None else torso)
        return self.robot.with_base_pose(q_plan, *self.base_ref.pose_final)

    def ik_blocker(self, T_world_target: pin.SE3, q_seed_chain: np.ndarray | None = None):
        """Why a collision-checked IK found nothing: the closest pair (a
        :class:`wbc.collision.Clearance`) at the unchecked IK's answer when there is one, else
        None (the target is out of reach, not blocked)."""
        if self.collision is None:
            return None
        result = self.solve_ik(T_world_target, q_seed_chain, margin=None)
        if not result.success:
            return None
        q = self._q_plan_base()
        for j, value in zip(self.robot.groups["arm"].joints, result.q, strict=True):
            self.robot.set_joint(q, j, float(value))
        return self.collision.clearance(q)

    def unreachable_reason(self, T_world_target: pin.SE3, result, label: str) -> str:
        """Why IK found no solution for a target, in terms a user can act on: beyond the arm's
        reach from where the base stands (distance shoulder -> target against the straight
        arm's length), or within reach but the closest solution presses joints against their
        limits (the orientation asks too much), or neither (numerical).

        Args:
            T_world_target: The target pose.
            result: The failed :class:`wbc.ik.IKResult` (its best iterate).
            label: The pose's name for the message (``"pre_grasp"``, ...).
        """
        robot = self.robot
        arm = robot.groups["arm"].joints
        conf = Configuration(robot, self._q_plan_base())
        p_shoulder = conf.data.oMi[robot.joint_id(arm[1])].translation
        straight = robot.with_base_pose(robot.neutral(), 0.0, 0.0, 0.0)
        c0 = Configuration(robot, straight)
        reach = float(np.linalg.norm(c0.frame_placement(robot.end_effector).translation
                                     - c0.data.oMi[robot.joint_id(arm[1])].translation))
        p = T_world_target.translation
        dist = float(np.linalg.norm(p - p_shoulder))
        x, y, yaw = self.base_ref.pose_final
        at = (f"the {label} pose at ({p[0]:.2f}, {p[1]:.2f}, {p[2]:.2f}) m, with the base at "
              f"({x:.2f}, {y:.2f}, {yaw:.2f} rad)")
        if self.torso_joint is not None:
            at += f" and the torso at {self._final_of(self.torso_joint):.3f} m"
        if dist > reach:
            horizontal = float(np.hypot(*(p[:2] - p_shoulder[:2])))
            return (f"{at} is beyond the arm's reach: {dist:.3f} m from the shoulder "
                    f"({horizontal:.3f} m out, {p[2] - p_shoulder[2]:+.3f} m up), the straight "
                    f"arm reaches {reach:.3f} m; move the object or its support (or the "
                    f"robot's manipulation.reach_distance / shoulder_above_object)")
        lo, hi = robot.position_limits
        at_limit = []
        for k, joint in enumerate(arm):
            iq = robot.joint_q(joint).start
            if np.isfinite(lo[iq]) and min(result.q[k] - lo[iq], hi[iq] - result.q[k]) < 1e-3:
                at_limit.append(f"{joint} {result.q[k]:.3f} rad in [{lo[iq]:.3f}, {hi[iq]:.3f}]")
        if at_limit:
            return (f"{at} is within reach ({dist:.3f} m of {reach:.3f} m) but beyond the "
                    f"joint limits: the closest solution (off by {result.error_pos_m:.3f} m, "
                    f"{result.error_rot_rad:.3f} rad) holds {', '.join(at_limit)}")
        return (f"no IK solution for {at} (within reach: {dist:.3f} m of {reach:.3f} m; best "
                f"position error {result.error_pos_m:.3f} m, rotation "
                f"{result.error_rot_rad:.3f} rad)")

    def _final_of(self, joint: str) -> float:
        return float(self.arm_ref.q_final[self.arm_joints.index(joint)])

    def arm_error(self) -> tuple[float, str]:
        """Largest |reference - measured| over the arm joints (wrapped for continuous) and the
        joint where it is."""
        q_ref = self.arm_ref.q_final
        q = self.arm_positions()
        d = q_ref - q
        d = np.abs(np.where([self.robot.is_continuous(j) for j in self.arm_joints],
                            wrap_angle(d), d))
        k = int(np.argmax(d))
        return float(d[k]), self.arm_joints[k]
