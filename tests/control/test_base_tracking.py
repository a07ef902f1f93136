"""BaseTracker: tracking laws, wheel-speed saturation, wheel PI, end-to-end on the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest

import wbc
from wbc.control.base_tracking import BaseTracker, KanayamaGains, tracking_errors
from wbc.control.compose import compose
from wbc.control.pid import JointPID
from wbc.errors import InvalidInputError, UnknownNameError
from wbc.kinematics import lateral_velocity
from wbc.sim.simulator import Simulator
from wbc.state import State


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


class Arc:
    """Constant-curvature reference after a smooth speed ramp: v(t) = v (1 - cos(pi t/T))/2 for
    t < T, then v; yaw rate kappa v(t). Integrated exactly on a fine grid."""

    def __init__(self, v=0.8, kappa=0.5, ramp=1.5, duration=6.0, dt=1e-4):
        t = np.arange(0.0, duration + dt, dt)
        speed = np.where(t < ramp, 0.5 * v * (1 - np.cos(np.pi * t / ramp)), v)
        yaw = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * kappa * dt)])
        x = np.concatenate([[0.0], np.cumsum(0.5 * dt * (speed[1:] * np.cos(yaw[1:])
                                                         + speed[:-1] * np.cos(yaw[:-1])))])
        y = np.concatenate([[0.0], np.cumsum(0.5 * dt * (speed[1:] * np.sin(yaw[1:])
                                                         + speed[:-1] * np.sin(yaw[:-1])))])
        self.t, self.cols = t, (x, y, yaw, speed, kappa * speed)

    def sample(self, t):
        return tuple(float(np.interp(t, self.t, c)) for c in self.cols)


def _drive(robot, tracker, q0, duration):
    sim = Simulator(robot, q0)
    ctrl = compose(tracker, JointPID(robot, "torso+arm+head+gripper"))
    cross, lateral = [], []
    state = sim.state
    for _ in range(int(round(duration / sim.dt))):
        state = sim.step(ctrl.command(state.t, state))
        x, y, yaw = tracker.trajectory.sample(state.t)[:3]
        bx, by, _ = robot.base_pose(state.q)
        cross.append(-math.sin(yaw) * (bx - x) + math.cos(yaw) * (by - y))
        lateral.append(abs(lateral_velocity(robot, state.v)))  # at the contact line
    return sim, np.array(cross), max(lateral)


@pytest.mark.parametrize("law", ["kanayama", "pid"])
def test_tracks_an_arc_on_the_simulator(robot, law):
    traj = Arc()
    tracker = BaseTracker(robot, traj, law=law)
    sim, cross, lateral = _drive(robot, tracker, robot.pose("tuck"), 5.0)
    assert lateral == 0.0
    assert np.sqrt(np.mean(cross ** 2)) < 5e-3
    x, y, yaw = traj.sample(sim.t)[:3]
    e_x, e_y, e_th = tracking_errors(robot.base_pose(sim.q), (x, y, yaw))
    assert math.hypot(e_x, e_y) < 0.01 and abs(e_th) < 0.01


def test_kanayama_recovers_from_an_initial_offset(robot):
    traj = Arc(kappa=0.0, v=0.6)
    tracker = BaseTracker(robot, traj)
    q0 = robot.with_base_pose(robot.pose("tuck"), -0.05, 0.08, 0.15)
    sim, cross, _ = _drive(robot, tracker, q0, 5.0)
    assert abs(cross[0]) > 0.05
    assert np.abs(cross[-1000:]).max() < 5e-3


def test_errors_are_in_the_robot_frame():
    # robot at the origin facing +y; the reference 1 m ahead (+y) and 0.5 m to its left (-x)
    e_x, e_y, e_th = tracking_errors((0.0, 0.0, math.pi / 2), (-0.5, 1.0, math.pi))
    assert (e_x, e_y) == pytest.approx((1.0, 0.5))
    assert e_th == pytest.approx(math.pi / 2)
    assert tracking_errors((0, 0, 3.0), (0, 0, -3.0))[2] == pytest.approx(2 * math.pi - 6.0)


def test_kanayama_law(robot):
    g = KanayamaGains(kx=2.0, ky=10.0, ktheta=4.0)
    tr = BaseTracker(robot, Arc(), gains=g)
    v, w = tr.twist(0.0, (0.0, 0.0, 0.0), (0.1, 0.02, 0.05, 0.5, 0.2))
    assert v == pytest.approx(0.5 * math.cos(0.05) + 2.0 * 0.1)
    assert w == pytest.approx(0.2 + 0.5 * (10.0 * 0.02 + 4.0 * math.sin(0.05)))


def test_wheel_speed_saturation_keeps_the_curvature(robot):
    tr = BaseTracker(robot, Arc())
    v, w = tr.saturate(2.0, 3.0)
    assert w / v == pytest.approx(1.5)
    wheels = robot.base.wheel_speeds(v, w)
    assert np.abs(wheels).max() == pytest.approx(robot.base.limits.wheel_speed_max)
    assert tr.saturate(0.3, 0.1) == (0.3, 0.1)


def test_wheel_torques_saturate(robot):
    tr = BaseTracker(robot, Arc(v=5.0, ramp=1e-3))
    q = robot.pose("tuck")
    tau = tr.command(1.0, State(1.0, q, np.zeros(robot.nv)))
    idx = tr.idx_v
    assert np.all(np.abs(tau[idx]) == pytest.approx(8.85))
    assert np.count_nonzero(tau) == 2


def test_outer_loop_runs_at_the_command_rate(robot):
    tr = BaseTracker(robot, Arc(), rate_hz=200.0)
    q = robot.pose("tuck")
    v = np.zeros(robot.nv)
    tr.command(1.000, State(1.000, q, v))
    held = tr.twist_command
    q_moved = robot.with_base_pose(q, 0.3, 0.0, 0.0)
    tr.command(1.003, State(1.003, q_moved, v))
    assert tr.twist_command == held  # same 5 ms tick: the twist is held
    tr.command(1.005, State(1.005, q_moved, v))
    assert tr.twist_command != held


def test_validation(robot):
    with pytest.raises(UnknownNameError, match="kanayama"):
        BaseTracker(robot, Arc(), law="pure_pursuit")
    with pytest.raises(InvalidInputError, match="ky"):
        KanayamaGains(ky=-1.0)
    with pytest.raises(InvalidInputError, match="sample"):
        BaseTracker(robot, object())
    arm = wbc.load_robot(robot.urdf_path)  # bare URDF: no base
    with pytest.raises(InvalidInputError, match="no differential-drive base"):
        BaseTracker(arm, Arc())
