"""JointPID: gains, anti-windup, derivative on measurement, gravity feed-forward, tracking."""

from __future__ import annotations

import numpy as np
import pytest
from control_fixtures import Still

from wbc.control.base_tracking import BaseTracker
from wbc.control.compose import compose
from wbc.control.pid import JointPID
from wbc.errors import InvalidInputError, UnknownNameError
from wbc.kinematics import lateral_velocity
from wbc.planning.quintic import JointTrajectory
from wbc.references import Hold
from wbc.sim.simulator import Simulator
from wbc.state import State


def _run(robot, controller, q0, duration):
    sim = Simulator(robot, q0)
    ctrl = compose(controller, BaseTracker(robot, Still(robot.base_pose(q0))))
    return sim, sim.run(ctrl, duration)


def test_gains_are_validated(robot):
    gains = dict(robot.gains["pid"])
    gains["elbow_flex_joint"] = {"kp": -1.0, "ki": 0.0, "kd": 1.0}
    with pytest.raises(InvalidInputError, match="elbow_flex_joint.*kp"):
        JointPID(robot, "arm", gains=gains)
    with pytest.raises(InvalidInputError, match="no gains for joints"):
        JointPID(robot, "arm", gains={"elbow_flex_joint": {"kp": 1, "ki": 0, "kd": 0}})
    with pytest.raises(InvalidInputError, match="derivative_filter"):
        JointPID(robot, "arm", derivative_filter=-1.0)
    with pytest.raises(UnknownNameError):
        JointPID(robot, ["no_such_joint"])
    with pytest.raises(UnknownNameError):
        JointPID(robot, "no_such_group")


def test_holds_the_pose_it_starts_in_against_gravity(robot):
    q0 = robot.pose("ready")
    pid = JointPID(robot, "torso+arm+head+gripper")  # reference None: hold the first state
    sim, state = _run(robot, pid, q0, 1.0)
    assert np.abs(pid.last_error).max() < 2e-3
    assert lateral_velocity(robot, state.v) == 0.0


def test_gravity_feedforward_matters(robot):
    q0 = robot.pose("home")  # arm stretched: large gravity torques
    errs = {}
    for ff in (True, False):
        pid = JointPID(robot, "torso+arm", gravity_feedforward=ff)
        _run(robot, pid, q0, 0.3)
        errs[ff] = np.abs(pid.last_error).max()
    assert errs[True] < 0.2 * errs[False]


def test_tracks_a_quintic_within_two_centiradians(robot):
    joints = list(robot.group("torso").joints) + list(robot.group("arm").joints)
    q0 = robot.pose("ready")
    p0 = np.array([robot.get_joint(q0, j) for j in joints])
    p1 = p0 + np.array([0.05, 0.4, -0.3, 0.3, -0.4, 0.3, 0.3, 0.5])
    traj = JointTrajectory.quintic(joints, p0, p1, v_max=1.0, a_max=2.0)
    pid = JointPID(robot, joints, traj)
    sim = Simulator(robot, q0)
    ctrl = compose(pid, JointPID(robot, "head+gripper"),
                   BaseTracker(robot, Still(robot.base_pose(q0))))
    errs = []
    state = sim.state
    for _ in range(int((traj.duration + 0.3) / sim.dt)):
        state = sim.step(ctrl.command(state.t, state))
        errs.append(pid.last_error.copy())
    rms = np.sqrt(np.mean(np.square(errs)))
    assert rms < 2e-2
    assert np.abs(errs[-1]).max() < 5e-3


def test_derivative_acts_on_the_measurement_not_the_reference(robot):
    """A reference step gives no derivative kick: with Kp = Ki = 0 the output is -Kd v_f."""
    gains = {j: {"kp": 0.0, "ki": 0.0, "kd": 10.0} for j in robot.group("arm").joints}
    ref = Hold(np.zeros(7))
    pid = JointPID(robot, "arm", ref, gains=gains, gravity_feedforward=False,
                   derivative_filter=0.0)
    q = robot.pose("ready")
    v = np.zeros(robot.nv)
    tau0 = pid.command(0.0, State(0.0, q, v))
    ref.q.setflags(write=True)
    ref.q[:] = 1.0  # a reference step
    ref.q.setflags(write=False)
    pid.reference.reset()
    tau1 = pid.command(0.001, State(0.001, q, v))
    np.testing.assert_array_equal(tau0, 0.0)
    np.testing.assert_array_equal(tau1, 0.0)
    v[robot.joint_v("elbow_flex_joint").start] = 0.5
    tau2 = pid.command(0.002, State(0.002, q, v))
    assert tau2[robot.joint_v("elbow_flex_joint").start] == pytest.approx(-5.0)


def test_derivative_filter_is_first_order(robot):
    gains = {"elbow_flex_joint": {"kp": 0.0, "ki": 0.0, "kd": 1.0}}
    pid = JointPID(robot, ["elbow_flex_joint"], Hold([0.0]), gains=gains,
                   gravity_feedforward=False, derivative_filter=0.01,
                   velocity_feedforward=False)
    q = robot.pose("ready")
    v = np.zeros(robot.nv)
    i = robot.joint_v("elbow_flex_joint").start
    pid.command(0.0, State(0.0, q, v))
    v[i] = 1.0
    out = [-pid.command(k * 1e-3, State(k * 1e-3, q, v))[i] for k in range(1, 11)]
    alpha = 1e-3 / (0.01 + 1e-3)
    np.testing.assert_allclose(out, 1.0 - (1.0 - alpha) ** np.arange(1, 11), rtol=1e-12)


def test_anti_windup_bounds_the_integral_at_a_hard_stop(robot):
    """Reference beyond the elbow's stop: the integral stays bounded and the joint comes back
    off the stop promptly when the reference returns."""
    joints = ["elbow_flex_joint"]
    q0 = robot.pose("ready")
    ref = Hold([3.0])  # beyond the 2.251 rad limit
    gains = {"elbow_flex_joint": {"kp": 600.0, "ki": 400.0, "kd": 40.0}}
    pid = JointPID(robot, joints, ref, gains=gains, rate_hz=np.inf)
    others = JointPID(robot, "torso+head+gripper")
    rest = [j for j in robot.group("arm").joints if j != "elbow_flex_joint"]
    arm_rest = JointPID(robot, rest)
    sim = Simulator(robot, q0)
    ctrl = compose(pid, others, arm_rest, BaseTracker(robot, Still(robot.base_pose(q0))))
    sim.run(ctrl, 2.0)
    iq = robot.joint_q("elbow_flex_joint").start
    assert sim.q[iq] == pytest.approx(2.251)
    lim = robot.effort_limit[robot.joint_v("elbow_flex_joint").start]
    assert abs(pid.ki[0] * pid._integral[0]) <= lim + 1e-9
    # back to 1.6 rad: it leaves the stop within 0.3 s (no long wind-down)
    pid.set_reference(Hold([1.6]))
    sim.run(ctrl, 0.3)
    assert sim.q[iq] < 2.0


def test_continuous_joint_error_is_wrapped(robot):
    j = "upperarm_roll_joint"
    gains = {j: {"kp": 10.0, "ki": 0.0, "kd": 0.0}}
    pid = JointPID(robot, [j], Hold([3.1]), gains=gains, gravity_feedforward=False)
    q = robot.set_group_positions(robot.pose("ready"), "arm",
                                  [0, 0, -3.1, 1.6, 0, 0.4, 0])
    tau = pid.command(0.0, State(0.0, q, np.zeros(robot.nv)))
    err = (3.1 - (-3.1) + np.pi) % (2 * np.pi) - np.pi
    assert tau[robot.joint_v(j).start] == pytest.approx(10.0 * err)
    assert abs(err) < 0.1
