"""The gripper command (position + max effort) and the friction grasp check."""

import numpy as np
import pinocchio as pin
import pytest

import wbc
from wbc.control.gripper import GripperController
from wbc.errors import InvalidInputError
from wbc.grasp import grasp_check
from wbc.state import State
from wbc.world import WorldObject


@pytest.fixture(scope="module")
def robot():
    return wbc.load_robot("fetch")


def _blocked(robot, gap):
    """Both fingers held at half ``gap`` [m] (an object between the pads), at rest."""
    half = 0.5 * gap
    q = robot.configuration({"r_gripper_finger_joint": half, "l_gripper_finger_joint": half})
    return lambda t: State(t, q, np.zeros(robot.nv))


def test_closing_saturates_at_the_commanded_effort_once_the_setpoint_has_run_in(robot):
    g = GripperController(robot)
    assert g.kp == 3000.0
    assert np.allclose(g.speed, 0.99 * 0.05)  # the setpoint: 99 % of the URDF's finger speed
    state = _blocked(robot, 0.06)
    g.close(max_effort=25.0)
    tau = g.command(0.0, state(0.0))
    assert np.allclose(tau[g.idx_v], 0.0)  # the setpoint starts at the fingers
    assert not g.settled(state(0.0))
    # after 0.1 s the setpoint is 4.95 mm in: 3000 N/m x 4.95 mm = 14.85 N, not yet 25 N
    tau = g.command(0.1, state(0.1))
    assert np.allclose(tau[g.idx_v], -3000.0 * 0.0495 * 0.1)
    assert not g.settled(state(0.1))
    tau = g.command(0.3, state(0.3))
    assert np.allclose(tau[g.idx_v], -25.0)  # both fingers press inward with the limit
    assert g.squeeze_force() == pytest.approx(25.0)
    assert g.settled(state(0.3))  # stalled: stopped, pushing with the commanded effort
    assert g.gap(state(0.3).q) == pytest.approx(0.06)
    g.close(max_effort=500.0)  # capped by the hardware's 60 N
    g.command(2.0, state(2.0))
    assert g.squeeze_force() == pytest.approx(60.0)
    with pytest.raises(InvalidInputError):
        g.set_command(0.05, -1.0)


def test_a_stalled_finger_opens_at_once_without_wound_up_setpoint(robot):
    g = GripperController(robot)
    state = _blocked(robot, 0.04)
    g.close(max_effort=60.0)
    for t in np.arange(0.0, 3.0, 0.01):  # 3 s against the object: the setpoint stays in band
        g.command(t, state(t))
    assert g.squeeze_force() == pytest.approx(60.0)
    g.open()
    tau = g.command(3.0, state(3.0))
    assert np.allclose(tau[g.idx_v], 0.0)  # restarted at the fingers: the squeeze is off
    tau = g.command(3.02, state(3.02))
    assert np.allclose(tau[g.idx_v], g.kp * g.speed * 0.02)  # and they move outward at once


def test_free_fingers_close_at_their_velocity_limit(robot):
    from wbc.sim.simulator import SimOptions, Simulator

    q0 = robot.pose("ready")
    sim = Simulator(robot, q0, options=SimOptions(gravity=False))
    g = GripperController(robot)
    g.set_command(g.gap(q0), 60.0)
    g.close(max_effort=60.0)
    state, speeds, t_settled = sim.state, [], None
    while state.t < 1.5:
        state = sim.step(g.command(state.t, state))
        speeds.append(np.max(np.abs(state.v[g.idx_v])))
        if t_settled is None and g.settled(state):
            t_settled = state.t
    v_max = robot.velocity_limit[g.idx_v]
    assert max(speeds) <= np.min(v_max) * (1 + 1e-6)  # the URDF's 0.05 m/s, no overshoot
    assert max(speeds) > 0.98 * np.min(v_max)
    # the whole stroke from the ready pose's gap to closed at 0.05 m/s, then the tail of the PD
    # loop against the joint's damping (time constant (kd + 100 N s/m) / kp = 47 ms)
    stroke = 0.5 * g.gap(q0)
    t_stroke = stroke / (0.99 * np.min(v_max))
    assert t_stroke <= t_settled <= t_stroke + 0.3
    assert g.close_time == pytest.approx(t_stroke + 60.0 / 3000.0 / (0.99 * np.min(v_max)))
    assert g.gap(state.q) < 1e-3


def test_grasp_check_compares_friction_with_the_weight():
    box = WorldObject("b", "box", (0.06, 0.06, 0.16), 0.5, 0.6, pin.SE3.Identity())
    ok = grasp_check(box, 60.0)
    assert ok.holds and ok.friction_force == pytest.approx(72.0)
    assert ok.required_force == pytest.approx(1.5 * 0.5 * 9.81)
    weak = grasp_check(box, 3.0)
    assert not weak.holds and "slipped" in weak.reason and "3.6 N" in weak.reason
