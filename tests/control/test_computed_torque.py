"""ComputedTorque: exact linearisation, tracking, base coupling, model error, validation."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from control_fixtures import Still

from wbc.control.base_tracking import BaseTracker
from wbc.control.compose import compose
from wbc.control.computed_torque import ComputedTorque
from wbc.control.pid import JointPID
from wbc.errors import InvalidInputError
from wbc.planning.quintic import JointTrajectory
from wbc.references import Hold
from wbc.sim.simulator import Simulator
from wbc.state import State

ARM = ["torso_lift_joint", "shoulder_pan_joint", "shoulder_lift_joint", "upperarm_roll_joint",
       "elbow_flex_joint", "forearm_roll_joint", "wrist_flex_joint", "wrist_roll_joint"]


def _positions(robot, q):
    return np.array([robot.get_joint(q, j) for j in ARM])


def _track(robot, ct, q0, duration, base=None, sim=None):
    sim = sim or Simulator(robot, q0)
    base = base or BaseTracker(robot, Still(robot.base_pose(q0)))
    ctrl = compose(ct, JointPID(robot, "head+gripper"), base)
    errs = []
    state = sim.state
    for _ in range(int(round(duration / sim.dt))):
        state = sim.step(ctrl.command(state.t, state))
        errs.append(ct.last_error.copy())
    return sim, np.array(errs)


def test_error_dynamics_are_the_designed_linear_ones(robot):
    """e'' + Kd e' + Kp e = 0: from an initial error e0 at rest, e(t) = e0 (1 + w t) e^(-w t)
    with w = 20 rad/s for Kp = 400, Kd = 40 (critically damped)."""
    q0 = robot.pose("ready")
    p0 = _positions(robot, q0)
    e0 = np.zeros(len(ARM))
    e0[ARM.index("elbow_flex_joint")] = 0.05
    e0[ARM.index("shoulder_pan_joint")] = -0.04
    ct = ComputedTorque(robot, ARM, Hold(p0 + e0), kp=400.0, kd=40.0, ki=0.0, rate_hz=math.inf)
    _, errs = _track(robot, ct, q0, 0.3)
    t = np.arange(1, errs.shape[0] + 1) * 1e-3
    w = 20.0
    expected = e0[None, :] * ((1 + w * t) * np.exp(-w * t))[:, None]
    # semi-implicit Euler at 1 ms: O(w dt) of the initial error
    assert np.abs(errs - expected).max() < 0.03 * np.abs(e0).max()


def test_tracks_a_reach_within_1e_3_rad(robot):
    q0 = robot.pose("tuck")
    p0 = _positions(robot, q0)
    p1 = p0 + np.array([0.1, -0.6, -0.5, 0.2, -0.6, 0.4, -0.5, 0.3])
    traj = JointTrajectory.quintic(ARM, p0, p1, v_max=1.0, a_max=1.5)
    ct = ComputedTorque(robot, ARM, traj)
    _, errs = _track(robot, ct, q0, traj.duration + 0.2)
    assert np.sqrt(np.mean(errs ** 2)) < 1e-3
    assert np.abs(errs[-1]).max() < 1e-3


def test_base_acceleration_estimate_beats_zero_while_driving(robot):
    """Wheels drive the base hard while the arm holds still: the consistent estimate of the
    base's acceleration keeps the arm much closer than assuming it is zero."""
    q0 = robot.pose("ready")
    p0 = _positions(robot, q0)

    class Drive:
        idx_v = np.array([robot.joint_v(robot.base.right_wheel).start,
                          robot.joint_v(robot.base.left_wheel).start])

        def command(self, t, state):
            tau = np.zeros(robot.nv)
            tau[self.idx_v] = (8.0 * math.sin(4 * t), 8.0 * math.cos(3 * t))
            return tau

    worst = {}
    for mode in ("estimate", "zero"):
        ct = ComputedTorque(robot, ARM, Hold(p0), uncontrolled_acceleration=mode)
        _, errs = _track(robot, ct, q0, 1.0, base=Drive())
        worst[mode] = np.abs(errs).max()
    assert worst["estimate"] < 0.25 * worst["zero"]
    assert worst["estimate"] < 5e-3


def test_payload_mass_20_percent_wrong_stays_bounded(robot):
    """The simulator carries a 2 kg object in the gripper; the controller believes 1.6 kg."""
    q0 = robot.pose("ready")
    p0 = _positions(robot, q0)
    p1 = p0 + np.array([0.05, 0.5, -0.4, 0.0, -0.5, 0.0, 0.4, 0.0])
    traj = JointTrajectory.quintic(ARM, p0, p1, v_max=1.0, a_max=1.5)
    T = pin.SE3(np.eye(3), np.array([0.05, 0.0, 0.0]))
    worst = {}
    for believed in (2.0, 1.6, None):
        sim = Simulator(robot, q0)
        sim.set_payload("gripper_link", pin.Inertia.FromBox(2.0, 0.08, 0.08, 0.15), T)
        ct = ComputedTorque(robot, ARM, traj)
        if believed is not None:
            ct.set_payload("gripper_link", pin.Inertia.FromBox(believed, 0.08, 0.08, 0.15), T)
        _, errs = _track(robot, ct, q0, traj.duration + 0.5, sim=sim)
        worst[believed] = (np.sqrt(np.mean(errs ** 2)), np.abs(errs).max())
    assert worst[2.0][0] < 1e-3  # right model: as good as without payload
    assert worst[1.6][1] < 0.01  # 20 % wrong: bounded error (Kp e balances the 0.4 kg)
    assert worst[2.0][1] < worst[1.6][1] < worst[None][1]  # the closer the belief, the better


def test_integral_action_removes_the_offset_of_an_unknown_payload(robot):
    """0.5 kg held 5 cm off the wrist's axes, unknown to the controller: without integral action
    the low-inertia roll joints settle centiradians off; Ki (< Kd Kp) removes the offset."""
    q0 = robot.pose("ready")
    p0 = _positions(robot, q0)
    T = pin.SE3(np.eye(3), np.array([0.05, 0.03, 0.02]))
    final = {}
    for ki in (0.0, 2000.0):
        sim = Simulator(robot, q0)
        sim.set_payload("gripper_link", pin.Inertia.FromBox(0.5, 0.08, 0.08, 0.15), T)
        ct = ComputedTorque(robot, ARM, Hold(p0), ki=ki)
        _, errs = _track(robot, ct, q0, 2.0, sim=sim)
        final[ki] = np.abs(errs[-1]).max()
    assert final[0.0] > 0.01
    assert final[2000.0] < 1e-3
    with pytest.raises(InvalidInputError, match="Routh"):
        ComputedTorque(robot, ARM, Hold(p0), kp=400.0, kd=40.0, ki=20000.0)


def test_continuous_joint_error_is_wrapped(robot):
    q = robot.set_group_positions(robot.pose("ready"), "arm", [0, 0, -3.1, 1.6, 0, 0.4, 0])
    ref = _positions(robot, q)
    ref[ARM.index("upperarm_roll_joint")] = 3.1
    ct = ComputedTorque(robot, ARM, Hold(ref), rate_hz=math.inf)
    ct.command(0.0, State(0.0, q, np.zeros(robot.nv)))
    e = ct.last_error[ARM.index("upperarm_roll_joint")]
    assert e == pytest.approx(6.2 - 2 * math.pi)


def test_output_only_on_controlled_joints_and_saturated(robot):
    q = robot.pose("ready")
    ref = _positions(robot, q) + 10.0  # absurd errors
    ct = ComputedTorque(robot, ARM, Hold(ref), rate_hz=math.inf)
    tau = ct.command(0.0, State(0.0, q, np.zeros(robot.nv)))
    others = np.setdiff1d(np.arange(robot.nv), ct.idx_v)
    assert np.all(tau[others] == 0.0)
    np.testing.assert_array_less(np.abs(tau[ct.idx_v]), robot.effort_limit[ct.idx_v] + 1e-9)
    assert np.any(np.abs(tau[ct.idx_v]) == robot.effort_limit[ct.idx_v])


def test_validation(robot):
    with pytest.raises(InvalidInputError, match="gains must be finite"):
        ComputedTorque(robot, ARM, Hold(np.zeros(8)), kp=-1.0)
    with pytest.raises(InvalidInputError, match="valid"):
        ComputedTorque(robot, ARM, Hold(np.zeros(8)), uncontrolled_acceleration="guess")
    with pytest.raises(InvalidInputError, match="sample"):
        ComputedTorque(robot, ARM, object())
    with pytest.raises(InvalidInputError, match="no gain for joints"):
        ComputedTorque(robot, ARM, Hold(np.zeros(8)), kp={"elbow_flex_joint": 1.0})


def test_a_reference_over_other_joints_is_rejected(robot):
    arm = robot.groups["arm"].joints
    traj = JointTrajectory.quintic(arm, [0.0] * 7, [0.1] * 7, 1.0, 1.0)
    with pytest.raises(InvalidInputError, match="differ from the controlled joints"):
        ComputedTorque(robot, "torso+arm", traj)
    with pytest.raises(InvalidInputError, match="differ from the controlled joints"):
        JointPID(robot, "torso+arm", traj)
    ComputedTorque(robot, "arm", traj)  # the matching joints are accepted
