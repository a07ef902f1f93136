"""The pick-and-place task as states of the generic state machine.

A scenario's task is a list of steps; each becomes a run of states, named ``<step>/<state>``
(``pick/grasp``, ``place/release``, ...; a repeated step kind gets its index: ``pick2/...``):

    check_status
    pick:  plan_base -> navigate -> raise_torso -> pre_grasp -> approach -> grasp -> lift
           -> retreat -> stow
    place: plan_base -> navigate -> place -> release -> retreat -> tuck
    go_to: plan_base -> navigate
    reach: [raise_torso ->] reach
    done

Every state asks the planners for a plan and hands it to the controllers through the switchable
references of :mod:`wbc.task.references`; the controllers and the simulator run underneath at
their own rates. Failures go to a recovery where one makes sense:

* no IK solution -> the same state again with a new random IK seed (3 tries);
* the base left its path (or stopped far from its goal) -> plan the base again with a larger
  inflation (2 tries);
* the fingers closed on nothing -> open, back to the pre-grasp and grasp again (1 try);

and otherwise to FAILED with the reason (an unreachable object, a slip, no path...).

Geometry (see :mod:`wbc.task.targets`): the base pose in front of a shelf is computed from the
object's pose (a standoff along the shelf's open side), the grasp frame from the approach
direction; nothing of it is written in the scenario.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from wbc.control.gripper import GripperController, grasp_check
from wbc.ik import solve as ik_solve
from wbc.planning.astar import NoPathError, plan_world
from wbc.planning.base_path import build_path, time_parameterise
from wbc.planning.grid import OccupancyGrid
from wbc.planning.quintic import JointTrajectory
from wbc.robot import Robot
from wbc.scenario import Scenario, Step
from wbc.sim.world import World
from wbc.task import targets
from wbc.task.fsm import DONE, State, StateMachine
from wbc.task.references import BaseReference, JointReference

PRE_GRASP_DISTANCE = 0.15  # [m] back from the grasp along the approach axis
LIFT_HEIGHT = 0.05  # [m]
RETREAT_DISTANCE = 0.15  # [m] back out of the shelf (the arm folds no closer at board height)
REACH_DISTANCE = 0.72  # [m] horizontal distance base -> object the standoff aims for
STANDOFF_CLEARANCE = 0.08  # [m] on top of the inflated footprint, base to shelf face
PLACE_CLEARANCE = 0.05  # [m] object bottom above a bin's walls when released
CARTESIAN_WAYPOINTS = 8  # IK points along a straight gripper motion
CARTESIAN_SCALE = 0.35  # slow-down of straight gripper motions
JOINT_SCALE = 0.8  # slow-down of free joint motions
SETTLE_TIME = 0.25  # [s] after a trajectory ends before a motion counts as done
MOTION_TOLERANCE = 0.02  # [rad | m] arm joint error at which a motion counts as done
MOTION_GRACE = 3.0  # [s] after the end: give up waiting for the tolerance
BASE_POS_TOLERANCE = 0.03  # [m]
BASE_YAW_TOLERANCE = 0.05  # [rad]
OFF_TRACK = 0.20  # [m] base distance from its reference that triggers a replan
IK_TRIES = 3
IK_ITERATIONS = 4000  # per IK call (about 20 ms); the answer does not depend on wall time
IK_TIMEOUT = 10.0  # [s] a safety net only
REPLAN_TRIES = 2
REGRASP_TRIES = 1
INFLATION_STEP = 0.05  # [m] extra inflation per replan


@dataclass
class TaskContext:
    """Everything the states share: the robot, the world, the plans and the references.

    Attributes:
        arm_joints: Joints the arm controller tracks (torso + arm + head).
        arm_ref, base_ref: The switchable references the controllers follow.
        gripper: The gripper's command interface.
        grid: The world's occupancy grid (not inflated).
        state: The latest simulated state (updated by the runner).
        fsm: The machine (for ``fail``).
        attach, detach, sim_contact: Hooks into the simulated world, bound by the runner.
        base_plans: Every planned base trajectory (for plots and playback).
        targets: Gripper target frames (name -> T_world_target), for playback.
        held: Name of the object in the gripper, or None.
        events: Notable moments (t, text), for the report.
    """

    robot: Robot
    scenario: Scenario
    world: World
    grid: OccupancyGrid
    arm_joints: tuple[str, ...]
    arm_ref: JointReference
    base_ref: BaseReference
    gripper: GripperController | None
    rng: np.random.Generator
    state: object = None
    fsm: StateMachine | None = None
    attach: Callable[[str], None] | None = None  # start holding an object (runner binds it)
    detach: Callable[[], str | None] | None = None  # let go; returns the object's name
    sim_contact: Callable[[str], bool] | None = None  # do the pads touch this object?
    base_plans: list = field(default_factory=list)
    astar_results: list = field(default_factory=list)
    targets: dict = field(default_factory=dict)
    held: str | None = None
    events: list = field(default_factory=list)
    inflation_extra: float = 0.0
    _grid_inflated: OccupancyGrid | None = None
    _inflated_for: float | None = None

    def __post_init__(self) -> None:
        self.data = self.robot.model.createData()

    @property
    def torso_joint(self) -> str:
        """The torso's lift joint (the ``torso`` group's only joint)."""
        return self.robot.groups["torso"].joints[0]

    # -------------------------------------------------------------- shared helpers
    def fail(self, reason: str) -> str:
        return self.fsm.fail(reason)

    def note(self, t: float, text: str) -> None:
        self.events.append((round(float(t), 4), text))

    @property
    def inflation(self) -> float:
        """Inflation radius [m]: the footprint radius + the planner margin + replan extras."""
        return (self.robot.base.footprint_radius + self.scenario.planner.inflation
                + self.inflation_extra)

    def grid_inflated(self) -> OccupancyGrid:
        if self._inflated_for != self.inflation:
            self._grid_inflated = self.grid.inflate(self.inflation)
            self._inflated_for = self.inflation
        return self._grid_inflated

    def q(self) -> np.ndarray:
        return self.state.q

    def base_pose(self) -> np.ndarray:
        return self.robot.base_pose(self.state.q)

    def T_world(self, frame: str) -> pin.SE3:
        return self.robot.frame_placement(self.state.q, frame)

    def arm_positions(self, q: np.ndarray | None = None) -> np.ndarray:
        q = self.state.q if q is None else q
        return np.array([self.robot.get_joint(q, j) for j in self.arm_joints])

    def arm_limits(self, scale: float) -> tuple[np.ndarray, np.ndarray]:
        """Velocity and acceleration limits of the arm joints [rad/s, rad/s^2 | m/s, m/s^2]."""
        v = np.array([self.robot.velocity_limit[self.robot.joint_v(j).start]
                      for j in self.arm_joints])
        return scale * v, scale * 2.0 * v  # reach full speed in about half a second

    def move_joints(self, t: float, goal: dict[str, float], scale: float = JOINT_SCALE) -> None:
        """Quintic from the reference's end to the goal (joints by name; others stay)."""
        q0 = self.arm_ref.q_final
        q1 = q0.copy()
        for k, j in enumerate(self.arm_joints):
            if j in goal:
                q1[k] = _unwrap_like(goal[j], q0[k]) if self.robot.is_continuous(j) else goal[j]
        v_max, a_max = self.arm_limits(scale)
        self.arm_ref.set(JointTrajectory.quintic(self.arm_joints, q0, q1, v_max, a_max, t0=t))

    def move_through(self, t: float, waypoints: list[np.ndarray], scale: float) -> None:
        """Piecewise quintic through arm-joint waypoints (first = the reference's end)."""
        v_max, a_max = self.arm_limits(scale)
        pts = [self.arm_ref.q_final] + [np.asarray(w) for w in waypoints]
        self.arm_ref.set(JointTrajectory.through(self.arm_joints, np.array(pts), v_max, a_max,
                                                 t0=t))

    def chain_goal(self, q_chain: np.ndarray) -> dict[str, float]:
        return dict(zip(self.robot.groups["arm"].joints, q_chain, strict=True))

    def solve_ik(self, T_world_target: pin.SE3, q_seed_chain: np.ndarray | None = None,
                 random_seed: bool = False):
        """IK of the arm chain (arm_base -> end effector) for a world target, with the base and
        torso where the references will hold them. Bounded by iterations, not wall time, so a
        run stays a pure function of (scenario, seed)."""
        robot = self.robot
        q_plan = robot.set_group_positions(self.state.q, "torso",
                                           [self._final_of(self.torso_joint)])
        x, y, yaw = self.base_ref.pose_final
        q_plan = robot.with_base_pose(q_plan, x, y, yaw)
        T_world_base = robot.frame_placement(q_plan, robot.arm_base)
        T_base_target = T_world_base.inverse() * T_world_target
        if q_seed_chain is None:
            q_seed_chain = np.array([self._final_of(j) for j in robot.groups["arm"].joints])
        if random_seed:
            lo, hi = robot.position_limits
            idx = robot.groups["arm"].idx_q
            lo_c = np.where(np.isfinite(lo[idx]), lo[idx], -np.pi)
            hi_c = np.where(np.isfinite(hi[idx]), hi[idx], np.pi)
            q_seed_chain = self.rng.uniform(lo_c, hi_c)
        return ik_solve(robot, robot.arm_base, robot.end_effector, T_base_target,
                        q_seed=q_seed_chain, timeout=IK_TIMEOUT, mode="speed",
                        seed=int(self.rng.integers(2**31)), max_iterations=IK_ITERATIONS)

    def _final_of(self, joint: str) -> float:
        return float(self.arm_ref.q_final[self.arm_joints.index(joint)])

    def cartesian_path(self, T_a: pin.SE3, T_b: pin.SE3) -> list[np.ndarray] | str:
        """Arm waypoints (arm-joint vectors) along the straight line T_a -> T_b, or a reason."""
        waypoints, seed = [], None
        for s in np.linspace(0.0, 1.0, CARTESIAN_WAYPOINTS + 1)[1:]:
            T = pin.SE3(T_a.rotation, (1 - s) * T_a.translation + s * T_b.translation)
            result = self.solve_ik(T, q_seed_chain=seed)
            if not result.success:
                return (f"no IK solution along the straight line at s = {s:.2f} "
                        f"(position error {result.error_pos_m:.3f} m)")
            if seed is not None and np.max(np.abs(result.q - seed)) > 0.5:
                return "the straight-line motion needs a joint flip (IK branch change)"
            seed = result.q
            goal = self.chain_goal(result.q)
            q_prev = waypoints[-1] if waypoints else self.arm_ref.q_final
            w = np.array(q_prev, dtype=float)
            for k, j in enumerate(self.arm_joints):
                if j in goal:
                    w[k] = _unwrap_like(goal[j], q_prev[k]) if self.robot.is_continuous(j) \
                        else goal[j]
            waypoints.append(w)
        return waypoints

    def arm_error(self) -> float:
        """Largest |reference - measured| over the arm joints (wrapped for continuous)."""
        q_ref = self.arm_ref.q_final
        q = self.arm_positions()
        d = q_ref - q
        d = np.where([self.robot.is_continuous(j) for j in self.arm_joints],
                     (d + np.pi) % (2 * np.pi) - np.pi, d)
        return float(np.max(np.abs(d)))


def _unwrap_like(angle: float, near: float) -> float:
    """The angle + 2 pi k closest to ``near``."""
    return float(near + (angle - near + np.pi) % (2 * np.pi) - np.pi)


# ==================================================================== states
class CheckStatus(State):
    """The robot is sane (finite state, every joint within its limits) and the gripper empty.
    (The task's objects and zones were checked when the scenario was validated.)"""

    def update(self, ctx: TaskContext, t: float) -> str | None:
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


class PlanBase(State):
    """A* on the inflated grid to a goal pose, then a drivable, time-parameterised path."""

    def __init__(self, name, transitions, goal_fn):
        super().__init__(name, transitions)
        self.goal_fn = goal_fn

    def update(self, ctx: TaskContext, t: float) -> str | None:
        try:
            goal = self.goal_fn(ctx)
        except ValueError as exc:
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
        path = build_path(grid, tuple(start), tuple(goal), result.path_world)
        traj = time_parameterise(path, ctx.robot.base.limits, t0=t)
        ctx.base_ref.set(traj)
        ctx.base_plans.append(traj)
        ctx.astar_results.append(result)
        ctx.note(t, f"base route planned: {result.cost_m:.2f} m, {traj.duration:.1f} s, "
                    f"{result.nodes_expanded} nodes expanded")
        return "planned"


class Navigate(State):
    """Follow the base trajectory; done when it has ended and the base is at its goal."""

    def __init__(self, name, transitions):
        super().__init__(name, transitions)
        self.replans = 0

    def update(self, ctx: TaskContext, t: float) -> str | None:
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
        if t < ctx.base_ref.t_end + SETTLE_TIME:
            return None
        goal = ctx.base_ref.pose_final
        d_pos = float(np.hypot(*(pose[:2] - goal[:2])))
        d_yaw = abs((pose[2] - goal[2] + np.pi) % (2 * np.pi) - np.pi)
        if d_pos <= BASE_POS_TOLERANCE and d_yaw <= BASE_YAW_TOLERANCE:
            ctx.base_ref.hold(goal)
            return "arrived"
        if t > ctx.base_ref.t_end + MOTION_GRACE:
            return ctx.fail(f"{self.name}: the base stopped {d_pos:.3f} m / {d_yaw:.3f} rad "
                            f"from its goal")
        return None


class ArmMotion(State):
    """Plan an arm motion on entry (``plan(ctx, t)`` returns None or a failure reason); done
    when the reference has ended and the joints are within tolerance."""

    retry_ik = False

    def __init__(self, name, transitions, timeout=None):
        super().__init__(name, transitions, timeout)
        self.tries = 0
        self.problem: str | None = None

    def plan(self, ctx: TaskContext, t: float) -> str | None:
        raise NotImplementedError

    def enter(self, ctx: TaskContext, t: float) -> None:
        self.problem = self.plan(ctx, t)

    def update(self, ctx: TaskContext, t: float) -> str | None:
        if self.problem is not None:
            if self.retry_ik and self.tries < IK_TRIES:
                self.tries += 1
                ctx.note(t, f"{self.name}: {self.problem}; retrying with a new IK seed")
                return "retry"
            return ctx.fail(f"{self.name}: {self.problem}")
        if t < ctx.arm_ref.t_end + SETTLE_TIME:
            return None
        err = ctx.arm_error()
        if err <= MOTION_TOLERANCE:
            return "done"
        if t > ctx.arm_ref.t_end + MOTION_GRACE:
            return ctx.fail(f"{self.name}: the arm stayed {err:.3f} rad from its goal")
        return None


class MoveToPose(ArmMotion):
    """Free joint motion (IK, then a quintic) to a world gripper pose from ``target_fn``."""

    retry_ik = True

    def __init__(self, name, transitions, target_fn, label: str, gripper_open: bool = False):
        super().__init__(name, transitions)
        self.target_fn, self.label, self.gripper_open = target_fn, label, gripper_open

    def plan(self, ctx: TaskContext, t: float) -> str | None:
        T = self.target_fn(ctx)
        ctx.targets[self.label] = T
        result = ctx.solve_ik(T, random_seed=self.tries > 0)
        if not result.success:
            return (f"no IK solution for the {self.label} pose (best position error "
                    f"{result.error_pos_m:.3f} m, rotation {result.error_rot_rad:.3f} rad)")
        if self.gripper_open and ctx.gripper is not None:
            ctx.gripper.open()
        ctx.move_joints(t, ctx.chain_goal(result.q))
        return None


class MoveStraight(ArmMotion):
    """Straight-line gripper motion from its current target to ``target_fn`` (IK waypoints)."""

    def __init__(self, name, transitions, target_fn, label: str):
        super().__init__(name, transitions)
        self.target_fn, self.label = target_fn, label

    def plan(self, ctx: TaskContext, t: float) -> str | None:
        T_a = ctx.T_world(ctx.robot.end_effector)
        T_b = self.target_fn(ctx)
        ctx.targets[self.label] = T_b
        waypoints = ctx.cartesian_path(T_a, T_b)
        if isinstance(waypoints, str):
            return waypoints
        ctx.move_through(t, waypoints, CARTESIAN_SCALE)
        return None


class MoveJoints(ArmMotion):
    """Joint motion to named joint positions from ``goal_fn``."""

    def __init__(self, name, transitions, goal_fn):
        super().__init__(name, transitions)
        self.goal_fn = goal_fn

    def plan(self, ctx: TaskContext, t: float) -> str | None:
        ctx.move_joints(t, self.goal_fn(ctx))
        return None


class Grasp(State):
    """Close the gripper with the step's effort; check the fingers touch the object and that
    friction holds its weight (2 mu F >= margin m g)."""

    CLOSE_TIME = 1.5  # [s] at most to close

    def __init__(self, name, transitions, obj_name: str, effort: float):
        super().__init__(name, transitions)
        self.obj_name, self.effort = obj_name, effort
        self.regrasps = 0

    def enter(self, ctx: TaskContext, t: float) -> None:
        ctx.gripper.close(self.effort)
        self.t0 = t

    def update(self, ctx: TaskContext, t: float) -> str | None:
        q, v = ctx.state.q, ctx.state.v
        finger_speed = float(np.max(np.abs(v[ctx.gripper.idx_v])))
        if t - self.t0 < 0.2 or (finger_speed > 1e-3 and t - self.t0 < self.CLOSE_TIME):
            return None
        obj = ctx.world.objects[self.obj_name]
        width = obj.width_across(ctx.T_world(ctx.robot.end_effector).rotation[:, 1])
        gap = ctx.gripper.gap(q)
        if gap < width - 0.004 or not ctx.sim_contact(self.obj_name):
            if self.regrasps < REGRASP_TRIES:
                self.regrasps += 1
                ctx.gripper.open()
                ctx.note(t, f"grasp missed {self.obj_name!r} (gap {gap:.3f} m): re-grasping")
                return "regrasp"
            return ctx.fail(f"{self.name}: the fingers closed on nothing (gap {gap:.3f} m, "
                            f"object {width:.3f} m wide)")
        check = grasp_check(obj, ctx.gripper.squeeze_force())
        if not check.holds:
            return ctx.fail(check.reason)
        ctx.attach(self.obj_name)
        ctx.note(t, f"grasped {self.obj_name!r}: friction {check.friction_force:.1f} N for "
                    f"{check.required_force:.1f} N needed")
        return "grasped"


class Release(State):
    """Open the gripper; the object drops onto the surface below it."""

    def enter(self, ctx: TaskContext, t: float) -> None:
        ctx.gripper.open()
        self.t0 = t

    def update(self, ctx: TaskContext, t: float) -> str | None:
        if ctx.held is not None:
            obj = ctx.world.objects[ctx.held]
            width = obj.width_across(ctx.T_world(ctx.robot.end_effector).rotation[:, 1])
            if ctx.gripper.gap(ctx.state.q) > width + 0.01:
                name = ctx.detach()
                ctx.note(t, f"released {name!r} into zone {ctx.world.zone_of(name)!r}")
        if ctx.held is None and not ctx.world.falling and t - self.t0 > 0.5:
            return "released"
        if t - self.t0 > 3.0:
            return ctx.fail(f"{self.name}: the gripper did not open")
        return None


# ==================================================================== the machine
def build_task(ctx: TaskContext) -> StateMachine:
    """States of the scenario's task steps, chained by their transitions."""
    seq: list[State] = [CheckStatus("check_status")]
    counts: dict[str, int] = {}
    for step in ctx.scenario.task:
        counts[step.kind] = counts.get(step.kind, 0) + 1
        prefix = step.kind if counts[step.kind] == 1 else f"{step.kind}{counts[step.kind]}"
        seq.extend(_states_of(step, prefix, ctx))
    # Chain: each state's success events lead to the next state.
    for k, state in enumerate(seq):
        nxt = seq[k + 1].name if k + 1 < len(seq) else DONE
        for event in ("ok", "planned", "arrived", "done", "grasped", "released"):
            state.transitions.setdefault(event, nxt)
    return StateMachine.of(seq)


def _states_of(step: Step, p: str, ctx: TaskContext) -> list[State]:
    if step.kind == "pick":
        return _pick_states(step, p, ctx)
    if step.kind == "place":
        return _place_states(step, p)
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


def _pick_states(step: Step, p: str, ctx: TaskContext) -> list[State]:
    name = step.args["object"]
    effort = float(step.args.get("effort", ctx.scenario.control.grasp_effort))

    def shelf_of(ctx: TaskContext):
        obj = ctx.world.objects[name]
        for shelf in ctx.world.shelves.values():
            if shelf.contains_xy(obj.T_world_object.translation[:2]):
                return shelf
        return None

    def approach_dir(ctx: TaskContext) -> np.ndarray:
        shelf = shelf_of(ctx)
        if shelf is not None:
            return -np.array([np.cos(shelf.yaw), np.sin(shelf.yaw)])
        p_obj = ctx.world.objects[name].T_world_object.translation[:2]
        d = p_obj - ctx.base_pose()[:2]
        return d / np.linalg.norm(d)

    def standoff(ctx: TaskContext) -> np.ndarray:
        obj = ctx.world.objects[name]
        shelf = shelf_of(ctx)
        clearance = ctx.inflation + STANDOFF_CLEARANCE
        if shelf is not None:
            return targets.shelf_standoff(shelf, obj, REACH_DISTANCE, clearance)
        n = -approach_dir(ctx)
        p = obj.T_world_object.translation[:2] + n * REACH_DISTANCE
        return np.array([p[0], p[1], np.arctan2(-n[1], -n[0])])

    def T_grasp(ctx: TaskContext) -> pin.SE3:
        return targets.grasp_frame(ctx.world.objects[name].T_world_object.translation,
                                   approach_dir(ctx))

    def T_pre(ctx: TaskContext) -> pin.SE3:
        return targets.offset(T_grasp(ctx), [-PRE_GRASP_DISTANCE, 0.0, 0.0])

    def T_lift(ctx: TaskContext) -> pin.SE3:
        return targets.lifted(ctx.T_world(ctx.robot.end_effector), LIFT_HEIGHT)

    def T_retreat(ctx: TaskContext) -> pin.SE3:
        return targets.offset(ctx.T_world(ctx.robot.end_effector), [-RETREAT_DISTANCE, 0, 0])

    def torso_height(ctx: TaskContext) -> dict[str, float]:
        """The torso lift that puts the shoulder (the arm's second joint) about 0.25 m above the
        object: a comfortable, elbow-up horizontal reach. The torso is prismatic along z, so the
        shoulder rises one for one with it."""
        robot = ctx.robot
        torso = ctx.torso_joint
        z = ctx.world.objects[name].T_world_object.translation[2]
        lo, hi = robot.position_limits
        i = robot.joint_q(torso).start
        q0 = robot.neutral()
        q0[i] = 0.0
        pin.forwardKinematics(robot.model, ctx.data, q0)
        z_shoulder0 = ctx.data.oMi[robot.joint_id(robot.groups["arm"].joints[1])].translation[2]
        return {torso: float(np.clip(z + 0.25 - z_shoulder0, lo[i] + 0.02, hi[i] - 0.01))}

    return [
        PlanBase(f"{p}/plan_base", {}, standoff),
        Navigate(f"{p}/navigate", {"replan": f"{p}/plan_base"}),
        MoveJoints(f"{p}/raise_torso", {}, torso_height),
        MoveToPose(f"{p}/pre_grasp", {"retry": f"{p}/pre_grasp"}, T_pre, "pre_grasp",
                   gripper_open=True),
        MoveStraight(f"{p}/approach", {}, T_grasp, "grasp"),
        Grasp(f"{p}/grasp", {"regrasp": f"{p}/pre_grasp"}, name, effort),
        MoveStraight(f"{p}/lift", {}, T_lift, "lift"),
        MoveStraight(f"{p}/retreat", {}, T_retreat, "retreat"),
        MoveToPose(f"{p}/stow", {"retry": f"{p}/stow"}, _stow_pose, "stow"),
    ]


def _stow_pose(ctx: TaskContext) -> pin.SE3:
    """Carry pose: the gripper level, 0.55 m ahead of the base and 0.19 m below the shoulder
    (about as close in as the arm folds with a level gripper)."""
    x, y, yaw = ctx.base_ref.pose_final
    T_world_base = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, yaw), np.array([x, y, 0.0]))
    torso = ctx.arm_ref.q_final[ctx.arm_joints.index(ctx.torso_joint)]
    p_base = np.array([0.55, 0.0, 0.60 + torso])
    T_base = pin.SE3(np.eye(3), p_base)
    return T_world_base * T_base


def _place_states(step: Step, p: str) -> list[State]:
    zone_name = step.args["zone"]

    def standoff(ctx: TaskContext) -> np.ndarray:
        zone = ctx.world.zones[zone_name]
        return targets.zone_standoff(zone, ctx.grid_inflated(), ctx.base_pose(), REACH_DISTANCE,
                                     ctx.inflation + STANDOFF_CLEARANCE)

    def T_place(ctx: TaskContext) -> pin.SE3:
        zone = ctx.world.zones[zone_name]
        obj = ctx.world.objects[ctx.held] if ctx.held else None
        half = obj.half_height if obj is not None else 0.05
        z = zone.center[2] + zone.wall_height + PLACE_CLEARANCE + half
        d = np.asarray(zone.center[:2]) - ctx.base_ref.pose_final[:2]
        return targets.grasp_frame(np.array([zone.center[0], zone.center[1], z]), d)

    def T_above_pre(ctx: TaskContext) -> pin.SE3:
        return targets.offset(T_place(ctx), [-PRE_GRASP_DISTANCE, 0.0, 0.0])

    def T_back(ctx: TaskContext) -> pin.SE3:
        return targets.offset(ctx.T_world(ctx.robot.end_effector), [-0.2, 0.0, 0.0])

    def tuck(ctx: TaskContext) -> dict[str, float]:
        return dict(ctx.robot.poses["tuck"])

    return [
        PlanBase(f"{p}/plan_base", {}, standoff),
        Navigate(f"{p}/navigate", {"replan": f"{p}/plan_base"}),
        MoveToPose(f"{p}/pre_place", {"retry": f"{p}/pre_place"}, T_above_pre, "pre_place"),
        MoveStraight(f"{p}/place", {}, T_place, "place"),
        Release(f"{p}/release", {}),
        MoveStraight(f"{p}/retreat", {}, T_back, "retreat_place"),
        MoveJoints(f"{p}/tuck", {}, tuck),
    ]


def _reach_state(step: Step, p: str) -> State:
    if "named" in step.args:
        pose_name = step.args["named"]
        return MoveJoints(f"{p}/reach", {}, lambda ctx: dict(ctx.robot.poses[pose_name]))
    x, y, z, roll, pitch, yaw = step.args["pose"]
    T = pin.SE3(pin.utils.rpyToMatrix(roll, pitch, yaw), np.array([x, y, z]))
    return MoveToPose(f"{p}/reach", {"retry": f"{p}/reach"}, lambda ctx: T, f"{p}_target")
