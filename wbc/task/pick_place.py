"""The pick-and-place task as states of the generic state machine.

A scenario's task is a list of steps; each becomes a run of states, named ``<step>/<state>``
(``pick/grasp``, ``place/release``, ...; a repeated step kind gets its index: ``pick2/...``):

    check_status
    pick:  plan_base -> navigate -> raise_torso -> pre_grasp -> approach -> grasp -> lift
           -> retreat -> stow
    place: plan_base -> navigate -> raise_torso -> pre_place -> place -> release -> retreat
           -> tuck
    go_to: plan_base -> navigate
    reach: [raise_torso ->] reach
    done

The straight gripper motions (approach, lift, retreat, place, the retreat after a release) are
straight lines with a quintic time scaling (:class:`MoveStraight`). Under whole-body control
(``control.arm: whole_body``) they are task-space paths the QP tracks, and the arm moves while
the base drives (:class:`PlanBase`'s ``arm_start`` / ``arm_end``): the torso and the pre-grasp
arrive with the base, a pick followed by a place has no stow state (the drive to the zone
starts with it) and the pre-place arrives with the base, the torso lowered as far toward the
tuck's height as the pre-place allows. A pick on the move
(``pick: {object, on_the_move: {speed, past}}``, :mod:`wbc.task.on_the_move`) is

    pick:  raise_torso -> pre_grasp -> pass -> approach -> grasp -> lift -> retreat
           -> finish_pass -> stow

Every state asks the planners for a plan and hands it to the controllers through the switchable
references of :mod:`wbc.references`; the controllers and the simulator run underneath at
their own rates. Failures go to a recovery where one makes sense:

* no IK solution -> the same state again with a new random IK seed (3 tries);
* the base left its path (or stopped far from its goal) -> plan the base again with a larger
  inflation (2 tries);
* the pads did not both come to rest on the object -> open, back to the pre-grasp, look at
  the object again (re-perceive) and approach and grasp again (2 tries); the reason says where
  the object was in the gripper;
* a part of the world blocks a pick's pre-grasp or approach (every IK answer collides, or the
  straight motion does) -> another base placement, shifted along the shelf's face
  (``PLACEMENT_SHIFTS``), then another approach direction, turned about the vertical within
  the shelf's opening (``APPROACH_YAWS``, the base on the turned line through the object),
  then FAILED naming the blocking part;

and otherwise to FAILED with the reason (an unreachable object, a slip, no path...).

Geometry (see :mod:`wbc.task.targets`): the grasp frame comes from the object's pose and the
approach direction (into a shelf's open side), the release pose from the zone. Where the base
stands is the step's ``base_placement``: ``auto`` (the default) chooses the base pose together
with the torso + arm configuration that reach the target and the straight motions around it
(:mod:`wbc.task.base_placement`, :func:`wbc.planning.placement.place_base`), and raise_torso
raises or lowers the torso to that placement's; ``standoff`` stands at the fixed standoff of
:mod:`wbc.task.targets` (``reach_distance`` in front of the shelf or beside the zone) with the
torso lift that puts the shoulder ``shoulder_above_object`` above the target. Nothing of it is
written in the scenario. The object's pose is the perceived one
(:meth:`TaskContext.object_pose`: a fresh look each time the base route to it is planned and
after a missed grasp; with perception error it differs from the world's truth).
"""

from __future__ import annotations

from collections import deque
from dataclasses import replace

import numpy as np
import pinocchio as pin

from wbc.angles import unwrap_near, wrap_angle
from wbc.collision import KINDS
from wbc.configuration import Configuration
from wbc.grasp import grasp_check, palm_front
from wbc.planning.astar import NoPathError, plan_world
from wbc.planning.base_path import plan_base_trajectory, turn_trajectory
from wbc.planning.cartesian import GripperPath
from wbc.planning.placement import NoPlacementError
from wbc.planning.quintic import JointTrajectory
from wbc.robot import BASE_JOINT
from wbc.scenario import Step
from wbc.task import base_placement, motion_check, on_the_move, targets
from wbc.task.context import JOINT_SCALE, STRAIGHT_MIN_DURATION, TaskContext
from wbc.task.fsm import DONE, StateMachine, TaskState
from wbc.task.gripper_path import FollowGripperPath
from wbc.world import WorldObject

STANDOFF_CLEARANCE = 0.08  # [m] on top of the inflated footprint, base to shelf face
PLACE_CLEARANCE = 0.05  # [m] object bottom above a bin's walls when released
STRAIGHT_SPEED = 0.15  # [m/s] peak gripper speed of the straight motions (quintic), joint
STRAIGHT_SPEED_TASK_SPACE = 0.25  # [m/s] ... tracked in task space by the whole-body QP
GRIPPER_TOLERANCE = (0.005, 0.02)  # [m], [rad] a task-space straight motion counts as done
SETTLE_TIME = 0.25  # [s] after a trajectory ends before a motion counts as done
MOTION_TOLERANCE = 0.02  # [rad | m] arm joint error at which a motion counts as done
MOTION_GRACE = 3.0  # [s] after the end: give up waiting for the tolerance
BASE_POS_TOLERANCE = 0.03  # [m]
BASE_YAW_TOLERANCE = 0.05  # [rad]
TURN_TRIES = 2  # turns on the spot when the base stopped within position but not heading
ARRIVAL_SAMPLES = 50  # control ticks of odometry at rest averaged into the pose held
REST_SPEED, REST_RATE = 0.005, 0.01  # [m/s], [rad/s]: the base counts as at rest below
OFF_TRACK = 0.20  # [m] base distance from its reference that triggers a replan
IK_TRIES = 3
REPLAN_TRIES = 2
REGRASP_TRIES = 2
INFLATION_STEP = 0.05  # [m] extra inflation per replan
TORSO_STEP = 0.05  # [m] between the torso heights a pre-place while driving tries
PLACEMENT_SHIFTS = (0.10, -0.10)  # [m] along a shelf's face: other base placements of a pick
# whose approach a part of the world blocks (the extended arm stays outside the shelf)
APPROACH_YAWS = (0.35, -0.35)  # [rad] then other approach directions, turned from the normal
# (the gripper comes in obliquely through the opening, the base on the turned line)
REPLACEMENTS = tuple((shift, 0.0) for shift in PLACEMENT_SHIFTS) \
    + tuple((0.0, yaw) for yaw in APPROACH_YAWS)  # (shift [m], approach yaw [rad]), in order


# ==================================================================== states
class CheckStatus(TaskState):
    """The robot is sane (finite state, every joint within its limits) and the gripper empty;
    the task's objects and zones were checked when the scenario was validated."""

    def update(self, ctx: TaskContext, t: float) -> str | None:
        """Event ``"ok"`` if the checks pass, else ``"fail"`` with the first problem found."""
        q, v = ctx.state.q, ctx.state.v
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(v))):
            return ctx.fail("the robot's state is not finite")
        lo, hi = ctx.robot.position_limits
        outside = (q < lo - 1e-6) | (q > hi + 1e-6)  # +-inf for the base and continuous joints
        bad = [j for j in ctx.robot.joint_names[1:] if np.any(outside[ctx.robot.joint_q(j)])]
        if bad:
            return ctx.fail(f"joints outside their limits: {', '.join(bad)}")
        if ctx.held is not None:
            return ctx.fail(f"the gripper already holds {ctx.held!r}")
        return "ok"


class PlanBase(TaskState):
    """A* on the inflated grid to a goal pose, then a drivable, time-parameterised path.

    Under whole-body control (:attr:`TaskContext.task_space`) the arm may move while the base
    drives (:func:`_arm_while_driving`): ``arm_start(ctx)`` gives joint goals reached at the
    drive's start (e.g. the stow), ``arm_end(ctx)`` goals reached as the base arrives (the
    pre-grasp, the pre-place); each returns ``{joint: position}`` or why not (then the states
    after the drive do it at rest).
    """

    def __init__(self, name, transitions, goal_fn, arm_start=None, arm_end=None):
        super().__init__(name, transitions)
        self.goal_fn = goal_fn
        self.arm_start, self.arm_end = arm_start, arm_end

    def update(self, ctx: TaskContext, t: float) -> str | None:
        """Plan from the base's pose to ``goal_fn(ctx)`` (x [m], y [m], yaw [rad]) and set the
        base reference; event ``"planned"``, or ``"fail"`` if an end is blocked or no path."""
        ctx.leave_task_space()
        try:
            goal = self.goal_fn(ctx)
        except ValueError as exc:  # a standoff's or a placement's (NoPlacementError)
            return ctx.fail(str(exc))
        start = ctx.base_pose()
        grid = ctx.grid_inflated()
        for name, p in (("start", start), ("goal", goal)):
            if not grid.contains_world(p[:2]) or not grid.is_free_world(p[:2]):
                return ctx.fail(f"{self.name}: the base's {name} ({p[0]:.2f}, {p[1]:.2f}) is "
                                f"blocked or outside the map once inflated by "
                                f"{ctx.inflation:.2f} m")
        planner = ctx.scenario.planner
        try:
            result = plan_world(grid, start[:2], goal[:2], connectivity=planner.connectivity,
                                heuristic=planner.heuristic,
                                corner_cutting=planner.corner_cutting)
        except NoPathError as exc:
            return ctx.fail(f"{self.name}: {exc}")
        base = ctx.robot.mobile_base()

        def drive(t0: float):
            return plan_base_trajectory(grid, start, goal, result.path_world, base.limits,
                                        t0=t0, axle_offset=base.axle_offset)

        traj = drive(t)
        ctx.base_ref.set(traj)
        if ctx.task_space and (self.arm_start or self.arm_end):
            traj = _arm_while_driving(ctx, t, traj, drive, self.arm_start, self.arm_end)
        traj = _clear_drive(ctx, t, traj, drive)
        if isinstance(traj, str):
            return ctx.fail(f"{self.name}: {traj}")
        ctx.base_plans.append(traj)
        ctx.astar_results.append(result)
        ctx.note(t, f"base route planned: {result.cost_m:.2f} m, {traj.duration:.1f} s, "
                    f"{result.nodes_expanded} nodes expanded")
        return "planned"


def _clear_drive(ctx: TaskContext, t: float, traj, drive):
    """The drive ``traj`` (set in ``ctx.base_ref``) checked with the arm on its reference
    (:meth:`TaskContext.drive_collision`). When that collides (an arm left out at a shelf after
    a failed approach, say, as the base turns away), the arm first goes to the stow pose
    (:func:`_stow_pose`, a checked joint motion, planned around if need be) with the base at
    rest, and the drive (``drive(t0)``: the same planned from t0 [s]) starts once it is there.
    Returns the base trajectory, or why there is no collision-free drive."""
    hit = ctx.drive_collision(traj, t)
    if hit is None:
        return traj
    ctx.base_ref.hold(ctx.base_pose())  # the stow is planned and checked with the base at rest
    q_arm = np.asarray(ctx.arm_ref.sample(t)[0])  # without the motions planned for the drive
    collides = (f"the drive collides with the arm as it is ({hit[1].describe()} at "
                f"t = {hit[0]:.2f} s)")
    why = None
    for lower in DRIVE_STOW_LOWER:
        ctx.arm_ref.hold(q_arm)
        goal = _ik_goal(ctx, _stow_pose(ctx, lower), "stow")
        why = goal if isinstance(goal, str) else ctx.move_joints(t, goal, label="stow pose")
        if why is not None:
            continue
        traj = drive(ctx.arm_ref.t_end)
        hit_stowed = ctx.drive_collision(traj, t)
        if hit_stowed is None:
            ctx.base_ref.set(traj)
            how = f" {abs(lower):.2f} m {'lower' if lower > 0 else 'higher'}" if lower else ""
            ctx.note(t, f"{collides}: the arm stows first{how}, the base waits")
            return traj
        why = (f"{hit_stowed[1].pair[1]} blocks the {hit_stowed[1].pair[0]} "
               f"({hit_stowed[1].describe()} at t = {hit_stowed[0]:.2f} s, the arm stowed)")
    ctx.arm_ref.hold(q_arm)
    return f"{collides}; no collision-free drive with the arm stowed: {why}"


def _arm_while_driving(ctx: TaskContext, t: float, traj, drive, arm_start, arm_end):
    """The arm's motions while the base drives (:class:`PlanBase`); returns the base trajectory
    (``traj``, already set in ``ctx.base_ref``, or ``drive(t0)``: the same planned from t0 [s]
    when the base has to wait for the arm).

    Each motion is a quintic of the tracked joints checked for collisions with the base where
    its trajectory has it at every instant (:func:`motion_check.first_collision` with
    ``base_at``). The start motion begins now, from the joint reference's current state; if it
    collides while the base drives, the base waits for it. The end motion is timed to end as
    the base arrives; if that collides it starts later (half its duration before the arrival,
    then at the arrival), and is left to the states after the drive if every try collides.
    """
    robot, joints = ctx.robot, ctx.arm_joints
    v_max, a_max = ctx.arm_limits(JOINT_SCALE)
    q0, v0, a0 = (np.array(x) for x in ctx.arm_ref.sample(t))
    parts: list[JointTrajectory] = []

    def with_goal(q: np.ndarray, goal: dict[str, float]) -> np.ndarray:
        q1 = q.copy()
        for k, j in enumerate(joints):
            if j in goal:
                q1[k] = unwrap_near(goal[j], q[k]) if robot.is_continuous(j) else goal[j]
        return q1

    def clear(motion: JointTrajectory) -> bool:
        if ctx.collision is None:
            return True
        ctx.sync_collision()
        base_ref = ctx.base_ref
        hit = motion_check.first_collision(ctx.collision, ctx.q_plan, robot, motion,
                                           base_at=lambda tk: base_ref.sample(tk)[:3])
        return hit is None

    def goal_of(goal_fn) -> dict[str, float] | None:
        goal = None if goal_fn is None else goal_fn(ctx)
        if isinstance(goal, str):  # left to the states after the drive
            ctx.note(t, f"arm while driving: {goal}")
            return None
        return goal

    q = q0
    goal = goal_of(arm_start)
    if goal is not None:
        q1 = with_goal(q0, goal)
        first = JointTrajectory.quintic(joints, q0, q1, v_max, a_max, t0=t, v0=v0, a0=a0)
        ok = clear(first)
        if not ok:
            traj = drive(first.t_end)
            ctx.base_ref.set(traj)  # before its start it holds the start pose: the motion is
            ok = clear(first)       # checked again with the base at rest
            if ok:
                ctx.note(t, f"the arm's first motion ({first.duration:.1f} s) would collide "
                            "while the base drives: the base waits for it")
            else:
                traj = drive(t)
                ctx.base_ref.set(traj)
                ctx.note(t, "the arm's first motion collides even with the base at rest: "
                            "left out")
        if ok:
            parts.append(first)
            q = q1
    goal = goal_of(arm_end)
    if goal is not None:
        q2 = with_goal(q, goal)
        t_free = parts[-1].t_end if parts else t
        T2 = JointTrajectory.quintic(joints, q, q2, v_max, a_max).duration
        tries: tuple[float, ...] = (traj.t_end - T2, traj.t_end - T2 / 2, traj.t_end)
        if not parts and np.any(v0 != 0.0):  # the arm still moves: continue from now
            tries = (t,)
        for t_start in tries:
            last = JointTrajectory.quintic(joints, q, q2, v_max, a_max,
                                           t0=max(t_start, t_free),
                                           v0=None if parts else v0,
                                           a0=None if parts else a0)
            if clear(last):
                parts.append(last)
                ctx.note(t, f"the arm moves {traj.t_end - last.t0:.1f} s before the "
                            "base arrives")
                break
        else:
            ctx.note(t, "the arm's motion would collide while the base drives: it waits")
    if parts:
        ctx.arm_ref.set(JointTrajectory.concatenate(parts))
    return traj


class Navigate(TaskState):
    """Follow the base trajectory; done when it has ended and the base is at its goal.

    Arrived (at rest: measured speeds below REST_SPEED and REST_RATE for at least half of
    ``ARRIVAL_SAMPLES`` control ticks), the base holds where it measures itself to be, the mean
    of its odometry over up to ``ARRIVAL_SAMPLES`` ticks at rest, not at the planned goal: the
    arm's plans (:meth:`TaskContext.solve_ik`) then start from where the base really stands,
    within the tolerances, instead of from where it should have stopped. At rest within the
    position tolerance but turned beyond the heading's (the tracking law corrects the heading
    only while the reference moves), it turns on the spot to the goal's heading
    (:func:`~wbc.planning.base_path.turn_trajectory`, up to TURN_TRIES times).
    """

    def __init__(self, name, transitions):
        super().__init__(name, transitions)
        self.replans = 0
        self.turns = 0
        self.recent: deque = deque(maxlen=ARRIVAL_SAMPLES)

    def enter(self, ctx: TaskContext, t: float) -> None:
        """Forget the odometry samples and the corrections of an earlier visit."""
        self.recent.clear()
        self.turns = 0

    def update(self, ctx: TaskContext, t: float) -> str | None:
        """Event ``"arrived"`` within the position/yaw tolerances, ``"replan"`` (with more
        inflation) when the base is more than OFF_TRACK [m] off its path, else None or fail."""
        x, y, yaw, _, _ = ctx.base_ref.sample(t)
        pose = ctx.base_pose()
        off = float(np.hypot(pose[0] - x, pose[1] - y))
        if off > OFF_TRACK:
            if self.replans >= REPLAN_TRIES:
                return ctx.fail(f"{self.name}: the base left its path by {off:.2f} m "
                                f"{REPLAN_TRIES} times")
            self.replans += 1
            ctx.inflation_extra += INFLATION_STEP
            ctx.base_ref.hold(pose)
            ctx.note(t, f"off track by {off:.2f} m: replanning with inflation "
                        f"{ctx.inflation:.2f} m")
            return "replan"
        at_rest = self._at_rest(ctx)
        if t >= ctx.base_ref.t_end and at_rest:
            self.recent.append(pose)
        else:
            self.recent.clear()
        if t < ctx.base_ref.t_end + SETTLE_TIME:
            return None
        goal = ctx.base_ref.pose_final
        here = _mean_pose(np.array(self.recent)) if self.recent else pose
        d_pos = float(np.hypot(*(here[:2] - goal[:2])))
        d_yaw = abs(wrap_angle(here[2] - goal[2]))
        if at_rest and len(self.recent) >= ARRIVAL_SAMPLES // 2 and d_pos <= BASE_POS_TOLERANCE:
            if d_yaw <= BASE_YAW_TOLERANCE:
                ctx.base_ref.hold(here)
                return "arrived"
            if self.turns < TURN_TRIES:  # stopped turned (e.g. wheel slip): turn on the spot
                self.turns += 1
                base = ctx.robot.mobile_base()
                turn = turn_trajectory(here, goal[2], base.limits, t0=t,
                                       axle_offset=base.axle_offset)
                hit = ctx.drive_collision(turn, t)
                if hit is not None:  # the arm would sweep into something: stay as it is
                    ctx.base_ref.hold(here)
                    ctx.note(t, f"{self.name}: the base stopped {d_yaw:.3f} rad off its "
                                f"goal's heading; turning on the spot would collide "
                                f"({hit[1].describe()}): it stays")
                    return "arrived"
                ctx.base_ref.set(turn)
                ctx.note(t, f"{self.name}: the base stopped {d_yaw:.3f} rad off its goal's "
                            f"heading: turning on the spot")
                self.recent.clear()
                return None
        if t > ctx.base_ref.t_end + MOTION_GRACE:
            return ctx.fail(f"{self.name}: the base stopped {d_pos:.3f} m / {d_yaw:.3f} rad "
                            f"from its goal")
        return None


    @staticmethod
    def _at_rest(ctx: TaskContext) -> bool:
        """The base's measured speed is below REST_SPEED [m/s] and REST_RATE [rad/s]."""
        iv = ctx.robot.joint_v(BASE_JOINT).start
        v = ctx.state.v
        return abs(v[iv]) < REST_SPEED and abs(v[iv + 2]) < REST_RATE


def _mean_pose(poses: np.ndarray) -> np.ndarray:
    """Mean of (x, y, yaw) rows, the yaws unwrapped around the first."""
    yaw = poses[0, 2] + wrap_angle(poses[:, 2] - poses[0, 2])
    return np.array([poses[:, 0].mean(), poses[:, 1].mean(), wrap_angle(yaw.mean())])


class ArmMotion(TaskState):
    """Plan an arm motion on entry (``plan(ctx, t)`` returns None or a failure reason); done
    when the reference has ended and the joints are within tolerance."""

    retry_ik = False

    def __init__(self, name, transitions, timeout=None, replace_base: bool = False):
        super().__init__(name, transitions, timeout)
        self.tries = 0
        self.problem: str | None = None
        self.replace_base = replace_base

    def plan(self, ctx: TaskContext, t: float) -> str | None:
        """Set the arm reference starting at time t [s]; None, or why no motion was found."""
        raise NotImplementedError

    def enter(self, ctx: TaskContext, t: float) -> None:
        """Leave task space (a joint motion starts where the joints are), plan the motion; a
        problem is reported by the first ``update``."""
        ctx.leave_task_space()
        self.problem = self.plan(ctx, t)

    def update(self, ctx: TaskContext, t: float) -> str | None:
        """Event ``"done"`` once the reference ended and the arm is within MOTION_TOLERANCE
        [rad]; if planning failed: ``"retry"`` (a new IK seed), ``"replace"`` (a part of the
        world blocks the motion: another base placement or approach, ``REPLACEMENTS``) or
        ``"fail"``."""
        if self.problem is not None:
            if self.retry_ik and self.tries < IK_TRIES:
                self.tries += 1
                ctx.note(t, f"{self.name}: {self.problem}; retrying with a new IK seed")
                return "retry"
            if (self.replace_base and "blocks the" in self.problem
                    and ctx.placement_tries < len(REPLACEMENTS)):
                ctx.placement_shift, ctx.approach_yaw = REPLACEMENTS[ctx.placement_tries]
                ctx.placement_tries += 1
                self.tries = 0
                ctx.note(t, f"{self.name}: {self.problem}; " + (
                    f"moving the base {ctx.placement_shift:+.2f} m along the shelf"
                    if ctx.approach_yaw == 0.0 else
                    f"approaching turned {ctx.approach_yaw:+.2f} rad from the shelf's normal"))
                return "replace"
            return ctx.fail(f"{self.name}: {self.problem}")
        if t < ctx.arm_ref.t_end + SETTLE_TIME:
            return None
        err, joint = ctx.arm_error()
        if err <= MOTION_TOLERANCE:
            return "done"
        if t > ctx.arm_ref.t_end + MOTION_GRACE:
            return ctx.fail(f"{self.name}: the arm stayed {err:.3f} rad | m from its goal "
                            f"(worst: {joint}, {MOTION_GRACE:g} s after the motion's end)")
        return None


class MoveToPose(ArmMotion):
    """Free joint motion (IK, then a quintic) to a world gripper pose from ``target_fn`` (or
    the reason it returns instead of a pose)."""

    retry_ik = True

    def __init__(self, name, transitions, target_fn, label: str, gripper_open: bool = False,
                 replace_base: bool = False, seed_fn=None):
        super().__init__(name, transitions, replace_base=replace_base)
        self.target_fn, self.label, self.gripper_open = target_fn, label, gripper_open
        self.seed_fn = seed_fn

    def plan(self, ctx: TaskContext, t: float) -> str | None:
        """IK for T_world_gripper = ``target_fn(ctx)`` (seeded by ``seed_fn(ctx)``, the arm
        chain, when given; a random seed on retries), then a quintic joint motion to the
        solution."""
        T = self.target_fn(ctx)
        if isinstance(T, str):  # no such pose, and why
            return T
        ctx.targets[self.label] = T
        if self.tries > 0 or self.seed_fn is None:
            result = ctx.solve_ik(T, random_seed=self.tries > 0)
        else:
            result = ctx.solve_ik(T, q_seed_chain=self.seed_fn(ctx))
        if not result.success:
            blocker = ctx.ik_blocker(T) if getattr(ctx, "collision", None) else None
            if blocker is not None:
                return (f"no collision-free {self.label} pose: {blocker.pair[1]} blocks the "
                        f"{blocker.pair[0]} ({blocker.describe()})")
            return ctx.unreachable_reason(T, result, self.label)
        if self.gripper_open and ctx.gripper is not None:
            ctx.gripper.open()
        return ctx.move_joints(t, ctx.chain_goal(result.q), label=f"{self.label} pose")


class MoveStraight(ArmMotion):
    """Straight-line gripper motion from its pose to ``target_fn``, quintic time scaling
    (:meth:`TaskContext.straight_motion`): a task-space path the whole-body controller tracks
    (``control.arm: whole_body``), else the joint trajectory that follows it by differential
    IK. Done ``SETTLE_TIME`` after the path's end with the gripper within
    ``GRIPPER_TOLERANCE`` of the target (task space) or the joints within MOTION_TOLERANCE.
    ``hold`` [s]: how long the gripper then holds the path's end while the next state works
    (a grasp on the move, the base rolling on under it): the whole-body QP's rollout that checks
    the motion covers it too."""

    def __init__(self, name, transitions, target_fn, label: str, replace_base: bool = False,
                 guard: str | None = None, kinds: tuple[str, ...] = KINDS,
                 hold: float = 0.0):
        super().__init__(name, transitions, replace_base=replace_base)
        self.target_fn, self.label, self.guard, self.kinds = target_fn, label, guard, kinds
        self.hold = float(hold)
        self.path: GripperPath | None = None

    def enter(self, ctx: TaskContext, t: float) -> None:
        """Plan the motion (the task-space path stays in force after this state: the gripper
        holds its end, e.g. while the fingers close)."""
        self.path = None
        self.problem = self.plan(ctx, t)

    def plan(self, ctx: TaskContext, t: float) -> str | None:
        """The straight line from the gripper's pose to ``target_fn(ctx)`` at STRAIGHT_SPEED
        (STRAIGHT_SPEED_TASK_SPACE under whole-body control)."""
        T_b = self.target_fn(ctx)
        ctx.targets[self.label] = T_b
        speed = STRAIGHT_SPEED_TASK_SPACE if ctx.task_space else STRAIGHT_SPEED
        path = ctx.straight_motion(t, T_b, speed, label=self.label,
                                   settle=SETTLE_TIME + self.hold, kinds=self.kinds)
        if isinstance(path, str):
            return path
        if ctx.task_space:
            self.path = path
        return None

    def update(self, ctx: TaskContext, t: float) -> str | None:
        """As :meth:`ArmMotion.update`; in task space the gripper's error against the path is
        recorded (``ctx.gripper_errors``) and ends the motion. A guarded motion (``guard``: an
        object's name) ends where the gripper first feels that object (a guarded approach: the
        object is nearer than it was seen): the arm stops there, event ``"done"``."""
        if self.guard is not None and self.problem is None and ctx.env.touching(self.guard):
            T_goal = ctx.targets[self.label]
            short = float(np.linalg.norm(T_goal.translation
                                         - ctx.T_world(ctx.robot.end_effector).translation))
            ctx.stop_arm(t)
            ctx.note(t, f"{self.name}: the gripper touches {self.guard!r} "
                        f"{short * 1000:.0f} mm short of the {self.label} pose: stopped there")
            return "done"
        if self.path is None or self.problem is not None:
            return super().update(ctx, t)
        T = ctx.T_world(ctx.robot.end_effector)
        e = pin.log6(self.path.sample(t)[0].actInv(T)).vector
        e_pos, e_rot = float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:]))
        ctx.gripper_errors.append((t, e_pos, e_rot))
        if t < self.path.t_end + SETTLE_TIME:
            return None
        if e_pos <= GRIPPER_TOLERANCE[0] and e_rot <= GRIPPER_TOLERANCE[1]:
            return "done"
        if t > self.path.t_end + MOTION_GRACE:
            return ctx.fail(f"{self.name}: the gripper stayed {e_pos * 1000:.1f} mm / "
                            f"{e_rot:.3f} rad from its target {MOTION_GRACE:g} s after the "
                            f"path's end")
        return None


class Pass(MoveStraight):
    """A pick on the move (:mod:`wbc.task.on_the_move`): the base sets off on its pass along
    the shelf and the gripper rides along to the pre-grasp from ``target_fn``, where it comes
    to rest in the world while the base rolls on; done as :class:`MoveStraight`."""

    def __init__(self, name, transitions, target_fn, speed: float, past: float):
        super().__init__(name, transitions, target_fn, "pre_grasp")
        self.speed, self.past = speed, past

    @staticmethod
    def window(ctx: TaskContext) -> float:
        """[s] the gripper stays at the shelf after the pass: the approach, the lift and the
        retreat (quintic straight motions at STRAIGHT_SPEED_TASK_SPACE, each settling
        SETTLE_TIME) and the grasp (at most the fingers' full stroke and squeeze)."""
        m = ctx.manipulation
        straight = sum(GripperPath.line(pin.SE3.Identity(), pin.SE3(np.eye(3), np.array([d, 0, 0])),
                                        STRAIGHT_SPEED_TASK_SPACE,
                                        min_duration=STRAIGHT_MIN_DURATION).duration + SETTLE_TIME
                       for d in (m.pre_grasp_distance, m.lift_height, m.retreat_distance))
        return float(straight) + ctx.require_gripper().close_time

    def lead(self, ctx: TaskContext) -> float:
        """[m] the gripper ahead of base_link before the pass (:func:`on_the_move.lead`)."""
        return on_the_move.lead(ctx, self.speed, self.window(ctx))

    def plan(self, ctx: TaskContext, t: float) -> str | None:
        """The pass from time t [s]; None, or why there is none."""
        if not ctx.task_space:
            return "a pick on the move needs the whole-body controller (control.arm: whole_body)"
        T_pre = self.target_fn(ctx)
        ctx.targets[self.label] = T_pre
        path = on_the_move.plan_pass(ctx, t, T_pre, self.speed, self.past, self.lead(ctx),
                                     settle=SETTLE_TIME)
        if isinstance(path, str):
            return path
        self.path = path
        return None


class FinishPass(Navigate):
    """The end of a pick on the move: the arm holds its pose relative to the base (out of
    task space) while the base ends its pass; done as :class:`Navigate`."""

    problem: str | None = None

    def enter(self, ctx: TaskContext, t: float) -> None:
        """Leave task space (the base keeps its trajectory); the rest of the pass is checked
        by the whole-body QP's rollout (:meth:`TaskContext.check_whole_body`)."""
        super().enter(ctx, t)
        ctx.leave_task_space()
        self.problem = ctx.check_whole_body(t, ctx.base_ref.t_end + SETTLE_TIME,
                                            "end of the pass")

    def update(self, ctx: TaskContext, t: float) -> str | None:
        """As :meth:`Navigate.update`; fails if the rollout found the rest of the pass
        blocked."""
        if self.problem is not None:
            return ctx.fail(f"{self.name}: {self.problem}")
        return super().update(ctx, t)


class MoveJoints(ArmMotion):
    """Joint motion to named joint positions from ``goal_fn``."""

    def __init__(self, name, transitions, goal_fn):
        super().__init__(name, transitions)
        self.goal_fn = goal_fn

    def plan(self, ctx: TaskContext, t: float) -> str | None:
        """A quintic joint motion to ``goal_fn(ctx)`` ({joint name: position [rad | m]}),
        checked for collisions and planned around them."""
        return ctx.move_joints(t, self.goal_fn(ctx), label=self.name.split("/")[-1] + " pose")


class Grasp(TaskState):
    """Close the gripper with the step's effort; check the fingers touch the object and that
    friction holds its weight (2 mu F >= margin m g)."""

    CLOSE_TIME = 2.0  # [s] at most to close: Fetch's full stroke at 0.05 m/s takes 1 s, the
    # squeeze then builds to 60 N in 0.4 s (GripperController.close_time)

    def __init__(self, name, transitions, obj_name: str, effort: float,
                 regrasp_tries: int = REGRASP_TRIES):
        super().__init__(name, transitions)
        self.obj_name, self.effort = obj_name, effort
        self.regrasps = 0
        self.regrasp_tries = regrasp_tries

    def enter(self, ctx: TaskContext, t: float) -> None:
        """Start closing the gripper with ``effort`` [N]."""
        ctx.require_gripper().close(self.effort)
        self.t0 = t

    def update(self, ctx: TaskContext, t: float) -> str | None:
        """Once the gripper has settled (:meth:`GripperController.settled`: closed, or stalled
        on the object with the step's effort; at most CLOSE_TIME [s]): event ``"grasped"``
        (the object is attached) if both pads rest on it and friction holds it, ``"regrasp"``
        or ``"fail"`` (with where the object was in the gripper)."""
        gripper = ctx.require_gripper()
        if t - self.t0 < 0.2 or (not gripper.settled(ctx.state)
                                 and t - self.t0 < self.CLOSE_TIME):
            return None
        obj = ctx.world.objects[self.obj_name]
        if not ctx.env.in_contact(self.obj_name):
            problem = ctx.env.contact_problem(self.obj_name)
            if self.regrasps < self.regrasp_tries:
                self.regrasps += 1
                gripper.open()
                ctx.look_again.add(self.obj_name)  # at the next approach, clear of it
                ctx.note(t, f"grasp of {self.obj_name!r} missed: {problem}; looking again, "
                            f"re-grasping")
                return "regrasp"
            return ctx.fail(f"{self.name}: the grasp of {self.obj_name!r} failed "
                            f"{self.regrasps + 1} times: {problem}")
        check = grasp_check(obj, gripper.squeeze_force())
        if not check.holds:
            return ctx.fail(f"{self.name}: {check.reason} (raise the step's effort or the "
                            f"scenario's control.grasp_effort)")
        ctx.env.attach(self.obj_name)
        ctx.placement_shift, ctx.placement_tries = 0.0, 0  # the next pick starts in line
        ctx.approach_yaw = 0.0
        ctx.note(t, f"grasped {self.obj_name!r}: friction {check.friction_force:.1f} N for "
                    f"{check.required_force:.1f} N needed")
        return "grasped"


class Release(TaskState):
    """Open the gripper; once both pads have left the object it drops onto the surface below;
    done when it rests in the step's zone (:meth:`WorldInterface.in_zone`)."""

    CLEARANCE = 0.005  # [m] pads off the object's surface at which it is let go

    def __init__(self, name, transitions, zone: str):
        super().__init__(name, transitions)
        self.zone = zone
        self.released: str | None = None

    def enter(self, ctx: TaskContext, t: float) -> None:
        """Start opening the gripper."""
        ctx.require_gripper().open()
        self.t0 = t

    def update(self, ctx: TaskContext, t: float) -> str | None:
        """Detach the object once both pads are CLEARANCE [m] off it; event ``"released"`` when
        it rests in the step's zone, ``"fail"`` when it rests elsewhere (where, and why not in
        the zone) or the gripper has not opened within 3 s."""
        if ctx.held is not None:
            clearance = ctx.env.pad_clearance(ctx.held)
            if clearance is None or clearance > self.CLEARANCE:
                self.released = ctx.env.detach()
                ctx.note(t, f"released {self.released!r}")
        if ctx.held is None and not ctx.env.settling and t - self.t0 > 0.5:
            if self.released is None:
                return "released"
            zone = ctx.env.in_zone(self.released)
            p = ctx.world.objects[self.released].T_world_object.translation
            where = f"({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m"
            if zone != self.zone:
                return ctx.fail(f"{self.name}: {self.released!r} came to rest at {where}, "
                                f"{f'in zone {zone!r}' if zone else 'in no drop zone'}, not "
                                f"in {self.zone!r} (its footprint must be inside the walls, "
                                "its bottom on the zone's floor)")
            ctx.note(t, f"{self.released!r} rests in zone {zone!r} at {where}")
            return "released"
        if t - self.t0 > 3.0:
            return ctx.fail(f"{self.name}: the gripper did not open")
        return None


# ==================================================================== the machine
def build_task(ctx: TaskContext) -> StateMachine:
    """States of the scenario's task steps, chained by their transitions."""
    seq: list[TaskState] = [CheckStatus("check_status")]
    counts: dict[str, int] = {}
    steps = ctx.scenario.task
    for k, step in enumerate(steps):
        counts[step.kind] = counts.get(step.kind, 0) + 1
        prefix = step.kind if counts[step.kind] == 1 else f"{step.kind}{counts[step.kind]}"
        # Under whole-body control a pick followed by a place stows on the way to the zone.
        stow_driving = (ctx.task_space and step.kind == "pick" and k + 1 < len(steps)
                        and steps[k + 1].kind == "place")
        after_pick = k > 0 and steps[k - 1].kind == "pick"
        seq.extend(_states_of(step, prefix, ctx, stow_driving, after_pick))
    # Chain: each state's success events lead to the next state.
    for k, state in enumerate(seq):
        nxt = seq[k + 1].name if k + 1 < len(seq) else DONE
        for event in ("ok", "planned", "arrived", "done", "grasped", "released"):
            state.transitions.setdefault(event, nxt)
    return StateMachine.of(seq)


def _states_of(step: Step, p: str, ctx: TaskContext, stow_driving: bool = False,
               after_pick: bool = False) -> list[TaskState]:
    if step.kind == "pick":
        return _pick_states(step, p, ctx, stow_driving)
    if step.kind == "place":
        return _place_states(step, p, ctx.task_space and after_pick)
    if step.kind == "gripper_path":
        a = step.args
        return [FollowGripperPath(f"{p}/follow", {}, a["segments"], a.get("speed", 0.2),
                                  a.get("ramp", 1.0))]
    if step.kind == "go_to":
        pose = np.array(step.args["pose"])
        return [PlanBase(f"{p}/plan_base", {}, lambda ctx: pose),
                Navigate(f"{p}/navigate", {"replan": f"{p}/plan_base"})]
    states = []
    if "torso" in step.args:
        height = float(step.args["torso"])
        states.append(MoveJoints(f"{p}/raise_torso", {},
                                 lambda ctx: {ctx.robot.groups["torso"].joints[0]: height}))
    return [*states, _reach_state(step, p)]


def _pick_states(step: Step, p: str, ctx: TaskContext, stow_driving: bool = False
                 ) -> list[TaskState]:
    """The pick's states; ``stow_driving``: no stow state (the next place's drive stows)."""
    name = step.args["object"]
    effort = step.args.get("effort", ctx.scenario.control.grasp_effort)
    if effort is None:  # the gripper's own limit (robot.yaml gripper.max_effort)
        effort = ctx.robot.gripper.max_effort if ctx.robot.gripper is not None else 0.0

    def seen(ctx: TaskContext) -> WorldObject:
        """The object as perceived (its pose from the last look)."""
        return replace(ctx.world.objects[name], T_world_object=ctx.object_pose(name))

    def shelf_of(ctx: TaskContext):
        p = ctx.object_pose(name).translation[:2]
        return next((s for s in ctx.world.shelves.values() if s.contains_xy(p)), None)

    def approach_dir(ctx: TaskContext) -> np.ndarray:
        shelf = shelf_of(ctx)
        if shelf is not None:  # into the shelf, turned by the approach yaw of a replacement
            a = shelf.yaw + np.pi + ctx.approach_yaw
            return np.array([np.cos(a), np.sin(a)])
        p_obj = ctx.object_pose(name).translation[:2]
        d = p_obj - ctx.base_pose()[:2]
        return d / np.linalg.norm(d)

    def standoff(ctx: TaskContext) -> np.ndarray:
        ctx.perceive(name)  # a fresh look whenever the route to the object is planned
        obj = seen(ctx)
        shelf = shelf_of(ctx)
        clearance = ctx.inflation + STANDOFF_CLEARANCE
        if shelf is not None:
            pose = targets.shelf_standoff(shelf, obj, ctx.manipulation.reach_distance, clearance,
                                          ctx.approach_yaw)
            along = np.array([-np.sin(shelf.yaw), np.cos(shelf.yaw)])  # the shelf's local +y
            pose[:2] += ctx.placement_shift * along
            return pose
        n = -approach_dir(ctx)
        p = obj.T_world_object.translation[:2] + n * ctx.manipulation.reach_distance
        return np.array([p[0], p[1], np.arctan2(-n[1], -n[0])])

    def grasp_at(ctx: TaskContext) -> pin.SE3:
        """The grasp pose at the object believed (:func:`targets.grasp_point`)."""
        d = approach_dir(ctx)
        obj = replace(ctx.world.objects[name], T_world_object=ctx.object_pose(name))
        spec = ctx.robot.gripper  # (a plan alone has no gripper controller)
        reach = 0.5 * spec.pad_size[0] if spec is not None else 0.0  # the centre on the pads
        p = targets.grasp_point(obj, d, palm_front(ctx.robot), reach)
        return targets.grasp_frame(p, d)

    def T_grasp(ctx: TaskContext) -> pin.SE3:
        if name in ctx.look_again:  # after a miss: look again from the pre-grasp pose
            ctx.look_again.discard(name)
            ctx.perceive(name)
        return grasp_at(ctx)

    def T_pre(ctx: TaskContext) -> pin.SE3:
        return targets.offset(T_grasp(ctx), [-ctx.manipulation.pre_grasp_distance, 0.0, 0.0])

    def T_lift(ctx: TaskContext) -> pin.SE3:
        return targets.lifted(ctx.T_world(ctx.robot.end_effector), ctx.manipulation.lift_height)

    def T_retreat(ctx: TaskContext) -> pin.SE3:
        back = ctx.manipulation.retreat_distance
        return targets.offset(ctx.T_world(ctx.robot.end_effector), [-back, 0.0, 0.0])

    def torso_height(ctx: TaskContext) -> dict[str, float]:
        return _torso_height(ctx, ctx.object_pose(name).translation[2])

    auto = step.args.get("base_placement", "auto") == "auto"

    def base_goal(ctx: TaskContext) -> np.ndarray:
        """The standoff, or the base placement (``auto``) of the current approach direction,
        else of the other approach directions into a shelf (``APPROACH_YAWS``)."""
        if not auto:
            return standoff(ctx)
        ctx.perceive(name)  # a fresh look whenever the route to the object is planned
        yaws = [ctx.approach_yaw]
        if shelf_of(ctx) is not None:
            yaws += [y for y in (0.0, *APPROACH_YAWS) if y != ctx.approach_yaw]
        first: NoPlacementError | None = None
        for yaw in yaws:
            ctx.approach_yaw = yaw
            T = grasp_at(ctx)
            try:
                pose = base_placement.pick_placement(ctx, T)
            except NoPlacementError as exc:
                first = first or exc
                continue
            if first is not None:
                ctx.note(ctx.state.t, f"approaching turned {yaw:+.2f} rad from the shelf's "
                                      f"normal: {first}")
            return pose
        assert first is not None
        raise first

    def pre_grasp_goal(ctx: TaskContext) -> dict[str, float] | str:
        """Torso and arm at the pre-grasp (planned while the base drives there)."""
        return _pre_goal(ctx, T_pre(ctx), "pre-grasp", torso_height, auto)

    if "on_the_move" in step.args:  # the base rolls past the shelf during the grasp
        move = step.args["on_the_move"]
        the_pass = Pass(f"{p}/pass", {}, T_pre, move["speed"], move["past"])
        return [
            MoveJoints(f"{p}/raise_torso", {}, torso_height),
            MoveToPose(f"{p}/pre_grasp", {"retry": f"{p}/pre_grasp"},
                       lambda ctx: on_the_move.side_pose(ctx, T_pre(ctx), the_pass.speed,
                                                         the_pass.lead(ctx)),
                       "side_pre_grasp", gripper_open=True),
            the_pass,
            MoveStraight(f"{p}/approach", {}, T_grasp, "grasp", hold=Grasp.CLOSE_TIME),
            Grasp(f"{p}/grasp", {}, name, effort, regrasp_tries=0),  # no going back: the
            MoveStraight(f"{p}/lift", {}, T_lift, "lift"),              # base has moved on
            MoveStraight(f"{p}/retreat", {}, T_retreat, "retreat"),
            FinishPass(f"{p}/finish_pass", {}),
            Stow(f"{p}/stow", {"retry": f"{p}/stow"}),
        ]
    stow = [] if stow_driving else [
        Stow(f"{p}/stow", {"retry": f"{p}/stow"})]
    return [
        PlanBase(f"{p}/plan_base", {}, base_goal, arm_end=pre_grasp_goal),
        Navigate(f"{p}/navigate", {"replan": f"{p}/plan_base"}),
        MoveJoints(f"{p}/raise_torso", {}, base_placement.posture if auto else torso_height),
        MoveToPose(f"{p}/pre_grasp", {"retry": f"{p}/pre_grasp", "replace": f"{p}/plan_base"},
                   T_pre, "pre_grasp", gripper_open=True, replace_base=True,
                   seed_fn=base_placement.arm_seed if auto else None),
        MoveStraight(f"{p}/approach", {"replace": f"{p}/plan_base"}, T_grasp, "grasp",
                     replace_base=True, guard=name),
        Grasp(f"{p}/grasp", {"regrasp": f"{p}/back_off", "grasped": f"{p}/lift"}, name, effort),
        # After a miss: back out along the approach to its start, then look again. The
        # fingers closed on nothing where the object was believed to be: the gripper's parts
        # are not checked against the objects (it retraces the approach that was).
        MoveStraight(f"{p}/back_off", {"done": f"{p}/pre_grasp"},
                     lambda ctx: ctx.targets["pre_grasp"], "back_off",
                     kinds=tuple(k for k in KINDS if k != "grip")),
        MoveStraight(f"{p}/lift", {}, T_lift, "lift"),
        MoveStraight(f"{p}/retreat", {}, T_retreat, "retreat"),
        *stow,
    ]


def _torso_height(ctx: TaskContext, z: float) -> dict[str, float]:
    """The torso lift (``base_placement: standoff``) that puts the shoulder (the arm's second
    joint) the robot's ``shoulder_above_object`` above a gripper target at height z [m]: a
    comfortable, elbow-up horizontal reach. The torso is prismatic along z, so the shoulder
    rises one for one with it."""
    robot = ctx.robot
    torso = ctx.torso_joint
    if torso is None:
        return {}
    lo, hi = robot.position_limits
    i = robot.joint_q(torso).start
    q0 = robot.neutral()
    q0[i] = 0.0
    shoulder = Configuration(robot, q0).data.oMi[robot.joint_id(robot.groups["arm"].joints[1])]
    lift = z + ctx.manipulation.shoulder_above_object - shoulder.translation[2]
    return {torso: float(np.clip(lift, lo[i] + 0.02, hi[i] - 0.01))}


def _pre_goal(ctx: TaskContext, T_world_pre: pin.SE3, label: str, torso_height, auto: bool
              ) -> dict[str, float] | str:
    """Torso and arm at a pre-grasp or pre-place pose from the base's goal (planned while the
    base drives there): the torso of the placement (``auto``, the IK seeded with its arm) or
    ``torso_height(ctx)``; or why there is no answer."""
    if auto:
        torso = base_placement.posture(ctx, torso_only=True)
        seed = base_placement.arm_seed(ctx)
    else:
        torso, seed = torso_height(ctx), None
    result = ctx.solve_ik(T_world_pre, q_seed_chain=seed, torso=next(iter(torso.values()), None))
    if not result.success:
        return f"no collision-free {label} answer from the goal pose yet"
    return {**torso, **ctx.chain_goal(result.q)}


def _stow_pose(ctx: TaskContext, lower: float = 0.0) -> pin.SE3:
    """Carry pose: the gripper level at the robot's ``p_base_stow`` in base_link, raised with
    the torso lift (for Fetch about as close in as the arm folds with a level gripper), and
    ``lower`` [m] below that."""
    x, y, yaw = ctx.base_ref.pose_final
    T_world_base = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.array([x, y, 0.0]))
    torso = (ctx.arm_ref.q_final[ctx.arm_joints.index(ctx.torso_joint)]
             if ctx.torso_joint is not None else 0.0)
    p_base_stow = np.array(ctx.manipulation.p_base_stow) + np.array([0.0, 0.0, torso - lower])
    return T_world_base * pin.SE3(np.eye(3), p_base_stow)


STOW_LOWER = (0.0, 0.1, 0.2)  # [m] the stow pose lowered when a part blocks it (Stow)
# [m] the stow poses a drive that collides with the arm as it is tries (_clear_drive): the stow,
# raised (a held object over a bin's wall at the drive's end), lowered (under a board)
DRIVE_STOW_LOWER = (0.0, -0.1, -0.2, 0.1, 0.2)


class Stow(MoveToPose):
    """The carry pose (:func:`_stow_pose`); when a part of the world blocks it (a held object
    against the board above, the base still close to a low board's shelf), the same lowered
    by ``STOW_LOWER`` before new IK seeds are tried."""

    def __init__(self, name, transitions):
        super().__init__(name, transitions, _stow_pose, "stow")

    def plan(self, ctx: TaskContext, t: float) -> str | None:
        """The first of the stow poses (STOW_LOWER) with a collision-free motion to it."""
        first = None
        for lower in STOW_LOWER:
            self.target_fn = lambda ctx, lower=lower: _stow_pose(ctx, lower)
            problem = super().plan(ctx, t)
            if problem is None:
                if lower > 0.0:
                    ctx.note(t, f"{self.name}: {first}; stowing {lower:.2f} m lower")
                return None
            if "blocks the" not in problem:
                return problem
            first = first or problem
        return first


def _ik_goal(ctx: TaskContext, T_world_target: pin.SE3, label: str) -> dict[str, float] | str:
    """The arm chain's IK answer for a target from the base's goal pose, or why none."""
    result = ctx.solve_ik(T_world_target)
    if not result.success:
        return f"no collision-free {label} answer from the goal pose"
    return ctx.chain_goal(result.q)


def _place_states(step: Step, p: str, stow_driving: bool = False) -> list[TaskState]:
    """The place's states; ``stow_driving``: the drive to the zone starts with the stow (the
    pick before had none)."""
    zone_name = step.args["zone"]

    def standoff(ctx: TaskContext) -> np.ndarray:
        zone = ctx.world.zones[zone_name]
        return targets.zone_standoff(zone, ctx.grid_inflated(), ctx.base_pose(),
                                     ctx.manipulation.reach_distance,
                                     ctx.inflation + STANDOFF_CLEARANCE)

    def p_place(ctx: TaskContext) -> np.ndarray:
        """Where the gripper releases: above the zone's centre, the held object's bottom
        PLACE_CLEARANCE [m] above the walls."""
        zone = ctx.world.zones[zone_name]
        obj = ctx.world.objects[ctx.held] if ctx.held else None
        half = obj.half_height if obj is not None else 0.05
        z = zone.center[2] + zone.wall_height + PLACE_CLEARANCE + half
        return np.array([zone.center[0], zone.center[1], z])

    auto = step.args.get("base_placement", "auto") == "auto"

    def base_goal(ctx: TaskContext) -> np.ndarray:
        if not auto:
            return standoff(ctx)
        d = np.asarray(ctx.world.zones[zone_name].center[:2]) - ctx.base_pose()[:2]
        return base_placement.place_placement(ctx, targets.grasp_frame(p_place(ctx), d))

    def T_place(ctx: TaskContext) -> pin.SE3:
        d = p_place(ctx)[:2] - ctx.base_ref.pose_final[:2]
        return targets.grasp_frame(p_place(ctx), d)


    def T_above_pre(ctx: TaskContext) -> pin.SE3:
        return targets.offset(T_place(ctx), [-ctx.manipulation.pre_grasp_distance, 0.0, 0.0])

    def T_back(ctx: TaskContext) -> pin.SE3:
        back = ctx.manipulation.place_retreat_distance
        return targets.offset(ctx.T_world(ctx.robot.end_effector), [-back, 0.0, 0.0])

    def tuck(ctx: TaskContext) -> dict[str, float]:
        return dict(ctx.robot.poses["tuck"])

    def stow_goal(ctx: TaskContext) -> dict[str, float] | str:
        return _ik_goal(ctx, _stow_pose(ctx), "stow")

    def pre_place_goal(ctx: TaskContext) -> dict[str, float] | str:
        """The pre-place: with ``auto`` the placement's torso and arm, else with the torso
        as low as it allows, from the tuck's height up in TORSO_STEP steps to where it is
        (less left for the tuck after the release)."""
        if auto:
            return _pre_goal(ctx, T_above_pre(ctx), "pre-place", lambda ctx: {}, auto)
        torso = ctx.torso_joint
        if torso is not None and torso in ctx.robot.poses.get("tuck", {}):
            now = float(ctx.arm_ref.q_final[ctx.arm_joints.index(torso)])
            for h in np.arange(ctx.robot.poses["tuck"][torso], now, TORSO_STEP):
                result = ctx.solve_ik(T_above_pre(ctx), torso=float(h))
                if result.success:
                    return {torso: float(h), **ctx.chain_goal(result.q)}
        return _ik_goal(ctx, T_above_pre(ctx), "pre-place")

    return [
        PlanBase(f"{p}/plan_base", {}, base_goal, arm_start=stow_goal if stow_driving else None,
                 arm_end=pre_place_goal),
        Navigate(f"{p}/navigate", {"replan": f"{p}/plan_base"}),
        MoveJoints(f"{p}/raise_torso", {}, base_placement.posture if auto else lambda ctx: {}),
        MoveToPose(f"{p}/pre_place", {"retry": f"{p}/pre_place"}, T_above_pre, "pre_place",
                   seed_fn=base_placement.arm_seed if auto else None),
        MoveStraight(f"{p}/place", {}, T_place, "place"),
        Release(f"{p}/release", {}, zone_name),
        MoveStraight(f"{p}/retreat", {}, T_back, "retreat_place"),
        MoveJoints(f"{p}/tuck", {}, tuck),
    ]


def _reach_state(step: Step, p: str) -> TaskState:
    if "named" in step.args:
        pose_name = step.args["named"]
        return MoveJoints(f"{p}/reach", {}, lambda ctx: dict(ctx.robot.poses[pose_name]))
    x, y, z, roll, pitch, yaw = step.args["pose"]
    T = pin.SE3(pin.utils.rpyToMatrix(roll, pitch, yaw), np.array([x, y, z]))
    return MoveToPose(f"{p}/reach", {"retry": f"{p}/reach"}, lambda ctx: T, f"{p}_target")
