"""The pick-and-place states' recoveries: new IK seeds, replanning with a larger inflation."""

from types import SimpleNamespace

import numpy as np
import pinocchio as pin

from wbc.planning.base_path import turn_trajectory
from wbc.references import BaseReference
from wbc.robot import load_robot
from wbc.task import pick_place as pp


class Ctx(SimpleNamespace):
    def fail(self, reason):
        self.reason = reason
        return "fail"

    def note(self, t, text):
        self.notes.append(text)

    def leave_task_space(self):
        """No task-space path in these tests."""


def test_no_ik_solution_retries_with_new_seeds_then_fails():
    calls = []

    def solve_ik(T, random_seed=False):
        calls.append(random_seed)
        return SimpleNamespace(success=False, error_pos_m=0.3, error_rot_rad=0.1)

    def unreachable_reason(T, result, label):
        return f"the {label} pose is beyond the arm's reach"

    ctx = Ctx(targets={}, solve_ik=solve_ik, notes=[], gripper=None,
              unreachable_reason=unreachable_reason)
    state = pp.MoveToPose("pick/pre_grasp", {"retry": "pick/pre_grasp"},
                          lambda ctx: pin.SE3.Identity(), "pre_grasp")
    events = []
    for _ in range(pp.IK_TRIES + 1):
        state.enter(ctx, 0.0)
        events.append(state.update(ctx, 0.0))
    assert events == ["retry"] * pp.IK_TRIES + ["fail"]
    assert calls == [False] + [True] * pp.IK_TRIES  # the first try uses the current seed
    assert ctx.reason == "pick/pre_grasp: the pre_grasp pose is beyond the arm's reach"
    assert len(ctx.notes) == pp.IK_TRIES


def test_leaving_the_path_replans_with_more_inflation_then_fails():
    ref = BaseReference(np.array([0.0, 0.0, 0.0]))
    pose = np.array([0.0, 0.5, 0.0])  # 0.5 m beside the reference: off track
    ctx = Ctx(base_ref=ref, base_pose=lambda: pose, notes=[], inflation_extra=0.0,
              inflation=0.35)
    state = pp.Navigate("go_to/navigate", {"replan": "go_to/plan_base"})
    events = []
    for _ in range(pp.REPLAN_TRIES + 1):
        ref.hold(np.array([0.0, 0.0, 0.0]))  # the new plan starts where the old one was
        events.append(state.update(ctx, 1.0))
        if events[-1] == "replan":
            assert np.allclose(ref.pose_final, pose)  # the base holds where it is meanwhile
    assert events == ["replan"] * pp.REPLAN_TRIES + ["fail"]
    assert ctx.inflation_extra == pp.REPLAN_TRIES * pp.INFLATION_STEP
    assert "left its path" in ctx.reason


class EndedAtZero(BaseReference):
    """A base reference whose trajectory ended at t = 0 (at rest at its pose)."""

    @property
    def t_end(self):
        return 0.0


def test_navigation_arrives_at_rest_and_holds_the_mean_measured_pose():
    robot = load_robot("fetch")
    ref = EndedAtZero(np.array([1.0, 2.0, 0.5]))
    rng = np.random.default_rng(0)
    poses = [np.array([1.01, 2.0, 0.52]) + rng.normal(0, [0.002, 0.002, 0.01])
             for _ in range(pp.ARRIVAL_SAMPLES)]
    v = np.zeros(robot.nv)
    ctx = Ctx(base_ref=ref, robot=robot, notes=[], state=SimpleNamespace(v=v))
    state = pp.Navigate("n", {})
    state.enter(ctx, 0.0)
    events = []
    dt = 0.01
    for k, pose in enumerate(poses):
        ctx.base_pose = lambda pose=pose: pose
        events.append(state.update(ctx, dt * k))
        if events[-1] is not None:
            break
    # after the settle time, with at least half the window of samples at rest
    first = max(int(np.ceil(pp.SETTLE_TIME / dt - 1e-9)), pp.ARRIVAL_SAMPLES // 2 - 1)
    assert events == [None] * first + ["arrived"]
    held = ref.pose_final
    mean = np.mean(poses[:first + 1], axis=0)
    assert np.allclose(held, mean, atol=1e-12)  # the noise averaged, not one sample
    moving = pp.Navigate("n", {})  # while the base still moves it never arrives
    v[robot.joint_v("base").start] = 0.05
    moving.enter(ctx, 0.0)
    assert all(moving.update(ctx, dt * k) is None for k in range(pp.ARRIVAL_SAMPLES))


def test_a_missed_grasp_looks_again_before_each_regrasp_then_fails():
    obj = SimpleNamespace(width_across=lambda axis: 0.06)
    gripper = SimpleNamespace(idx_v=np.array([0]), close=lambda effort: None,
                              open=lambda: None, gap=lambda q: 0.0, settled=lambda state: True)
    ctx = Ctx(state=SimpleNamespace(q=np.zeros(3), v=np.zeros(3)), gripper=gripper,
              world=SimpleNamespace(objects={"box": obj}), notes=[],
              robot=SimpleNamespace(end_effector="ee"), T_world=lambda f: pin.SE3.Identity(),
              env=SimpleNamespace(in_contact=lambda name: False,
                                  contact_problem=lambda name: "the pads closed on nothing"),
              look_again=set(), require_gripper=lambda: gripper)
    state = pp.Grasp("pick/grasp", {"regrasp": "pick/pre_grasp"}, "box", 60.0)
    events = []
    for _ in range(pp.REGRASP_TRIES + 1):
        state.enter(ctx, 0.0)
        events.append(state.update(ctx, 2.0))  # closed on nothing (gap 0)
    assert events == ["regrasp"] * pp.REGRASP_TRIES + ["fail"]
    assert ctx.look_again == {"box"}  # a fresh look before the next approach
    assert f"failed {pp.REGRASP_TRIES + 1} times: the pads closed on nothing" in ctx.reason


def test_an_arm_that_cannot_reach_its_goal_fails_naming_the_joint():
    ctx = Ctx(arm_ref=SimpleNamespace(t_end=0.0), notes=[],
              arm_error=lambda: (0.31, "shoulder_lift_joint"))
    state = pp.MoveJoints("pick/raise_torso", {}, lambda ctx: {})
    state.problem = None
    assert state.update(ctx, 1.0) is None  # within the grace period: wait
    assert state.update(ctx, pp.MOTION_GRACE + 0.1) == "fail"
    assert "stayed 0.310 rad | m from its goal (worst: shoulder_lift_joint" in ctx.reason


def test_a_blocked_approach_tries_other_base_placements_and_directions_then_fails_naming_it():
    ctx = Ctx(targets={}, notes=[], placement_shift=0.0, placement_tries=0, approach_yaw=0.0,
              task_space=False,
              robot=SimpleNamespace(end_effector="gripper_link"),
              T_world=lambda frame: pin.SE3.Identity())
    blocked = ("no collision-free straight motion to the grasp pose: shelf_a board@0.82 blocks "
               "the gripper_link (3 mm deep at t = 0.50 s)")
    ctx.straight_motion = lambda t, T, speed, label, settle=0.0, kinds=None: blocked
    state = pp.MoveStraight("pick/approach", {"replace": "pick/plan_base"},
                            lambda ctx: pin.SE3.Identity(), "grasp", replace_base=True)
    events, tried = [], []
    for _ in range(len(pp.REPLACEMENTS) + 1):
        state.enter(ctx, 0.0)
        events.append(state.update(ctx, 0.0))
        tried.append((ctx.placement_shift, ctx.approach_yaw))
    assert events == ["replace"] * len(pp.REPLACEMENTS) + ["fail"]
    # first the base shifted along the shelf, then the approach turned either way
    assert tried[:-1] == [(s, 0.0) for s in pp.PLACEMENT_SHIFTS] + [
        (0.0, a) for a in pp.APPROACH_YAWS]
    assert any("approaching turned" in text for text in ctx.notes)
    assert "shelf_a board@0.82 blocks the gripper_link" in ctx.reason
    # an unreachable (not blocked) target is not re-placed
    ctx.placement_tries = 0
    unreachable = "no straight motion to the grasp pose: no IK solution along the path at s = 0.50"
    ctx.straight_motion = lambda t, T, speed, label, settle=0.0, kinds=None: unreachable
    state.enter(ctx, 0.0)
    assert state.update(ctx, 0.0) == "fail"


def _navigate_until_event(ctx, pose_at, t_max=30.0, dt=0.01):
    """Run a Navigate state with the measured pose ``pose_at(t)``; (event, t) of the first
    event."""
    state = pp.Navigate("n", {})
    state.enter(ctx, 0.0)
    t = 0.0
    while t < t_max:
        ctx.base_pose = lambda t=t: pose_at(t)
        event = state.update(ctx, t)
        if event is not None:
            return event, t
        t += dt
    return None, t


def test_a_base_stopped_turned_off_its_goal_turns_on_the_spot_then_arrives():
    """At rest within the position tolerance but 0.1 rad off the goal's heading: a turn on the
    spot to the goal's heading (the base following it), then arrival at the goal's heading."""
    robot = load_robot("fetch")
    goal = np.array([1.0, 2.0, 0.5])
    base = robot.mobile_base()

    def ended_at_goal():  # a trajectory that just ended at the goal (a turn from 0.6 rad)
        ref = BaseReference(goal)
        ref.set(turn_trajectory(goal + [0.0, 0.0, 0.1], goal[2], base.limits,
                                t0=-0.5, axle_offset=base.axle_offset))
        return ref

    ref = ended_at_goal()
    ctx = Ctx(base_ref=ref, robot=robot, notes=[], state=SimpleNamespace(v=np.zeros(robot.nv)),
              drive_collision=lambda traj, t: None)
    stopped = goal + [0.0, 0.0, 0.1]
    first = ref.trajectory

    def pose_at(t):  # where the reference puts the base once it turns (perfect tracking)
        return stopped if ref.trajectory is first else np.array(ref.sample(t)[:3])

    event, _ = _navigate_until_event(ctx, pose_at)
    assert event == "arrived"
    assert any("0.100 rad off its goal's heading: turning on the spot" in n for n in ctx.notes)
    assert abs(pp.wrap_angle(ref.pose_final[2] - goal[2])) < 1e-9
    assert np.allclose(base.axle_pose(ref.pose_final)[:2], base.axle_pose(stopped)[:2],
                       atol=1e-9)  # turned about the axle's midpoint
    stuck = Ctx(base_ref=ended_at_goal(), robot=robot, notes=[],
                state=SimpleNamespace(v=np.zeros(robot.nv)), drive_collision=lambda traj, t: None)
    event, _ = _navigate_until_event(stuck, lambda t: stopped)  # a base that does not turn
    assert event == "fail" and "0.100 rad from its goal" in stuck.reason
    assert sum("turning on the spot" in n for n in stuck.notes) == pp.TURN_TRIES


def test_a_guarded_approach_stops_where_the_gripper_first_feels_the_object():
    """The approach ends (event "done", the arm stopped) at the first touch of its object,
    before the path's end; without a touch it runs on."""
    stopped = []
    touch = {"box": False}
    ctx = Ctx(notes=[], env=SimpleNamespace(touching=lambda name: touch[name]),
              targets={"grasp": pin.SE3(np.eye(3), np.array([1.0, 0.0, 0.8]))},
              robot=SimpleNamespace(end_effector="ee"),
              T_world=lambda f: pin.SE3(np.eye(3), np.array([0.97, 0.0, 0.8])),
              stop_arm=lambda t: stopped.append(t),
              arm_ref=SimpleNamespace(t_end=5.0))
    state = pp.MoveStraight("pick/approach", {}, lambda c: c.targets["grasp"], "grasp",
                            guard="box")
    state.problem, state.path = None, None
    assert state.update(ctx, 1.0) is None and stopped == []  # no touch: the motion goes on
    touch["box"] = True
    assert state.update(ctx, 1.2) == "done" and stopped == [1.2]
    assert "touches 'box' 30 mm short of the grasp pose" in ctx.notes[-1]
