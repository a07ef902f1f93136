"""The whole-body pick-and-place scenarios: their targets, asserted from the run's report and
log (the arm moves while the base drives; the straight motions are task-space paths)."""

from pathlib import Path

import numpy as np
import pytest

from wbc import scenario
from wbc.configuration import Configuration
from wbc.errors import InvalidInputError
from wbc.kinematics import ReducedCoordinates
from wbc.runner import run
from wbc.task import pick_place as pp

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.fixture(scope="module")
def whole_body_pick():
    return run(scenario.load(SCENARIOS / "warehouse_pick_whole_body.yaml"))


def _base_speed(result) -> np.ndarray:
    reduced = ReducedCoordinates.of(result.context.robot)
    return np.abs(np.array([reduced.nu_from_v(v)[0] for v in result.log.v]))


def test_the_demo_with_whole_body_control_succeeds_in_at_most_43_s(whole_body_pick):
    report = whole_body_pick.report
    assert report.success, report.failure_reason
    assert report.sim_time_s <= 43.0  # the demo (composite controller) takes ~55-58 s
    assert report.objects["box_1"]["in_zone"] == "bin_1"
    assert report.metrics["max_lateral_velocity_mps"] < 1e-9
    _limits_kept(whole_body_pick)


def _limits_kept(result, speed_tolerance: float = 0.12) -> None:
    """Every logged sample of the base, torso, arm and head within its position and effort
    limits, and within its speed limit up to ``speed_tolerance`` (relative): the QP commands
    at most the limit, the tracking loops overshoot it when a joint saturates. Measured: the
    torso 10.7 % over for one 10 ms sample as the lift after the grasp starts (the QP's torso
    rate steps from 0 to the limit within a tick, computed torque follows with the step's
    acceleration; the QP has no joint acceleration bound). The fingers, driven by the gripper
    controller as in the demo, are not the QP's and are left out."""
    robot, log = result.context.robot, result.log
    fingers = set(robot.gripper.fingers) if robot.gripper is not None else set()
    wheels = (robot.base.right_wheel, robot.base.left_wheel)
    lo, hi = robot.position_limits
    for j in robot.joint_names[1:]:
        if j in fingers:
            continue
        iq, iv = robot.joint_q(j).start, robot.joint_v(j).start
        if np.isfinite(lo[iq]):
            assert np.all((log.q[:, iq] >= lo[iq] - 1e-6) & (log.q[:, iq] <= hi[iq] + 1e-6)), j
        v_max = robot.base.limits.wheel_speed_max if j in wheels else robot.velocity_limit[iv]
        assert np.abs(log.v[:, iv]).max() <= v_max * (1 + speed_tolerance), j
        assert np.abs(log.tau[:, iv]).max() <= robot.effort_limit[iv] * (1 + 1e-6), j


def test_the_arm_moves_while_the_base_drives(whole_body_pick):
    """Both ways: the torso and arm unfold before the base reaches the shelf, and stow and
    reach the pre-place on the way to the bin (arm speeds while the base rolls)."""
    result = whole_body_pick
    robot, log = result.context.robot, result.log
    base = _base_speed(result)
    arm = robot.groups["arm"].joints + robot.groups["torso"].joints
    iv = [robot.joint_v(j).start for j in arm]
    arm_speed = np.max(np.abs(log.v[:, iv]), axis=1)
    both = (base > 0.05) & (arm_speed > 0.05)
    t_grasp = next(t for t, text in result.report.events if text.startswith("grasped"))
    assert np.count_nonzero(both & (log.t < t_grasp)) * np.mean(np.diff(log.t)) > 1.0  # [s]
    assert np.count_nonzero(both & (log.t > t_grasp)) * np.mean(np.diff(log.t)) > 0.5


def test_straight_motions_are_task_space_paths_tracked_closely(whole_body_pick):
    """The approach, lift, retreat, place and retreat are gripper paths the QP tracks: their
    RMS error is in report.json, the gripper within millimetres of its reference."""
    m = whole_body_pick.report.metrics
    assert m["ee_rms_pos_err_m"] < 0.003 and m["ee_rms_rot_err_rad"] < 0.02
    states = {row["state"] for row in whole_body_pick.report.fsm}
    assert {"pick/approach", "pick/lift", "pick/retreat", "place/place",
            "place/retreat"} <= states
    assert "pick/stow" not in states  # stowed on the way to the bin


def _rollout_checked(report) -> list[str]:
    """The motions the whole-body QP's rollout checked before they ran (report events)."""
    return [text.split(":")[0] for _, text in report.events
            if "whole-body QP's rollout" in text and text.endswith("collision free")]


def test_every_straight_motion_is_checked_by_the_qps_rollout(whole_body_pick):
    """All five, the lift and both retreats too, which neither the arm's nor the torso and
    arm's differential IK follows (the torso at its limit, the elbow at its): none is left
    to the QP's dampers unchecked."""
    checked = _rollout_checked(whole_body_pick.report)
    assert checked == [f"straight motion to the {label} pose"
                       for label in ("grasp", "lift", "retreat", "place", "retreat_place")]
    assert not any("left to the whole-body controller" in text
                   for _, text in whole_body_pick.report.events)


@pytest.fixture(scope="module")
def on_the_move():
    return run(scenario.load(SCENARIOS / "pick_on_the_move.yaml"))


def test_a_pick_on_the_move_grasps_with_the_base_rolling(on_the_move):
    report = on_the_move.report
    assert report.success, report.failure_reason
    assert report.metrics["base_speed_at_grasp_mps"] >= 0.05  # the target (0.1 set)
    assert report.metrics["max_lateral_velocity_mps"] < 1e-9
    _limits_kept(on_the_move)
    # The grasp holds: the box leaves its board with the gripper and stays in it to the end.
    t_grasp = next(t for t, text in report.events if text.startswith("grasped"))
    assert on_the_move.context.held == "box_1"
    z_end = report.objects["box_1"]["final_pose"][2]
    assert z_end > 0.83 + 0.02  # lifted off the 0.75 m board (its centre rests at 0.83 m)
    # The base rolled all through the approach, the grasp, the lift and the retreat.
    base = _base_speed(on_the_move)
    fsm = {row["state"]: row for row in report.fsm}
    t0, t1 = fsm["pick/approach"]["t_start"], fsm["pick/retreat"]["t_end"]
    during = (on_the_move.log.t >= t0) & (on_the_move.log.t <= t1)
    assert base[during].min() > 0.05 and t0 < t_grasp < t1


def test_every_motion_of_the_pass_is_checked_by_the_qps_rollout(on_the_move):
    """The pass, the approach (with the grasp's hold), the lift, the retreat and the rest of
    the pass: every motion while the base drives, checked before it runs."""
    assert _rollout_checked(on_the_move.report) == [
        "pass to the pre-grasp", "straight motion to the grasp pose",
        "straight motion to the lift pose", "straight motion to the retreat pose",
        "end of the pass"]


def test_the_pass_leaves_the_shelf_with_the_object_beside_the_shoulder(on_the_move):
    """The lead (wbc.task.on_the_move.lead) puts the object ``v window`` ahead of the shoulder
    pan axis when the approach starts and beside it when the retreat ends."""
    ctx = on_the_move.context
    robot, log = ctx.robot, on_the_move.log
    fsm = {row["state"]: row for row in on_the_move.report.fsm}
    p_box = ctx.scenario.objects[0].T_world_object.translation[:2]  # where it stood

    def box_ahead_of_shoulder(t):
        q = log.q[int(np.searchsorted(log.t, t))]
        conf = Configuration(robot, q)
        yaw = robot.base_pose(q)[2]
        h = np.array([np.cos(yaw), np.sin(yaw)])
        return float(h @ (p_box - conf.frame_placement("shoulder_pan_joint").translation[:2]))

    window = pp.Pass.window(ctx)
    speed = 0.1
    assert box_ahead_of_shoulder(fsm["pick/approach"]["t_start"]) == pytest.approx(
        speed * window, abs=0.06)
    assert box_ahead_of_shoulder(fsm["pick/retreat"]["t_end"]) == pytest.approx(0.0, abs=0.06)


def test_a_pass_too_fast_for_the_arm_fails_before_the_base_moves(tmp_path):
    text = (SCENARIOS / "pick_on_the_move.yaml").read_text(encoding="utf-8")
    path = tmp_path / "fast.yaml"
    path.write_text(text.replace("speed: 0.1 ", "speed: 0.3 "), encoding="utf-8")
    result = run(scenario.load(path))
    report = result.report
    assert not report.success
    # 0.3 m/s x (RAMP + window) is more run-up than the 1.1 m the scenario gives the pass
    assert report.failure_reason.startswith(
        "pick/pre_grasp: the pre-grasp is 1.10 m ahead of the base: a pick on the move at "
        "0.30 m/s needs it more than"), report.failure_reason
    assert _base_speed(result).max() < 1e-3  # nothing drove


def test_a_pick_on_the_move_needs_whole_body_control(tmp_path):
    text = (SCENARIOS / "pick_on_the_move.yaml").read_text(encoding="utf-8")
    a, b = text.index("  whole_body:"), text.index("  rate_hz:")
    path = tmp_path / "composite.yaml"
    path.write_text((text[:a] + text[b:]).replace("  arm: whole_body", "  arm: computed_torque"),
                    encoding="utf-8")
    with pytest.raises(InvalidInputError, match=r"on_the_move.*whole-body controller"):
        scenario.load(path)
